"""Closed-loop landings: the flight control flies on an altitude source (the truth, the radar's estimates, the
barometer). The estimate bus (latency, hold, coast, the safe fallback), the barometer, the landing block of the
summary, a multirotor descent and a fixed-wing approach on each source, the urban street's single antenna, and
one-line errors for bad sources."""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest

from flightsim.errors import UserError
from flightsim.fdm import EARTH, FDM, InitialState, SceneFrame, aircraft_spec
from flightsim.fdm.autopilot import ALTITUDE_SOURCES, Approach, Cruise, Hover, Translate, VerticalDescent
from flightsim.fdm.baro import Barometer, pressure_altitude_m, standard_pressure_pa
from flightsim.fdm.flight import fly
from flightsim.flying import EstimateBus, planned_landing_point
from flightsim.runner import Simulation
from flightsim.scenario import load_scenario, scenario_from_dict
from flightsim.scenario.schema import AltitudeSourceName
from flightsim.sinks.summary import landing
from tests.flightsim.test_golden import ROOT
from tests.flightsim.test_runner import hover_data

URBAN = ROOT / "scenarios" / "earth_landing_urban.toml"


def descent_data(source: str, *, start_m: float = 15.0, bias_m: float = 0.0, seed: int = 5, duration_s: float = 30.0,
                 **segment) -> dict:
    """The earth quad over flat ground: a second's hover, then a 2.5 m/s descent flaring below 4 m, both on
    ``source``; the single antenna only (no array), 1024 rays."""
    d = hover_data(duration_s=duration_s, seed=seed)
    d["aircraft"]["initial"]["position_enu_m"] = [0.0, 0.0, start_m]
    down = {"type": "vertical_descent", "rate_m_s": 2.5, "flare_height_m": 4.0, "altitude_source": source, **segment}
    hover = {"type": "hover", "duration_s": 1.0, "altitude_source": source}
    if bias_m:
        down["baro_bias_m"] = hover["baro_bias_m"] = bias_m
    d["aircraft"]["plan"] = [hover, down]
    d["radar"]["array"] = {"type": "none"}
    d["processing"]["n_rays"] = 1024
    d["expect"] = {}
    return d


def approach_data(source: str, *, bias_m: float = 0.0, seed: int = 3) -> dict:
    """The earth UAV at 14 m/s on a 4 deg path from 30 m, 600 m out, over flat ground, on ``source``."""
    aim_n = -600.0 + 30.0 / math.tan(math.radians(4.0))
    plan = [{"type": "cruise", "duration_s": 3.0, "altitude_m": 30.0, "airspeed_m_s": 14.0, "heading_deg": 0.0},
            {"type": "approach", "touchdown_enu_m": [0.0, aim_n, 0.0], "heading_deg": 0.0, "slope_deg": 4.0,
             "airspeed_m_s": 14.0}]
    for seg in plan:
        seg["altitude_source"] = source
        if bias_m:
            seg["baro_bias_m"] = bias_m
    d = descent_data(source, seed=seed, duration_s=60.0)
    d["aircraft"] = {"model": "earth_uav", "plan": plan,
                     "initial": {"position_enu_m": [0.0, -600.0, 30.0], "heading_deg": 0.0, "airspeed_m_s": 14.0}}
    d["terrain"]["layers"][0]["size_m"] = 1200.0
    d["radar"]["mount"] = {"position_m": [0.0, 0.0, 0.05]}
    return d


def fly_run(data: dict, out=None):
    """(Simulation after the run, the summary's landing block, the frames' rows)."""
    sim = Simulation(scenario_from_dict(data))
    if out is not None:
        _, summary = sim.run(out)
        return sim, summary["landing"], None
    rows = [f.estimates for f in sim.frames()]
    return sim, landing(sim), rows


# ------------------------------------------------------------------------------------------- the pieces
def test_sources_are_the_same_in_the_schema_and_the_autopilot():
    assert AltitudeSourceName.__args__ == ALTITUDE_SOURCES


