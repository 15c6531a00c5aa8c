"""Autopilots: multirotor descent and touchdown (FCL on a slope), fixed-wing steps, altitude source, approach."""

import math
from pathlib import Path

import fcl
import jsbsim
import numpy as np
import pytest
import trimesh

from flightsim.errors import UserError
from flightsim.fdm import EARTH, FDM, MARS, InitialState, SceneFrame
from flightsim.fdm.autopilot import Approach, BankStep, Climb, Cruise, Hover, PitchStep, Translate, VerticalDescent
from flightsim.fdm.flight import fly
from radar.frames import body_to_ned

EARTH_FRAME = SceneFrame(EARTH, math.radians(45.0), math.radians(7.0), 0.0)
MARS_FRAME = SceneFrame(MARS, math.radians(18.4), math.radians(77.5), 0.0)


def _has_jsbsim_f450() -> bool:
    return (Path(jsbsim.get_default_root_dir()) / "aircraft" / "F450" / "F450.xml").is_file()


@pytest.mark.parametrize(
    "aircraft",
    ["earth_quad", pytest.param("F450", marks=pytest.mark.skipif(not _has_jsbsim_f450(), reason="no F450"))],
)
def test_multirotor_descends_from_100_m_and_touches_down_at_the_commanded_rate(aircraft):
    """Our quadrotor and JSBSim's own F450 example (loaded from the installed jsbsim package)."""
    fdm = FDM(aircraft, EARTH_FRAME)
    fdm.initialize(InitialState((0.0, 0.0, 100.0)))
    rate = 1.5
    log = fly(fdm, [Hover(2.0), VerticalDescent(rate)])
    assert log.end_reason == "touchdown"
    first = int(np.argmax(log["wow"] > 0))
    assert log["up_m"][0] == pytest.approx(100.0)
    assert -log["v_up_m_s"][first] == pytest.approx(rate, rel=0.10, abs=0)
    # hover throttle: 1.5 kg on 4 x 9 N, m g / (4 T_max) = 0.41; the F450 example also hovers at 0.41
    assert log["throttle"][100] == pytest.approx(0.41, rel=0.02, abs=0)


def test_multirotor_translates_and_holds():
    fdm = FDM("earth_quad", EARTH_FRAME)
    fdm.initialize(InitialState((0.0, 0.0, 30.0)))
    log = fly(fdm, [Translate((40.0, -20.0, 35.0), 5.0), Hover(5.0)], record_every=6)
    end = np.array([log["east_m"][-1], log["north_m"][-1], log["up_m"][-1]])
    assert np.allclose(end, [40.0, -20.0, 35.0], atol=0.5)
    speed = np.hypot(log["v_east_m_s"], log["v_north_m_s"])
    assert 4.0 < speed.max() < 5.5


def _slope_mesh(slope_rad: float, half: float = 20.0) -> trimesh.Trimesh:
    """A plane falling towards +east: z = -tan(slope) x."""
    xy = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
    v = np.column_stack([xy, -math.tan(slope_rad) * xy[:, 0]])
    return trimesh.Trimesh(v, np.array([[0, 1, 2], [0, 2, 3]]), process=False)


def test_on_a_10_degree_slope_fcl_decides_which_gear_touches_first():
    """JSBSim's ground is one level plane under the CG, so its four feet touch together; FCL contact of each
    foot with the slope mesh orders them: the feet over the higher (uphill) ground touch first, the downhill
    ones after a further drop of 2 x 0.12 m x tan(10 deg), i.e. Delta t = 0.042 m / v."""
    slope = math.radians(10.0)
    mesh = _slope_mesh(slope)
    bvh = fcl.BVHModel()
    bvh.beginModel(len(mesh.vertices), len(mesh.faces))
    bvh.addSubModel(mesh.vertices, mesh.faces)
    bvh.endModel()
    ground = fcl.CollisionObject(bvh, fcl.Transform())
    # JSBSim's level plane would hold the aircraft up once the CG is 0.15 m above the slope under it (all feet
    # at once): lower it by 0.5 m so that only FCL contact decides
    fdm = FDM("earth_quad", EARTH_FRAME, terrain=lambda e, n: -math.tan(slope) * e - 0.5)
    fdm.initialize(InitialState((0.0, 0.0, 3.0)))
    gear = fdm.gear_points_body()  # FRD, metres
    feet = [fcl.CollisionObject(fcl.Sphere(0.005), fcl.Transform()) for _ in gear]
    first_touch = [None] * len(gear)
    rate = 0.5

    def check(s):
        r_bn = body_to_ned(s.roll_rad, s.pitch_rad, s.yaw_rad)  # body -> scene NED
        ned = gear @ r_bn.T
        enu = s.position_enu_m + ned[:, [1, 0, 2]] * [1.0, 1.0, -1.0]
        for i, p in enumerate(enu):
            if first_touch[i] is None:
                feet[i].setTranslation(p)
                if fcl.collide(feet[i], ground, fcl.CollisionRequest(), fcl.CollisionResult()):
                    first_touch[i] = s.time_s

    fly(fdm, [Hover(1.0), VerticalDescent(rate, duration_s=6.5)], on_step=check)
    assert all(t is not None for t in first_touch)
    t = np.array(first_touch)
    uphill = gear[:, 1] < 0.0  # body y is east at yaw 0; the ground rises towards west
    assert t[uphill].max() < t[~uphill].min()
    gap = t[~uphill].min() - t[uphill].max()
    assert gap == pytest.approx(2 * 0.12 * math.tan(slope) / rate, rel=0.2, abs=0)


