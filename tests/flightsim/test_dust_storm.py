"""radar.dust_storm on a Mars flight: the echo's SNR falls by the storm's two-way loss (radar.dust); refused on
Earth."""

import pytest

from flightsim.errors import UserError
from flightsim.runner import Simulation
from flightsim.scenario import load_scenario
from flightsim.shipped import scenario

SHORT = ["output.rerun=false", "simulation.duration_s=0.3", "processing.n_rays=1024"]


def _snr(*more):
    frames = list(Simulation(load_scenario(scenario("mars_gust_doppler.toml"), [*SHORT, *more])).frames())
    return [f.estimates["snr_db"] for f in frames], [f.estimates["agl_true_m"] for f in frames]


def test_storm_takes_its_two_way_loss_off_the_snr():
    clear, agl = _snr()
    storm, _ = _snr('radar.dust_storm="large"', "radar.dust_zenith_db=30.0")  # ten large storms: 3.4 dB at 1.5 km
    alpha = 30.0 * (24.15 / 32.0) / 20_000.0  # dB/m one way at the preset's 24.15 GHz
    for c, s, h in zip(clear, storm, agl, strict=True):
        print(f"h = {h:.0f} m: SNR {c:.2f} -> {s:.2f} dB, predicted loss {2 * alpha * h:.2f} dB")
        assert c - s == pytest.approx(2 * alpha * h, abs=0.3)


def test_storm_refused_on_earth():
    with pytest.raises(UserError, match="dust_storm: a dust storm is a Mars option"):
        Simulation(load_scenario(scenario("tilted_ground.toml"), [*SHORT, 'radar.dust_storm="large"']))
