"""Kinematic mode: a JSBSim run written as a trajectory file and flown back reproduces its truth columns."""

import math

import numpy as np
import pytest

from flightsim.errors import UserError
from flightsim.fdm import FDM, MARS, InitialState, SceneFrame
from flightsim.fdm.autopilot import BankStep, Cruise, PitchStep
from flightsim.fdm.flight import fly
from flightsim.fdm.trajectory import (
    GEODETIC_COLUMNS,
    KinematicFlight,
    Trajectory,
    read_trajectory_csv,
    trajectory_from_log,
    write_trajectory_csv,
)
from radar.frames import body_to_ned

FRAME = SceneFrame(MARS, math.radians(18.4), math.radians(77.5), 0.0)


def _terrain(e, n):
    return 30.0 * math.sin(e / 500.0) + 0.01 * n


@pytest.fixture(scope="module")
def jsbsim_log():
    fdm = FDM("mars_airplane", FRAME, terrain=_terrain)
    fdm.initialize(InitialState((0.0, 0.0, 1500.0), heading_rad=0.5, airspeed_m_s=58.0))
    return fly(fdm, [Cruise(5.0, 1500.0, 58.0), BankStep(10.0, 0.4, 1500.0, 58.0), PitchStep(5.0, 0.12, 58.0)])


def test_jsbsim_run_flown_back_in_kinematic_mode_within_1_cm(jsbsim_log, tmp_path):
    log = jsbsim_log
    traj = trajectory_from_log(log)
    # the file holds every other sample (60 Hz); the replay runs at the simulation's 120 Hz
    sub = Trajectory(traj.time_s[::2], traj.position_enu_m[::2], traj.euler_rad[::2])
    path = tmp_path / "flight.csv"
    write_trajectory_csv(path, sub)
    kin = KinematicFlight(read_trajectory_csv(path, FRAME), FRAME, terrain=_terrain, dt_s=1.0 / 120.0)
    n = len(log) - 1
    pos, agl, att = np.empty((n, 3)), np.empty(n), np.empty((n, 3, 3))
    for k in range(n):
        s = kin.state()
        pos[k], agl[k] = s.position_enu_m, s.height_agl_m
        att[k] = body_to_ned(s.roll_rad, s.pitch_rad, s.yaw_rad)
        kin.step()
    truth = np.column_stack([log["east_m"], log["north_m"], log["up_m"]])[:n]
    assert np.max(np.linalg.norm(pos - truth, axis=1)) < 0.01
    assert np.max(np.abs(agl - log["height_agl_m"][:n])) < 0.01
    r_truth = np.array([body_to_ned(*e) for e in traj.euler_rad[:n]])
    ang = np.arccos(np.clip((np.einsum("nij,nij->n", att, r_truth) - 1.0) / 2.0, -1.0, 1.0))
    assert np.max(ang) < 1e-3
    # velocity is the spline's derivative: close to JSBSim's ground velocity
    s = KinematicFlight(sub, FRAME, terrain=_terrain).state()
    assert np.allclose(s.velocity_enu_m_s, [log["v_east_m_s"][0], log["v_north_m_s"][0], log["v_up_m_s"][0]],
                       atol=0.05)


def test_geodetic_trajectory_file(tmp_path):
    t = np.linspace(0.0, 10.0, 11)
    enu = np.column_stack([50.0 * t, 20e3 + 10.0 * t, 1000.0 - 2.0 * t])
    lat, lon, h = FRAME.enu_to_geodetic(enu)
    path = tmp_path / "geo.csv"
    with open(path, "w") as fh:
        fh.write(",".join(GEODETIC_COLUMNS) + "\n")
        for row in zip(t, np.degrees(lat), np.degrees(lon), h):
            fh.write(",".join(f"{x:.12f}" for x in row) + ",0,0,0\n")
    traj = read_trajectory_csv(path, FRAME)
    assert np.allclose(traj.position_enu_m, enu, atol=1e-3)
    # level against the local vertical 20 km north: pitched by -d/R against the scene's axes
    assert traj.euler_rad[0, 1] == pytest.approx(-20e3 / 3390e3, rel=0.02, abs=0)


def test_bad_trajectory_files(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("time,x,y\n1,2,3\n")
    with pytest.raises(UserError, match=r"bad\.csv: header"):
        read_trajectory_csv(p, FRAME)
    with pytest.raises(UserError, match=r"^trajectory.time_s:"):
        Trajectory(np.array([0.0, 1.0, 1.0, 2.0]), np.zeros((4, 3)), np.zeros((4, 3)))
