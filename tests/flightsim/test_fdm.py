"""The JSBSim wrapper: scene frame on a curved planet, AGL, JSBSim's own NEU track, divergence, bad input."""

import math
import re
from pathlib import Path

import numpy as np
import pytest
import trimesh

from flightsim.bench.fdm import benchmark_fdm
from flightsim.errors import UserError
from flightsim.fdm import EARTH, FDM, MARS, DivergedError, InitialState, SceneFrame
from flightsim.fdm.autopilot import BankStep, Cruise
from flightsim.fdm.flight import fly

FRAME = SceneFrame(MARS, math.radians(18.4), math.radians(77.5), 0.0)


def _flat_mesh(half_m: float = 100e3) -> trimesh.Trimesh:
    v = np.array([[-half_m, -half_m, 0.0], [half_m, -half_m, 0.0], [half_m, half_m, 0.0], [-half_m, half_m, 0.0]])
    return trimesh.Trimesh(v, np.array([[0, 1, 2], [0, 2, 3]]), process=False)


def test_geodesy_round_trip():
    enu = np.array([[50e3, -20e3, 3000.0], [0.0, 0.0, 0.0], [-1e3, 7e3, -50.0]])
    lat, lon, h = FRAME.enu_to_geodetic(enu)
    assert np.allclose(FRAME.geodetic_to_enu(lat, lon, h), enu, atol=1e-6)


@pytest.mark.parametrize("d_m", [12e3, 50e3])
def test_raycast_agl_equals_jsbsim_agl_far_from_the_origin(d_m):
    """50 km out on Mars the tangent plane is 368 m above the ellipsoid: the written terrain carries it."""
    mesh = _flat_mesh()
    az = math.radians(60.0)
    start = (d_m * math.sin(az), d_m * math.cos(az), 3000.0)
    fdm = FDM("mars_airplane", FRAME)
    fdm.initialize(InitialState(start, heading_rad=az, airspeed_m_s=58.0))
    agl_jsb, agl_ray, drop = [], [], []

    def check(s):
        if round(s.time_s * 120) % 60:
            return
        loc, _, _ = mesh.ray.intersects_location([s.position_enu_m], [[0.0, 0.0, -1.0]])
        agl_ray.append(s.position_enu_m[2] - loc[0, 2])
        agl_jsb.append(s.height_agl_m)
        # geodetic height of the scene ground under the aircraft, computed independently
        _, _, h0 = FRAME.enu_to_geodetic([s.position_enu_m[0], s.position_enu_m[1], 0.0])
        drop.append((s.terrain_elevation_m, float(h0), math.hypot(*s.position_enu_m[:2])))

    fly(fdm, [Cruise(10.0, 3000.0, 58.0, az)], on_step=check, record_every=120)
    assert np.max(np.abs(np.array(agl_jsb) - np.array(agl_ray))) < 0.5
    terr, h0, dist = np.array(drop).T
    # the written elevation makes JSBSim's AGL (along the local normal) the scene's (along the scene's up):
    # it differs from the ground point's own geodetic height by H (1 - cos(d/R)) ~ H d^2 / 2R^2 (0.34 m here)
    tilt = dist / 3390e3
    assert np.allclose(h0 - terr, 3000.0 * tilt**2 / 2, atol=0.05)
    r = 3390e3  # local radius of curvature near 18 N, within 0.3 %
    assert terr == pytest.approx(dist**2 / (2 * r), rel=0.01, abs=0)


def test_enu_matches_jsbsim_from_start_neu_after_120_s():
    fdm = FDM("mars_airplane", FRAME)
    fdm.initialize(InitialState((0.0, 0.0, 3000.0), heading_rad=math.radians(30), airspeed_m_s=58.0))
    fly(fdm, [Cruise(40.0, 3000.0, 58.0, math.radians(30)), BankStep(40.0, 0.3, 3050.0, 58.0),
              Cruise(40.0, 3100.0, 60.0, math.radians(200))], record_every=120)
    s = fdm.state()
    assert s.time_s == pytest.approx(120.0, abs=0.02)
    neu = fdm.from_start_neu_m()
    enu = s.position_enu_m
    assert math.hypot(*enu[:2]) > 3000.0  # it went somewhere
    assert np.allclose([neu[1], neu[0], neu[2]], enu, atol=1.0)