def test_bad_altitude_source_is_a_one_line_error_naming_the_field():
    d = descent_data("truth")
    d["aircraft"]["plan"][1]["altitude_source"] = "radar"
    with pytest.raises(UserError) as err:
        scenario_from_dict(d)
    assert "\n" not in str(err.value)
    assert str(err.value).startswith('<dict>: aircraft.plan.1.altitude_source = "radar":')
    d = descent_data("single")
    d["aircraft"]["plan"][1]["baro_bias_m"] = 2.0
    with pytest.raises(UserError, match=r"aircraft\.plan\.1\.baro_bias_m = 2\.0: .*'baro'$"):
        scenario_from_dict(d)
    with pytest.raises(UserError, match=r"^plan\.altitude_source: one of truth, .*got 'sonar'$"):
        Hover(1.0, altitude_source="sonar")
    # fly() flies the truth: a closed-loop segment there names what it needs
    fdm = FDM("earth_quad", SceneFrame(EARTH, math.radians(45.0), math.radians(7.0), 0.0))
    fdm.initialize(InitialState((0.0, 0.0, 10.0)))
    with pytest.raises(UserError, match=r"^plan: altitude_source 'single' needs the estimates of a run"):
        fly(fdm, [VerticalDescent(1.0, altitude_source="single")])


def test_a_source_whose_columns_the_run_does_not_write_is_refused_at_build(monkeypatch):
    from flightsim import estimators

    monkeypatch.delitem(estimators.ESTIMATORS, "array_track")  # a registry without the array's tracker
    with pytest.raises(UserError) as err:
        Simulation(scenario_from_dict(descent_data("array_track")))
    assert "\n" not in str(err.value)
    assert 'aircraft.plan.0.altitude_source = "array_track": this run writes no agl_array_track_m' in str(err.value)


def test_the_bus_holds_each_word_from_the_frame_time_plus_latency_and_coasts_to_safe():
    class S:  # the two fields of a FlightState the bus reads
        def __init__(self, t):
            self.time_s, self.pressure_pa = t, math.nan

    seg = VerticalDescent(1.0, altitude_source="single")
    bus = EstimateBus(["single"], 0.02, 1.0, (0.0, 0.0, 0.1), site_ground_m=2.0)
    assert bus.read(seg, S(0.0)).safe and math.isnan(bus.read(seg, S(0.0)).height_m)  # nothing yet
    row = {"agl_slant_corrected_m": 10.0, "agl_single_valid": True, "vz_single_mps": -1.0, "vz_single_valid": True}
    bus.hand_over(0.0, row, (0.0, 0.0, 0.0))
    assert bus.read(seg, S(0.015)).safe  # not readable before 0.02 s
    r = bus.read(seg, S(0.02))
    # the antenna sits 0.1 m below the CG: the CG is 10.1 m up, 12.1 m in scene altitude over the 2 m site
    assert (r.height_m, r.altitude_m, r.vz_m_s, r.safe) == pytest.approx((10.1, 12.1, -1.0, False))
    # tilted 60 deg, the antenna is only 0.05 m below the CG
    bus.hand_over(0.1, {**row, "agl_slant_corrected_m": 9.0}, (math.radians(60.0), 0.0, 0.0))
    assert bus.read(seg, S(0.12)).height_m == pytest.approx(9.05)
    # invalid (the flag, or NaN): the height holds, the vertical speed is not flown, until the coast time
    bus.hand_over(0.2, {**row, "agl_single_valid": False}, (0.0, 0.0, 0.0))
    bus.hand_over(0.3, {**row, "agl_slant_corrected_m": math.nan}, (0.0, 0.0, 0.0))
    bus.hand_over(0.4, {**row, "agl_slant_corrected_m": 8.0, "vz_single_valid": False}, (0.0, 0.0, 0.0))
    r = bus.read(seg, S(0.35))
    assert r.height_m == pytest.approx(9.05) and math.isnan(r.vz_m_s) and not r.safe
    r = bus.read(seg, S(0.42))  # a height without its vertical speed
    assert r.height_m == pytest.approx(8.1) and math.isnan(r.vz_m_s)
    assert not bus.read(seg, S(1.42)).safe and bus.read(seg, S(1.43)).safe  # 1 s after 0.42 s


