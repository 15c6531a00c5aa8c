"""A fixed wing flying into the scene ends the run as a crash: ``end_reason == "crash"``, ``summary["crash"]``
with the time and the object hit (terrain layer or building), the frames before it on disk, the crash in
the recording's ``events``. The collision world watches every FDM step, so the crash is found between
radar frames, and a frame whose ramps the aircraft did not survive is not measured."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from flightsim.record.rerun_log import read_rrd
from flightsim.record.telemetry import read_telemetry
from flightsim.runner import Simulation
from flightsim.scenario import scenario_from_dict


def glider_into_the_plain(start_agl_m: float = 10.0, frame_rate_hz: float = 20.0) -> dict:
    """The Mars glider from 10 m over a flat plain, 8 deg nose down at 75 m/s into it (it hits the ground
    sinking 7.6 m/s about 1.1 s later). mars_20hz's triangle lasts 50 ms: at 20 Hz every instant lies in
    some frame's ramps."""
    return {
        "simulation": {"name": "glider_crash", "planet": "mars", "duration_s": 30.0, "seed": 3,
                       "origin_lat_deg": -4.6, "origin_lon_deg": 137.4},
        "aircraft": {"model": "mars_glider",
                     "initial": {"position_enu_m": [-2000.0, 0.0, start_agl_m], "heading_deg": 90.0,
                                 "airspeed_m_s": 75.0, "flight_path_deg": -8.0},
                     "plan": [{"type": "pitch_step", "duration_s": 600.0, "pitch_deg": -8.0, "airspeed_m_s": 75.0}]},
        "terrain": {"layers": [{"type": "flat", "name": "plain", "size_m": [6000.0, 1000.0],
                                "material": "mars_regolith"}]},
        "radar": {"preset": "mars_20hz", "frame_rate_hz": frame_rate_hz, "array": {"type": "none"}},
        "processing": {"n_rays": 512, "max_bounces": 1, "single_dynamic_range_db": 6.0},
        "output": {"max_rays": 10},
        "expect": {"crash": True},
    }


def test_mars_glider_into_the_ground_is_a_crash(tmp_path):
    sim = Simulation(scenario_from_dict(glider_into_the_plain()))
    table, summary = sim.run(tmp_path)
    assert summary["end_reason"] == "crash" and "error" not in summary
    crash = summary["crash"]
    assert crash["object"] == "plain"
    assert summary["expect"]["events"][0]["pass"]
    # the frames before the crash are on disk, every one of them before it
    on_disk = read_telemetry(tmp_path)
    assert on_disk.num_rows == table.num_rows == summary["frames"] > 15
    t = np.asarray(on_disk.column("sim_time_s").to_numpy())
    np.testing.assert_allclose(np.diff(t), 0.05, atol=1e-9)
    assert t[-1] < crash["time_s"] < t[-1] + 0.1  # the frame in flight at the crash is not measured
    # kinematics: the last frame's true AGL (antenna at the CG) and sink rate put the skids (10 cm below
    # the CG) on the ground within a step or two (8.3 ms) of the reported time, sinking far beyond 3 m/s
    agl = on_disk.column("agl_true_m").to_numpy()[-1]
    vz = on_disk.column("vz_true_mps").to_numpy()[-1]
    assert crash["time_s"] == pytest.approx(t[-1] + (agl - 0.10) / -vz, abs=0.02)
    assert crash["vertical_speed_mps"] == pytest.approx(vz, abs=1.0) and vz < -6.0
    assert summary["sim_time_s"] == pytest.approx(t[-1])
    assert json.loads((tmp_path / "summary.json").read_text())["crash"] == crash
    rrd = read_rrd(tmp_path / "recording.rrd")
    assert rrd.frames == on_disk.num_rows
    events = [t for t in rrd.texts["events"] if not t.startswith(("start:", "end:"))]  # beside the run's own
    assert len(events) == 1 and events[0].startswith("crash at") and rrd.texts["events"][-1].startswith("end: crash")


def test_a_frame_in_flight_at_the_crash_would_see_echoes_from_inside_the_ground():
    """Why the frame in flight is dropped: measured at its start, its ramps run the antenna into the plain
    and the synthesis refuses the negative delays (the run used to end with "error")."""
    from radar.errors import ConfigError

    sim = Simulation(scenario_from_dict(glider_into_the_plain()))
    sim.setup = dataclasses.replace(sim.setup, frame_time_s=0.0)  # measure each frame at once, as before
    with pytest.raises(ConfigError, match="delay becomes negative"):
        list(sim.frames())


def test_fixed_wing_into_a_building_names_the_building(tmp_path):
    """earth_uav cruising at 20 m towards a 40 m block 120 m ahead: the crash object is the block."""
    data = {
        "simulation": {"name": "uav_into_building", "duration_s": 20.0, "seed": 2, "origin_lat_deg": 47.0},
        "aircraft": {"model": "earth_uav",
                     "initial": {"position_enu_m": [-120.0, 0.0, 20.0], "heading_deg": 90.0, "airspeed_m_s": 18.0},
                     "plan": [{"type": "cruise", "duration_s": 60.0, "altitude_m": 20.0, "airspeed_m_s": 18.0,
                               "heading_deg": 90.0}]},
        "terrain": {"layers": [{"type": "flat", "name": "field", "size_m": 600.0},
                               {"type": "boxes", "name": "block",
                                "boxes": [{"center_m": [10.0, 0.0], "size_m": [20.0, 40.0], "height_m": 40.0}]}]},
        "radar": {"preset": "itu_altimeter", "frame_rate_hz": 5.0, "array": {"type": "none"}},
        "processing": {"n_rays": 512, "max_bounces": 1},
        "output": {"rerun": False},
    }
    table, summary = Simulation(scenario_from_dict(data)).run(tmp_path)
    assert summary["end_reason"] == "crash"
    assert summary["crash"]["object"] == "block"
    # the wall is at east = 0: 120 m minus the half box at 18 m/s
    assert summary["crash"]["time_s"] == pytest.approx((120.0 - 0.2) / 18.0, abs=0.3)
    assert table.num_rows == summary["frames"] > 25
    assert np.all(table.column("clearance_m").to_numpy() > 0.0)


def test_no_frame_is_dropped_when_the_ramps_fill_the_frame_to_within_one_fdm_step():
    """mars_20hz's 50 ms triangle in a 50 ms frame with a 150 Hz FDM (6.67 ms steps, not a divisor of the
    frame): the next frame falls due before the pending one's ramps are seen flown, and that frame is
    measured then, not overwritten: 0.6 s give 12-13 frames at 50 ms +/- one FDM step, not 7."""
    data = glider_into_the_plain(start_agl_m=200.0)
    data["simulation"].update(duration_s=0.6, fdm_rate_hz=150.0)
    sim = Simulation(scenario_from_dict(data))
    t = np.array([f.estimates["sim_time_s"] for f in sim.frames()])
    assert 12 <= t.size <= 13
    assert np.all(np.abs(np.diff(t) - 0.05) <= 1.0 / 150.0 + 1e-9)