def test_attitude_goes_to_the_scene_frame_through_ecef():
    """50 km north, flying level in the scene: JSBSim's local frame is tilted by d/R against the scene's."""
    fdm = FDM("mars_airplane", FRAME)
    s = fdm.initialize(InitialState((0.0, 50e3, 3000.0), heading_rad=0.0, airspeed_m_s=58.0))
    local_pitch = fdm["attitude/theta-rad"]
    tilt = 50e3 / 3390e3
    assert s.pitch_rad - local_pitch == pytest.approx(-tilt, rel=0.02, abs=0)
    # the initial velocity is horizontal in the scene, so it climbs by d/R in JSBSim's local frame
    assert abs(s.velocity_enu_m_s[2]) < 1e-6
    assert fdm["flight-path/gamma-rad"] == pytest.approx(tilt, rel=0.02, abs=0)


def test_divergence_raises_a_dedicated_error():
    fdm = FDM("earth_quad", SceneFrame(EARTH, 0.8, 0.1, 0.0))
    fdm.initialize(InitialState((0.0, 0.0, 100.0)))
    fdm.set_rotor_commands([1.0, 1.0, 0.0, 0.0])  # yaw torque and no opposition: spins up
    with pytest.raises(DivergedError) as e:
        fdm.run(30.0)
    assert "body rate" in e.value.reason and e.value.time_s < 30.0


def test_bad_input_names_the_field():
    with pytest.raises(UserError, match=r"^aircraft:"):
        FDM("no_such_plane", FRAME)
    with pytest.raises(UserError, match=r"^dt_s:"):
        FDM("mars_airplane", FRAME, dt_s=0.5)
    fdm = FDM("mars_airplane", FRAME)
    with pytest.raises(UserError, match=r"^position_enu_m:"):
        fdm.initialize(InitialState((0.0, float("nan"), 10.0)))
    with pytest.raises(UserError, match=r"^initial_state:"):
        fdm.step()


def test_benchmark_reports_steps_per_second():
    """The median of at least three timed blocks after a warm-up (no speed is asserted: that is the bench's)."""
    out = benchmark_fdm(seconds=0.05, block_steps=240)
    assert out["repeats"] >= 3 and out["steps"] == 240 * out["repeats"]
    assert math.isfinite(out["fdm_steps_per_s"]) and out["fdm_steps_per_s"] > 0
    assert out["realtime_factor"] == pytest.approx(out["fdm_steps_per_s"] * out["dt_s"])


def test_electric_throttle_step_is_ramped_by_the_wrapper():
    """JSBSim 1.3.3 integrates the propeller with P / omega: full throttle from 0 rpm blows up at once."""
    raw = FDM("mars_airplane", FRAME)
    raw.initialize(InitialState((0.0, 0.0, 3000.0), airspeed_m_s=58.0, trim=False))
    raw.exec["fcs/throttle-cmd-norm"] = 1.0
    with pytest.raises(DivergedError) as e:
        raw.run(5.0)
    assert e.value.time_s < 1.0
    fdm = FDM("mars_airplane", FRAME)
    fdm.initialize(InitialState((0.0, 0.0, 3000.0), airspeed_m_s=58.0, trim=False))
    fdm.set_throttle(1.0)
    fdm.run(1.0)
    assert fdm.throttle == pytest.approx(0.5, abs=0.01)  # 0.5 per second
    fdm.run(9.0)
    assert fdm.throttle == 1.0
    assert 3000.0 < fdm["propulsion/engine/propeller-rpm"] < 8000.0


