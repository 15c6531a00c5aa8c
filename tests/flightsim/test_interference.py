"""[[interference.sources]] in a run: the telemetry's i_over_n_db and i_over_n_array_db against the link budget of a
5G base station's out-of-band emission (the station beyond the scene's ground, so the line of sight is its one
path), the table's one-line errors, and a scenario without sources writing the columns it always wrote."""

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from flightsim.errors import UserError
from flightsim.runner import Simulation
from flightsim.scenario.loader import scenario_from_dict
from flightsim.shipped import scenario
from radar.constants import BOLTZMANN_J_K, SPEED_OF_LIGHT_M_S
from radar.frames import body_to_scene, true_nadir_body
from radar.propagation.frontend import _gain

STATION = {"type": "base_station_5g", "position_m": [150.0, 0.0, 0.0], "antenna_height_m": 10.0,
           "azimuth_deg": -90.0, "downtilt_deg": -18.0, "eirp_dbm_per_channel": 70.0,
           "channels_hz": [3.75e9, 3.93e9], "oob_dbm_per_mhz": 10.0}


def _data(sources, **sim):
    d = tomllib.loads(Path(scenario("fig12_geometry.toml")).read_text())
    d["simulation"].update(duration_s=0.3, **sim)
    d["aircraft"]["initial"] = {"position_enu_m": [0.0, 0.0, 60.0]}
    d["processing"]["n_rays"] = 1024
    d["output"] = {"rerun": False}
    if sources is not None:
        d["interference"] = {"sources": sources}
    return d


def _sim(sources, tmp=None):
    return Simulation(scenario_from_dict(_data(sources), base_dir=tmp or Path(scenario("fig12_geometry.toml")).parent))


def test_i_over_n_is_the_5g_link_budget():
    sim = _sim([STATION])
    src = sim.setup.interference.sources[0]
    mode = sim.setup.modes[0]
    kt = BOLTZMANN_J_K * mode.receiver.system_temperature_k
    lam = SPEED_OF_LIGHT_M_S / mode.fmcw.carrier_hz
    oob = 10 ** ((10.0 - 30) / 10) / 1e6
    frames = list(sim.frames())
    assert frames
    for f in frames:
        s = f.state
        r_radar = body_to_scene(s.roll_rad, s.pitch_rad, s.yaw_rad) @ sim.setup.r_mount
        ant = f.extras["antenna"]
        mast = np.array(src.positions_m[0])
        d = float(np.linalg.norm(mast - ant))
        u = (mast - ant) / d
        g_rx = float(_gain(mode.front.rx_patterns[0], u[None], r_radar)[0])
        g_src = float(src.pattern.gain(-u[None])[0])
        budget = oob * g_src * g_rx * (lam / (4 * math.pi * d)) ** 2 / kt
        e = f.estimates
        print(f"frame {f.index}: i_over_n_db {e['i_over_n_db']:.3f}, link budget {10 * math.log10(budget):.3f} dB; "
              f"array {e['i_over_n_array_db']:.2f} dB")
        assert e["i_over_n_valid"] and e["i_over_n_array_valid"]
        assert e["i_over_n_db"] == pytest.approx(10 * math.log10(budget), abs=0.5)
        # the array's nadir beam: the plane wave from the mast through the conventional beamformer
        arr = sim.setup.array
        r_est = body_to_scene(*f.attitude_estimate_rad) @ sim.setup.r_mount
        w = arr.steering(true_nadir_body(r_est), include_pattern=False)
        v = arr.steering(r_radar.T @ u, include_pattern=False)
        g_el = float(_gain(mode.front.rx_patterns[1], u[None], r_radar)[0])
        beam = oob * g_src * g_el * (lam / (4 * math.pi * d)) ** 2 * abs(np.conj(w) @ v) ** 2 / len(w) / kt
        assert e["i_over_n_array_db"] == pytest.approx(10 * math.log10(beam), abs=0.5)


def test_no_sources_no_columns():
    d = _data(None)
    d["expect"]["bounds"].append({"metric": "mean", "estimate": "i_over_n_db", "min": 0.0})
    with pytest.raises(UserError, match='i_over_n_db": written only with \\[\\[interference.sources\\]\\]'):
        scenario_from_dict(d, base_dir=Path(scenario("fig12_geometry.toml")).parent)
    names = {o.name for o in _sim(None).outputs()}
    assert "i_over_n_db" not in names and "snr_db" in names
    assert {"i_over_n_db", "i_over_n_valid", "i_over_n_array_db", "i_over_n_array_valid"} <= {
        o.name for o in _sim([STATION]).outputs()}


@pytest.mark.parametrize("source, match", [
    ({"type": "radar_jammer", "position_m": [0.0, 0.0, 0.0]}, "interference.sources.0"),
    ({**STATION, "channels_hz": [3.95e9]}, "interference.sources.0.*leaves 3.7-3.98 GHz"),
    ({**STATION, "oob_dbm_per_mhz": "high"}, "interference.sources.0.*oob_dbm_per_mhz"),
    ({"type": "fmcw_altimeter", "eirp_dbm": 20.0, "sweep_bandwidth_hz": 1e8, "modulation_hz": 500.0},
     "interference.sources.0.*position_m or trajectory_file"),
    ({"type": "cw", "position_m": [0.0, 0.0, 0.0], "eirp_dbm": 0.0, "if_frequency_hz": 1e5, "power": 1.0},
     "interference.sources.0.*power"),
])
def test_bad_sources_are_one_line_errors(source, match):
    with pytest.raises(UserError, match=match) as err:
        _sim([source])
    assert "\n" not in str(err.value)


def test_trajectory_file(tmp_path):
    alt = {"type": "fmcw_altimeter", "trajectory_file": "other.csv", "eirp_dbm": 20.0, "sweep_bandwidth_hz": 1.5e8,
           "modulation_hz": 800.0}
    (tmp_path / "other.csv").write_text("t,x,y,z\n0.0,20.0,0.0,80.0\n10.0,30.0,0.0,80.0\n")
    sim = _sim([alt], tmp_path)
    src = sim.setup.interference.sources[0]
    assert src.position_at(5.0) == pytest.approx([25.0, 0.0, 80.0], abs=1e-12)
    (tmp_path / "other.csv").write_text("time,x,y,z\n0.0,20.0,0.0,80.0\n")
    with pytest.raises(UserError, match='interference.sources.0.trajectory_file = "other.csv": the header must be '
                       "t,x,y,z"):
        _sim([alt], tmp_path)
    with pytest.raises(UserError, match="interference.sources.0.trajectory_file"):
        _sim([{**alt, "trajectory_file": "missing.csv"}], tmp_path)