def test_pitch_and_bank_steps_for_doppler_studies():
    fdm = FDM("mars_airplane", MARS_FRAME)
    fdm.initialize(InitialState((0.0, 0.0, 3000.0), airspeed_m_s=58.0))
    log = fly(fdm, [Cruise(10.0, 3000.0, 58.0, 0.0), PitchStep(8.0, 0.15, 58.0), BankStep(15.0, 0.35, 3000.0, 58.0)],
              record_every=6)
    t, seg = log["time_s"], log["segment"]
    pitch_late = (seg == 1) & (t > t[seg == 1][0] + 4.0)
    assert np.max(np.abs(log["pitch_rad"][pitch_late] - 0.15)) < 0.02
    bank_late = (seg == 2) & (t > t[seg == 2][0] + 5.0)
    assert np.max(np.abs(log["roll_rad"][bank_late] - 0.35)) < 0.04
    last = (seg == 2) & (t > t[seg == 2][-1] - 5.0)
    assert np.mean(log["roll_rad"][last]) == pytest.approx(0.35, abs=0.02)


def test_climb_at_the_commanded_rate_to_an_altitude():
    fdm = FDM("mars_airplane", MARS_FRAME)
    fdm.initialize(InitialState((0.0, 0.0, 3000.0), airspeed_m_s=58.0))
    log = fly(fdm, [Cruise(10.0, 3000.0, 58.0), Climb(2.0, 60.0, altitude_m=3150.0), Cruise(20.0, 3150.0, 60.0)],
              record_every=6)
    climb = log["segment"] == 1
    mid = climb & (log["up_m"] > 3040.0) & (log["up_m"] < 3110.0)
    assert np.mean(log["v_up_m_s"][mid]) == pytest.approx(2.0, rel=0.1, abs=0)
    assert log["up_m"][-1] == pytest.approx(3150.0, abs=3.0)


def test_heading_change_and_selectable_altitude_source():
    fdm = FDM("mars_airplane", MARS_FRAME)
    fdm.initialize(InitialState((0.0, 0.0, 2000.0), heading_rad=0.0, airspeed_m_s=58.0))
    # an altimeter reading 40 m high: the aircraft settles 40 m below the commanded altitude
    log = fly(fdm, [Cruise(90.0, 2000.0, 58.0, math.radians(60.0))],
              altitude_source=lambda s: s.position_enu_m[2] + 40.0, record_every=12)
    assert log["up_m"][-1] == pytest.approx(1960.0, abs=3.0)
    assert log["yaw_rad"][-1] == pytest.approx(math.radians(60.0), abs=math.radians(2.0))


def test_fixed_wing_glide_slope_and_flare():
    fdm = FDM("earth_uav", EARTH_FRAME)
    slope = math.radians(4.0)
    fdm.initialize(InitialState((0.0, -1000.0, 50.0), heading_rad=0.0, airspeed_m_s=16.0))
    aim_n = -1000.0 + 50.0 / math.tan(slope)
    path_err = []

    def on_path(s):
        along = s.position_enu_m[1] - aim_n
        if s.position_enu_m[1] > -700.0 and s.height_agl_m > 5.0:
            path_err.append(s.position_enu_m[2] + along * math.tan(slope))

    log = fly(fdm, [Cruise(10.0, 50.0, 16.0, 0.0), Approach((0.0, aim_n, 0.0), 0.0, slope, 14.0)], on_step=on_path)
    assert log.end_reason == "touchdown"
    first = int(np.argmax(log["wow"] > 0))
    assert np.max(np.abs(path_err)) < 5.0
    assert log["north_m"][first] == pytest.approx(aim_n, abs=40.0)
    assert abs(log["east_m"][first]) < 3.0
    assert -log["v_up_m_s"][first] < 1.3  # at or below the glide's 14 m/s x sin 4 deg = 0.98 m/s, plus margin


def test_wrong_segment_for_the_aircraft_is_a_user_error():
    fdm = FDM("earth_quad", EARTH_FRAME)
    fdm.initialize(InitialState((0.0, 0.0, 10.0)))
    with pytest.raises(UserError, match=r"^plan\[0\]:"):
        fly(fdm, [Cruise(1.0, 10.0, 5.0)])