@pytest.mark.slow
def test_fly_50_km_over_a_flat_scene_on_mars():
    """The long version of the AGL check: fly the whole 50 km (860 s of flight) instead of starting there."""
    mesh = _flat_mesh()
    fdm = FDM("mars_airplane", FRAME)
    fdm.initialize(InitialState((0.0, 0.0, 3000.0), heading_rad=math.radians(60.0), airspeed_m_s=58.0))
    err = []

    def check(s):
        if round(s.time_s * 120) % 1200:
            return
        loc, _, _ = mesh.ray.intersects_location([s.position_enu_m], [[0.0, 0.0, -1.0]])
        err.append(s.height_agl_m - (s.position_enu_m[2] - loc[0, 2]))

    log = fly(fdm, [Cruise(870.0, 3000.0, 58.0, math.radians(60.0))], on_step=check, record_every=1200)
    assert math.hypot(log["east_m"][-1], log["north_m"][-1]) > 50e3
    assert np.max(np.abs(err)) < 0.5
    assert np.max(np.abs(log["up_m"][log["time_s"] > 20.0] - 3000.0)) < 20.0
    # the scene's ground is 50 km out 368 m above the ellipsoid: the aircraft holding scene altitude climbs
    d = math.hypot(log["east_m"][-1], log["north_m"][-1])
    climb = log["altitude_geodetic_m"][-1] - log["up_m"][-1]
    assert climb == pytest.approx(d**2 / (2 * 3390e3), rel=0.01, abs=0)


def test_an_aircraft_file_that_asks_for_a_jsbsim_log_leaves_none_behind(tmp_path, monkeypatch):
    """JSBSim writes the <output> logs an aircraft file asks for (the JSBSim data's ball asks for BallOut.csv)
    into its root folder or the working directory; the wrapper turns them off, so a run writes nothing
    outside its --out."""
    import dataclasses

    import jsbsim

    from flightsim.fdm import aircraft

    log = Path(jsbsim.get_default_root_dir()) / "BallOut.csv"
    before = log.stat().st_mtime_ns if log.exists() else None
    quad = next(s for s in aircraft.AIRCRAFT.values() if s.data == "jsbsim")
    monkeypatch.setitem(aircraft.AIRCRAFT, "ball", dataclasses.replace(quad, name="ball"))
    monkeypatch.chdir(tmp_path)
    fdm = FDM("ball", SceneFrame(EARTH, math.radians(47.0), math.radians(8.0), 0.0))
    jsb = fdm.exec  # the ball has none of a multirotor's controls: JSBSim itself is run
    jsb["ic/h-sl-ft"] = 300.0
    jsb.run_ic()
    for _ in range(10):
        jsb.run()
    assert sorted(p.name for p in tmp_path.iterdir()) == []
    assert (log.stat().st_mtime_ns if log.exists() else None) == before


# ------------------------------------------------------------------------------------------ aircraft specs
_SPEC = """kind = "fixed_wing"
planet = "earth"
mass_kg = 2.0
wing_area_m2 = 0.4
span_m = 1.6
chord_m = 0.25
cruise_airspeed_m_s = 18
"""


def _write_spec(root: Path, name: str, text: str) -> Path:
    path = root / name / "spec.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_the_shipped_specs_are_read_with_the_types_of_their_fields():
    import dataclasses
    from typing import get_type_hints

    from flightsim.fdm import aircraft

    assert tuple(aircraft.AIRCRAFT) == aircraft.SHIPPED
    hints = get_type_hints(aircraft.AircraftSpec)
    for name, spec in aircraft.AIRCRAFT.items():
        assert spec.name == name
        for f in dataclasses.fields(spec):
            v = getattr(spec, f.name)
            if hints[f.name] is float:
                assert type(v) is float, (name, f.name)
        assert type(spec.inertia_kg_m2) is tuple and all(type(x) is float for x in spec.inertia_kg_m2)
        gains = spec.multirotor_gains if spec.kind == "multirotor" else spec.fixed_wing_gains
        assert isinstance(gains, aircraft.MultirotorGains if spec.kind == "multirotor" else aircraft.FixedWingGains)
        assert all(type(getattr(gains, f.name)) is float for f in dataclasses.fields(gains))
    # the glider is the airplane's airframe and names the airplane's gains instead of repeating them
    assert aircraft.AIRCRAFT["mars_glider"].fixed_wing_gains == aircraft.AIRCRAFT["mars_airplane"].fixed_wing_gains
    assert aircraft.AIRCRAFT["earth_quad"].inertia_kg_m2 == (0.020, 0.020, 0.035)