def test_a_trackers_word_is_run_on_with_its_own_rate_between_words():
    """A track's word (height and rate) is propagated by the flight control at every step: 0.08 s after the word
    of a frame at 0.1 s, sinking at 2.5 m/s, the height read is 0.2 m below the word's (0.25 m at the next
    frame's time, the staleness a held word had); the raw single antenna's word is held as it came."""
    class S:
        def __init__(self, t):
            self.time_s, self.pressure_pa = t, math.nan

    seg = VerticalDescent(1.0, altitude_source="array_track")
    bus = EstimateBus(["array_track", "single"], 0.02, 1.0, (0.0, 0.0, 0.0), site_ground_m=0.0)
    row = {"agl_array_track_m": 5.0, "vz_array_track_mps": -2.5, "array_track_valid": True,
           "agl_slant_corrected_m": 5.0, "agl_single_valid": True, "vz_single_mps": -2.5, "vz_single_valid": True}
    bus.hand_over(0.1, row, (0.0, 0.0, 0.0))
    assert bus.read(seg, S(0.12)).height_m == pytest.approx(5.0 - 2.5 * 0.02, rel=1e-12, abs=0)
    assert bus.read(seg, S(0.18)).height_m == pytest.approx(5.0 - 2.5 * 0.08, rel=1e-12, abs=0)
    single = VerticalDescent(1.0, altitude_source="single")
    assert bus.read(single, S(0.18)).height_m == 5.0


def test_barometer_inverts_the_standard_atmosphere_and_reads_jsbsim_to_the_millimetre():
    for planet, h in (("earth", np.array([-100.0, 0.0, 500.0, 3000.0])), ("mars", np.array([-2000.0, 0.0, 3000.0]))):
        np.testing.assert_allclose(pressure_altitude_m(planet, standard_pressure_pa(planet, h)), h, atol=1e-6)
    assert standard_pressure_pa("earth", 0.0) == pytest.approx(101_325.0)
    assert standard_pressure_pa("earth", 1000.0) == pytest.approx(89_876.0, abs=5.0)  # ISA table: 89 875 Pa
    frame = SceneFrame(EARTH, math.radians(48.0), math.radians(11.0), 500.0)
    fdm = FDM("earth_quad", frame)
    s0 = fdm.initialize(InitialState((0.0, 0.0, 100.0)))
    baro = Barometer("earth", 0.0, 1000.0, np.random.default_rng(0))
    baro.set_site(s0.pressure_pa, 100.0)
    err = []
    fly(fdm, [VerticalDescent(5.0)], on_step=lambda s: err.append(baro.height_m(s.time_s, s.pressure_pa) -
                                                                  s.position_enu_m[2]))
    assert len(err) > 200 and np.max(np.abs(err)) < 2e-3
    # the site's setting absorbs the 4 cm between JSBSim's altitude above sea level and the geodetic height
    assert baro.reference_pressure_pa == pytest.approx(standard_pressure_pa("earth", 500.0), abs=0.6)


def test_barometer_noise_is_its_own_seeded_stream_held_at_its_rate():
    def readings(seed):
        b = Barometer("earth", 0.5, 25.0, np.random.default_rng(seed))
        b.set_site(101_325.0, 0.0)
        return np.array([b.height_m(t, 101_325.0) for t in np.arange(0.0, 1.0, 1.0 / 120.0)])

    a = readings(1)
    np.testing.assert_array_equal(a, readings(1))
    assert not np.array_equal(a, readings(2))
    assert len(np.unique(a)) == 25 and 0.2 < np.std(a) < 1.0  # 25 readings a second, held between
    # the barometer's stream is a fifth child: the first four are those of spawn(4), draw for draw
    five, four = np.random.SeedSequence(7).spawn(5), np.random.SeedSequence(7).spawn(4)
    for x, y in zip(five, four):
        assert np.array_equal(x.generate_state(4), y.generate_state(4))


