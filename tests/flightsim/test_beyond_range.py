"""radar.beyond_range = "alias": the frame keeps the echoes from beyond the design range, and the IF shows the
ground's echo folded to where the ADC puts it (radar.antialias)."""

import numpy as np
import pytest

from flightsim.errors import UserError
from flightsim.runner import Simulation
from flightsim.scenario import load_scenario
from flightsim.shipped import scenario as scenario_path
from radar.antialias import aliased_beat_hz
from radar.synthesis import total_delays_s

HIGH = ["output.rerun=false", "simulation.duration_s=0.1", "aircraft.initial.position_enu_m=[0.0,0.0,700.0]",
        "terrain.layers.0.slope_deg=0.0", "terrain.layers.0.size_m=4000.0", 'radar.array={type="none"}',
        "processing.n_rays=1024"]


def test_ground_beyond_the_design_range_aliases():
    path = scenario_path("tilted_ground.toml")
    with pytest.raises(UserError, match="beyond_range"):  # dropped, the flight's echo would be lost
        load_scenario(path, HIGH)
    sim = Simulation(load_scenario(path, [*HIGH, 'radar.beyond_range="alias"']))
    frame = next(iter(sim.frames()))
    fm = sim.setup.modes[0].fmcw
    tau = total_delays_s(fm, frame.paths)
    assert tau.min() > fm.blanking_s  # every echo is beyond the design range (623 m), none dropped
    x = frame.beat[0, 0]
    n = 8 * x.size
    spec = np.abs(np.fft.rfft(x * np.hanning(x.size), n))
    freqs = np.fft.rfftfreq(n, 1.0 / fm.sample_rate_hz)
    f_lead = float(aliased_beat_hz(fm.slope_hz_per_s * tau.min(), fm.sample_rate_hz, fm.sampling))
    # the extended return starts at the leading edge and spreads to longer delays: folded, to lower beats
    peak = freqs[np.argmax(spec)]
    assert f_lead - 10e3 < peak <= f_lead + 2e3