def test_a_spec_takes_its_name_from_its_directory_and_whole_numbers_as_floats(tmp_path):
    from flightsim.fdm.aircraft import read_spec

    spec = read_spec(_write_spec(tmp_path, "my_uav", _SPEC))
    assert spec.name == "my_uav"
    assert spec.cruise_airspeed_m_s == 18.0 and type(spec.cruise_airspeed_m_s) is float
    assert spec.fixed_wing_gains is None and spec.data == "flightsim"


def test_a_spec_may_share_another_aircrafts_gains(tmp_path):
    from flightsim.fdm.aircraft import AIRCRAFT, read_spec

    gains = AIRCRAFT["earth_uav"].fixed_wing_gains
    table = "\n".join(f"{k} = {v!r}" for k, v in vars(gains).items())
    _write_spec(tmp_path, "powered", _SPEC + "\n[fixed_wing_gains]\n" + table + "\n")
    glider = read_spec(_write_spec(tmp_path, "glider", _SPEC + 'fixed_wing_gains = "powered"\n'))
    assert glider.fixed_wing_gains == gains
    with pytest.raises(UserError, match=r"glider/spec\.toml: fixed_wing_gains: names no aircraft"):
        read_spec(_write_spec(tmp_path, "glider", _SPEC + 'fixed_wing_gains = "nothing_there"\n'))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ('mass_kg = "heavy"', "mass_kg: must be a finite number, got 'heavy'"),
        ("mass_kg = true", "mass_kg: must be a finite number, got True"),
        ("mass_kg = nan", "mass_kg: must be a finite number, got nan"),
        ("rotor_count = 4.0", "rotor_count: must be a whole number, got 4.0"),
        ("notes = 3", "notes: must be a string, got 3"),
        ("inertia_kg_m2 = [0.1, 0.1]", "inertia_kg_m2: must be a list of 3 numbers, got [0.1, 0.1]"),
        ('inertia_kg_m2 = [0.1, "a", 0.1]', "inertia_kg_m2[1]: must be a finite number, got 'a'"),
        ("mass = 2.0", "mass: not a field of AircraftSpec; one of"),
        ('name = "other"', "name: the aircraft's name is its directory's, 'bad'"),
        ("fixed_wing_gains = 1", "fixed_wing_gains: must be a table or the name of another aircraft, got 1"),
        ("[fixed_wing_gains]\npitch_kp = 0.5", "fixed_wing_gains.qbar_ref_pa: missing"),
        ("mass_kg = = 2", "not valid TOML: "),
    ],
)
def test_a_bad_spec_is_a_one_line_error_naming_the_file_and_the_field(tmp_path, change, message):
    from flightsim.fdm.aircraft import read_spec

    key = change.split("=")[0].strip()
    lines = [ln for ln in _SPEC.splitlines() if ln.split("=")[0].strip() != key]
    path = _write_spec(tmp_path, "bad", "\n".join([*lines, change]) + "\n")
    with pytest.raises(UserError) as err:
        read_spec(path)
    text = str(err.value)
    assert "\n" not in text
    assert text.startswith(f"{path}: ")
    assert message in text, text


def test_a_spec_without_a_required_field_names_it(tmp_path):
    from flightsim.fdm.aircraft import read_spec

    path = _write_spec(tmp_path, "bad", _SPEC.replace("span_m = 1.6\n", ""))
    with pytest.raises(UserError, match=r"bad/spec\.toml: span_m: missing$"):
        read_spec(path)


@pytest.mark.parametrize(
    ("field", "value"), [("kind", "blimp"), ("planet", "venus"), ("data", "web"), ("control", "wishes")]
)
def test_a_spec_names_the_choices_of_a_field_that_has_them(tmp_path, field, value):
    from flightsim.fdm.aircraft import read_spec

    lines = [ln for ln in _SPEC.splitlines() if not ln.startswith(f"{field} =")]
    path = _write_spec(tmp_path, "bad", "\n".join([*lines, f'{field} = "{value}"']) + "\n")
    with pytest.raises(UserError, match=rf"^{re.escape(str(path))}: {field}: must be one of \[.*\], got '{value}'$"):
        read_spec(path)