def test_planned_landing_point():
    init = (1.0, 2.0, 30.0)
    assert list(planned_landing_point([Hover(1.0), VerticalDescent(1.0)], init)) == [1.0, 2.0]
    assert list(planned_landing_point([Translate((5.0, 6.0, 10.0), 2.0), VerticalDescent(1.0)], init)) == [5.0, 6.0]
    assert list(planned_landing_point([Cruise(3.0, 30.0, 14.0), Approach((0.0, -171.0, 0.0), 0.0, 0.07, 14.0)],
                                      init)) == [0.0, -171.0]
    assert planned_landing_point([Cruise(3.0, 30.0, 14.0)], init) is None


def test_the_airframes_sink_limits():
    assert aircraft_spec("earth_quad").landing_sink_limit_m_s == 1.5
    assert aircraft_spec("F450").landing_sink_limit_m_s == 1.5
    for name in ("earth_uav", "mars_airplane", "mars_glider"):
        assert aircraft_spec(name).landing_sink_limit_m_s == 3.05


def test_a_frame_loop_flying_on_the_radar_is_serial():
    assert Simulation(scenario_from_dict(descent_data("truth")), pipeline=True)._pipelined()
    for source in ("single", "baro"):
        sim = Simulation(scenario_from_dict(descent_data(source)), pipeline=True)
        assert sim._pipelined() is (source == "baro")


# ------------------------------------------------------------------------------------- multirotor descent
@pytest.mark.parametrize("source", ["single", "single_track"])
def test_multirotor_descends_on_the_single_antenna_and_touches_down_softly(source, tmp_path):
    """Flat ground, 2.5 m/s flaring below 4 m: the truth touches down at 0.34 m/s, the single antenna at 0.66 m/s
    and its track at 0.65 m/s (the estimate held through the last 0.36 m, below the single antenna's 0.3 m
    minimum range: 0.3 + 0.36 / 1 s)."""
    _, truth, _ = fly_run(descent_data("truth"))
    _, single, _ = fly_run(descent_data(source), tmp_path)
    assert truth["contact"] == single["contact"] == "touchdown"
    assert -0.5 < truth["vertical_speed_mps"] < -0.2
    assert -1.0 < single["vertical_speed_mps"] < -0.3 and not single["hard_landing"]
    assert single["altitude_source"] == source and single["hit"] == "flat_0" and single["sink_limit_mps"] == 1.5
    assert single["distance_from_planned_m"] < 0.05 and single["horizontal_speed_mps"] < 0.05
    on_disk = json.loads((tmp_path / "summary.json").read_text())["landing"]
    assert on_disk["time_s"] == single["time_s"] and on_disk["planned_position_en_m"] == [0.0, 0.0]


@pytest.mark.slow  # a baseline, not the altimeter: with the slow runs
def test_a_barometer_biased_2_m_touches_down_hard_or_stops_short():
    """Unbiased, the barometer lands as the truth does (0.35 m/s at 7.6 s). Reading 2 m high, the flare is still at
    the descent rate at contact: 2.5 m/s, hard for the quad's 1.5 m/s. Reading 2 m low, the flare ends 2 m above
    the street: it sinks the last 2 m at the 0.3 m/s touchdown rate and lands 7 s later."""
    _, truth, _ = fly_run(descent_data("truth"))
    _, baro, _ = fly_run(descent_data("baro"))
    _, high, _ = fly_run(descent_data("baro", bias_m=2.0))
    _, low, _ = fly_run(descent_data("baro", bias_m=-2.0))
    assert baro["vertical_speed_mps"] == pytest.approx(truth["vertical_speed_mps"], abs=0.1)
    assert high["hard_landing"] and high["vertical_speed_mps"] < -2.0
    assert not low["hard_landing"] and low["vertical_speed_mps"] > -0.4
    assert low["time_s"] > truth["time_s"] + 5.0


def test_without_an_estimate_the_multirotor_holds_its_height():
    """A single antenna gated out below 50 m never gives an estimate: the descent holds vz = 0 (the safe
    behaviour), no NaN reaches the controls and nothing crashes."""
    d = descent_data("single", duration_s=6.0)
    d["processing"]["single_min_range_m"] = 50.0
    sim, block, rows = fly_run(d)
    assert not any(r["agl_single_valid"] for r in rows)
    assert sim.state.end_reason == "duration" and block is None
    up = np.array([r["up_m"] for r in rows])
    assert np.all(np.abs(up - up[0]) < 0.5) and np.all(np.isfinite(up))


# ---------------------------------------------------------------------------------------- fixed-wing approach
@pytest.mark.parametrize("source", ["truth", "single", "single_track", "baro"])
def test_fixed_wing_approach_flares_and_touches_down_on_each_source(source):
    """The 4 deg approach flares below 3 m of wheel height on every source: the truth touches down at 1.10 m/s
    43 m short of the aim point, the barometer alike, the single antenna at 1.15 m/s 46 m short and its track at
    1.05 m/s 18 m short."""
    _, block, _ = fly_run(approach_data(source))
    assert block["contact"] == "touchdown" and not block["hard_landing"]
    assert -1.5 < block["vertical_speed_mps"] < -0.3
    assert 11.0 < block["horizontal_speed_mps"] < 15.0
    assert block["distance_from_planned_m"] < 80.0 and block["altitude_source"] == source


# -------------------------------------------------------------------------------------------- the urban street
def _urban(source: str, overrides: list[str]):
    """The shipped street without its array, 2048 rays: (the Simulation, its frames' rows)."""
    sc = load_scenario(URBAN, ["output.rerun=false", 'radar.array.type="none"', "processing.n_rays=2048", *overrides])
    sim = Simulation(sc)
    return sim, [f.estimates for f in sim.frames()]


@pytest.mark.parametrize("source", ["truth", "single", "single_track"])
def test_urban_single_antenna_holds_far_above_the_street_when_it_thinks_it_is_low(source):
    """Told to stop at 25 m over the street, the single antenna, raw or tracked, stops where the east roof edge
    (26 m high, 20 m away) is 25 m from it: 26 + sqrt(25^2 - 20^2) = 41 m, 15 m above the target (39.7 m
    measured: a roof edge reads 1-3 m late). The truth stops at 25 m."""
    src = f'altitude_source="{source}"'
    plan = (f'aircraft.plan=[{{type="translate", target_enu_m=[0.0,0.0,25.0], speed_m_s=2.5, {src}}},'
            f' {{type="hover", duration_s=30.0, {src}}}]')
    _, rows = _urban(source, ["simulation.duration_s=14.0", "aircraft.initial.position_enu_m=[0.0,0.0,45.0]", plan])
    late = [r for r in rows if r["sim_time_s"] >= 11.0]
    up = np.array([r["agl_true_m"] for r in late])
    column = "agl_single_track_m" if source == "single_track" else "agl_slant_corrected_m"
    read = np.array([r[column] for r in late])
    if source == "truth":
        assert np.all(np.abs(up - 24.9) < 0.6)
    else:
        assert np.all(up > 36.0) and np.nanmean(read) == pytest.approx(25.0, abs=1.5)


@pytest.mark.parametrize("source", ["truth", "single", "single_track"])
def test_urban_descent_on_each_single_antenna_source(source):
    """2.5 m/s from 45 m over the street, flaring below 4 m: below 22 m the street is the nearest surface in the
    single antenna's beam, so the flare reads it; the truth, the raw single antenna and its track touch down
    softly in the street (measured 0.32, 0.60 and 0.66 m/s). The track follows the nearest roof edge from 40 m
    down to 22 m (21-25 m away, the heights it takes) and, when the street comes nearest and its heights are all
    gated out for the coast time, starts again on the street carrying the aircraft's rate."""
    sim, rows = _urban(source, ["simulation.duration_s=22.0", "aircraft.initial.position_enu_m=[0.0,0.0,45.0]",
                                f'aircraft.plan.0.altitude_source="{source}"', "aircraft.plan.0.flare_height_m=4.0"])
    block = landing(sim)
    assert block["contact"] == "touchdown" and block["hit"] == "street" and not block["hard_landing"]
    assert -1.0 < block["vertical_speed_mps"] < -0.2 and 16.0 < block["time_s"] < 20.0
    if source == "single_track":
        roof = [r["agl_true_m"] - r["agl_single_track_m"] for r in rows  # the roof edge nearest, 21-25 m away
                if 25.0 < r["agl_true_m"] < 38.0 and r["single_track_valid"]]
        assert len(roof) > 20 and np.median(roof) > 8.0


def test_array_track_lands_in_the_street():
    """The tracked array follows the street under the quad (the roof edges, 20 m to either side, outside its
    nadir beam): a descent from 30 m flaring below 4 m touches down in it softly, as the truth does (0.34 m/s
    from 100 m in the full run, the scenario file's comments)."""
    sc = load_scenario(URBAN, ["output.rerun=false", "processing.n_rays=2048", "simulation.duration_s=16.0",
                               "aircraft.initial.position_enu_m=[0.0,0.0,30.0]",
                               'aircraft.plan.0.altitude_source="array_track"', "aircraft.plan.0.flare_height_m=4.0"])
    sim = Simulation(sc)
    list(sim.frames())
    block = landing(sim)
    assert block["contact"] == "touchdown" and block["hit"] == "street" and not block["hard_landing"]
    assert -1.0 < block["vertical_speed_mps"] < -0.2 and block["distance_from_planned_m"] < 0.5


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(1, 9))
def test_single_antenna_descents_over_flat_ground_touch_down_softly_for_any_seed(seed):
    _, block, _ = fly_run(descent_data("single", seed=seed))
    assert block["contact"] == "touchdown" and -1.0 < block["vertical_speed_mps"] < -0.2


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(1, 9))
def test_a_noisy_unbiased_barometer_lands_as_the_truth_for_any_seed(seed):
    _, truth, _ = fly_run(descent_data("truth", seed=seed))
    _, baro, _ = fly_run(descent_data("baro", seed=seed))
    assert baro["vertical_speed_mps"] == pytest.approx(truth["vertical_speed_mps"], abs=0.25)


# ------------------------------------------------------------------------ the urban street, over 20 seeds
#: the street's descent from 45 m (the roof edges are the single antenna's nearest surface from 40 m down to 22 m)
URBAN_DESCENT = ["simulation.duration_s=22.0", "aircraft.initial.position_enu_m=[0.0,0.0,45.0]",
                 "aircraft.plan.0.flare_height_m=4.0"]


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(1, 21))
def test_urban_street_over_20_seeds(seed):
    """Each seed (the receiver's noise, the scatterers, navigation's errors): the array's track touches down in
    the street below 1.0 m/s; the single antenna told to stop at 25 m holds over 36 m up (the roof edge's
    range, the failure the geometry implies); the truth touches down as it does for the shipped seed."""
    sc = load_scenario(URBAN, ["output.rerun=false", "processing.n_rays=2048", f"simulation.seed={seed}",
                               *URBAN_DESCENT, 'aircraft.plan.0.altitude_source="array_track"'])
    sim = Simulation(sc)
    list(sim.frames())
    block = landing(sim)
    assert block["contact"] == "touchdown" and block["hit"] == "street", block
    assert -1.0 < block["vertical_speed_mps"] < 0.0, block
    src = 'altitude_source="single"'
    plan = (f'aircraft.plan=[{{type="translate", target_enu_m=[0.0,0.0,25.0], speed_m_s=2.5, {src}}},'
            f' {{type="hover", duration_s=30.0, {src}}}]')
    _, rows = _urban("single", ["simulation.duration_s=14.0", "aircraft.initial.position_enu_m=[0.0,0.0,45.0]", plan,
                                f"simulation.seed={seed}"])
    assert all(r["agl_true_m"] > 36.0 for r in rows if r["sim_time_s"] >= 11.0)
    truth, _ = _urban("truth", [*URBAN_DESCENT, f"simulation.seed={seed}"])
    assert landing(truth)["vertical_speed_mps"] == pytest.approx(_shipped_truth_touchdown(), abs=0.02)


@functools.cache
def _shipped_truth_touchdown() -> float:
    """The street's descent from 45 m on the truth with the shipped seed: its touchdown's vertical speed."""
    sim, _ = _urban("truth", URBAN_DESCENT)
    return landing(sim)["vertical_speed_mps"]
