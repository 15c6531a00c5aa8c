"""The shipped scenarios pass ``flightsim run --check`` (shortened where needed: fewer frames, fewer
rays) and their naive baselines fail the same bounds."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from flightsim import Simulation, load_scenario
from flightsim.cli import main
from flightsim.pipeline import contract_outputs
from flightsim.record.rerun_log import ENTITY_PATHS, read_rrd
from flightsim.record.telemetry import read_telemetry
from radar.detection import sawtooth_range_bias_m
from tests.flightsim.test_rerun_log import view_problems

ROOT = Path(__file__).resolve().parents[2]

#: scenario -> overrides that keep the test short (the physics claim is the same, with fewer frames); each
#: run writes its recording, which the test reads back
SHORT = {
    "earth_landing_urban.toml": ["radar.frame_rate_hz=2.0", "processing.n_rays=2048", "output.max_rays=20"],
    "tilted_ground.toml": ["radar.frame_rate_hz=4.0", "processing.n_rays=2048"],
    "fig12_geometry.toml": ["simulation.duration_s=2.0", "processing.n_rays=4096"],
    "mars_cruise.toml": ["simulation.duration_s=40.0"],
    "mars_descent.toml": ["aircraft.initial.position_enu_m=[-20000.0,0.0,2500.0]", "simulation.duration_s=40.0"],
    "mars_gust_doppler.toml": ["simulation.duration_s=30.0"],
    "earth_approach_hills.toml": ["simulation.duration_s=16.0", "radar.frame_rate_hz=4.0", "processing.n_rays=2048"],
    "two_uav_altimeters.toml": ["simulation.duration_s=4.0", "processing.n_rays=2048"],
    "earth_approach_5g.toml": ["radar.frame_rate_hz=4.0"],
}


def test_every_shipped_scenario_has_a_short_run():
    assert {p.name for p in (ROOT / "scenarios").glob("*.toml")} == set(SHORT)


@pytest.mark.parametrize("name", sorted(SHORT))
def test_shipped_scenario_passes_check_and_baseline_fails(name, tmp_path, capsys):
    args = ["run", str(ROOT / "scenarios" / name), "--out", str(tmp_path), "--check", "--quiet"]
    for o in SHORT[name]:
        args += ["--set", o]
    rc = main(args)
    summary = json.loads((tmp_path / "summary.json").read_text())
    expect = summary["expect"]
    failed = [b for b in expect["bounds"] + expect["events"] if not b["pass"]]
    assert rc == 0 and expect["pass"], f"{name}: {failed or expect['baseline']}"
    assert expect["baseline"]["fails"], f"{name}: the naive baseline passes the bounds"
    assert summary["frames"] > 10
    if name == "earth_landing_urban.toml":  # flown on the truth, without a flare: the touchdown its comments state
        block = summary["landing"]
        assert block["altitude_source"] == "truth" and block["hit"] == "street" and block["hard_landing"]
        assert block["vertical_speed_mps"] == pytest.approx(-2.50, abs=0.03)
        assert block["time_s"] == pytest.approx(40.0, abs=0.2)
    table = read_telemetry(tmp_path)
    rrd = read_rrd(tmp_path / "recording.rrd")
    # a scenario that moves vertically: each tracked vertical speed beats guessing zero
    vz_true = np.array(table.column("vz_true_mps").to_pylist(), float)
    zero = float(np.sqrt(np.mean(vz_true**2)))
    if zero > 0.2:
        for col in ("vz_single_track_mps", "vz_array_track_mps"):
            err = np.array(table.column(col).to_pylist(), float) - vz_true
            if np.isfinite(err).any():
                assert np.sqrt(np.nanmean(err**2)) < zero, f"{name}: {col} worse than zero"
    # the replay: the contract's entity paths, as many frames as the telemetry, every scalar series whole
    assert rrd.frames == table.num_rows == summary["frames"]
    must = {ENTITY_PATHS[k] for k in ("terrain", "aircraft", "trail", "rays_los", "beat_spectrum", "beam_footprint")}
    if summary["touchdown"] or summary["crash"]:
        must.add(ENTITY_PATHS["events"])
    if any(table.column("agl_array_valid").to_pylist()):
        must |= {ENTITY_PATHS[k] for k in ("rx_array", "doa_spectrum", "range_time")}
    # an entity or its children (a streamed ground's tiles, world/terrain/tiles/<i>_<j>)
    missing = {m for m in must if not any(p == m or p.startswith(m + "/") for p in rrd.entity_paths)}
    assert not missing, f"{name}: missing {sorted(missing)}"
    assert view_problems(rrd) == [], name  # every view shows what it holds, and has data at the last frame
    if summary["touchdown"]:
        assert sum(t.startswith("touchdown") for t in rrd.texts["events"]) == 1, name
    for path in [o.plot for o in contract_outputs() if o.plot]:
        assert rrd.rows[path] == table.num_rows, f"{name}: {path}"


def test_urban_landing_without_buildings_both_altimeters_follow_the_ground(tmp_path):
    """The control of the urban landing: with the buildings removed the single antenna and the array both
    follow the height above the street within 0.5 m RMS (full run: 0.44 and 0.44 m)."""
    args = ["run", str(ROOT / "scenarios" / "earth_landing_urban.toml"), "--out", str(tmp_path), "--quiet",
            "--set", "terrain.include_buildings=false"]
    for o in SHORT["earth_landing_urban.toml"] + ["output.rerun=false"]:
        args += ["--set", o]
    assert main(args) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["end_reason"] == "touchdown"
    assert summary["rmse"]["agl_single_m_vs_agl_true_m"]["rmse"] < 0.5
    assert summary["rmse"]["agl_array_m"]["rmse"] < 0.5


# ------------------------------------------------------------------------------------------ Mars gust
GUST = ROOT / "scenarios" / "mars_gust_doppler.toml"
#: the sawtooth variant of the gust (the scenario file's comment): rising ramps only, the triangle's
#: 6.05 m range bin (2048 samples of the sawtooth's half slope), the peak of the return
SAWTOOTH = ["radar.shape=sawtooth", "radar.samples_per_ramp=2048", "radar.ramps_per_frame=8",
            "processing.single_method=peak", "output.rerun=false"]


def _run(path: Path, out: Path, overrides: list[str]) -> tuple[dict, dict]:
    args = ["run", str(path), "--out", str(out), "--quiet"]
    for o in overrides:
        args += ["--set", o]
    assert main(args) == 0
    table = pq.read_table(out / "telemetry.parquet").to_pydict()
    return table, json.loads((out / "summary.json").read_text())


def test_gust_frame_vertical_speed_is_the_mean_of_its_triangles(tmp_path):
    """Each frame's Doppler vertical speed is the mean of its 16 triangles' (telemetry list column), and
    summary.json reports the per-triangle RMSE against the frame's truth: 1.71 m/s over the first 20 s,
    3.7 times the frame's 0.47 m/s (the beam's 5 m/s Doppler spread scatters single triangles; the frame
    averages 16)."""
    t, summary = _run(GUST, tmp_path, ["simulation.duration_s=20.0", "output.rerun=false"])
    tri = np.array(t["vz_single_triangles_mps"], dtype=float)
    vz, vs = np.array(t["vz_true_mps"]), np.array(t["vz_single_mps"])
    assert tri.shape == (len(vz), 16) and np.all(np.isfinite(tri))
    np.testing.assert_allclose(tri.mean(axis=1), vs, rtol=0, atol=1e-9)
    per_tri = float(np.sqrt(np.mean((tri - vz[:, None]) ** 2)))
    frame = float(np.sqrt(np.mean((vs - vz) ** 2)))
    got = summary["rmse"]["vz_single_triangles_mps"]
    assert got["truth"] == "vz_true_mps" and got["items"] == tri.size and got["frames"] == len(vz)
    assert got["rmse"] == pytest.approx(per_tri, rel=1e-12, abs=0)
    assert summary["rmse"]["vz_single_mps"]["rmse"] == pytest.approx(frame, rel=1e-12, abs=0)
    assert 1.0 < per_tri < 2.0
    assert frame < 0.5 * per_tri


def _sawtooth_frames(overrides: list[str]) -> tuple[np.ndarray, object]:
    """(sim time, agl_single_m - nearest_in_beam_m, boresight radial speed v_r, m/s, > 0 closing) per
    frame of the gust with ``overrides``, and the radar's FMCWParams."""
    sim = Simulation(load_scenario(GUST, overrides))
    rows = []
    for f in sim.frames():
        boresight = f.extras["r_body"] @ sim.setup.r_mount @ np.array([0.0, 0.0, 1.0])  # true attitude, scene frame
        e = f.estimates
        rows.append((e["sim_time_s"], e["agl_single_m"] - e["nearest_in_beam_m"],
                     float(np.asarray(f.state.velocity_enu_m_s) @ boresight)))
    return np.array(rows), sim.mode.fmcw


def test_sawtooth_gust_range_bias_is_vr_fc_over_s(tmp_path):
    """The sawtooth variant: every ramp rises, its beat reads f_b - f_d, so the range is short by
    v_r f_c / S (S = B f_m; f_c / S = 4.99 s). Over the gust v_r swings from -7.7 to +7.6 m/s (the pitch
    moves the boresight through the 58 m/s airflow) and the range error follows it: the regression slope
    of agl_single_m - nearest_in_beam_m on -v_r f_c / S is 1 within 10 % (measured 0.950, correlation
    0.97), the intercept the peak's own offset from the nearest surface (+4.7 m). A sign error would give
    -1, a factor of two 2 or 0.5. (A leading edge instead of the peak follows the beam's most-closing rim,
    not its boresight: slope 0.79.)"""
    a, fm = _sawtooth_frames(SAWTOOTH + ["simulation.duration_s=30.0"])
    assert fm.shape == "sawtooth" and fm.carrier_hz / fm.slope_hz_per_s == pytest.approx(4.987, rel=1e-3, abs=0)
    t, err, v_r = a.T
    assert np.all(np.isfinite(err)) and len(t) == 61
    pred = sawtooth_range_bias_m(v_r, fm)  # -v_r f_c / S
    assert np.std(pred) > 15.0  # the gust makes the bias swing by tens of metres
    slope, intercept = np.polyfit(pred, err, 1)
    assert abs(slope - 1.0) < 0.1, slope
    assert np.corrcoef(pred, err)[0, 1] > 0.95
    assert 0.0 < intercept < 10.0


@pytest.mark.slow
def test_sawtooth_gust_bias_against_the_triangle_control():
    """The same flight with the triangle (same seed, samples, ramps and peak): the mean of its up and down
    ramps cancels the Doppler, so its range error does not follow v_r (slope 0.0 +- 0.1), and the
    sawtooth's mean error minus the triangle's -- the peak's own offset removed -- is the mean of
    -v_r f_c / S within 10 % (measured 0.968; triangle slope -0.02)."""
    saw, fm = _sawtooth_frames(SAWTOOTH + ["simulation.duration_s=30.0"])
    tri, _ = _sawtooth_frames([o for o in SAWTOOTH if "shape" not in o and "samples" not in o]
                              + ["simulation.duration_s=30.0"])
    np.testing.assert_allclose(saw[:, 2], tri[:, 2], rtol=0, atol=1e-9)  # same flight
    pred = sawtooth_range_bias_m(saw[:, 2], fm)
    assert abs(np.polyfit(pred, tri[:, 1], 1)[0]) < 0.1
    ratio = (np.mean(saw[:, 1]) - np.mean(tri[:, 1])) / np.mean(pred)
    assert abs(ratio - 1.0) < 0.1, ratio


# ----------------------------------------------------------------------------------------- Mars cruise
CRUISE = ROOT / "scenarios" / "mars_cruise.toml"
SIGMA0_M20 = 'terrain.materials.regolith.backscatter={model="constant",sigma0_db=-20.0}'
#: the paper's 30-minute cruise (the scenario file's comment): the crater field streams in tiles along the track
CRUISE_30_MIN = ["simulation.duration_s=1800.0", SIGMA0_M20, "output.rerun=false"]


def _check_false_estimates(t: dict, summary: dict) -> dict:
    """summary.json's false_estimates recounted from the telemetry: invalid or beyond the tolerance."""
    fe = summary["false_estimates"]
    est, nib = np.array(t["agl_single_m"], dtype=float), np.array(t["nearest_in_beam_m"], dtype=float)
    err = np.abs(est - nib)
    false = ~np.isfinite(err) | (err > fe["tolerance_m"])
    assert fe["tolerance_m"] == 50.0 and fe["estimate"] == "agl_single_m" and fe["truth"] == "nearest_in_beam_m"
    assert fe["frames"] == len(est) == summary["frames"]
    assert fe["count"] == int(false.sum()) and fe["invalid"] == int(np.sum(~np.isfinite(est)))
    assert fe["rate"] == pytest.approx(fe["count"] / fe["frames"])
    assert fe["max_abs_error_m"] == pytest.approx(float(np.nanmax(err)))
    assert fe["snr_db_min"] == pytest.approx(float(np.nanmin(t["snr_db"])))
    assert fe["closed_form_expected_count"] == pytest.approx(fe["closed_form_probability"] * fe["frames"])
    bound = next(b for b in summary["expect"]["bounds"] if b["bound"].startswith("false_rate"))
    assert bound["value"] == pytest.approx(fe["rate"])
    return fe


def test_cruise_counts_false_estimates_at_sigma0_minus_20_db(tmp_path):
    """A short cruise at sigma0 -20 dB: summary.json's false_estimates agrees with the telemetry; the
    per-sample SNR at 1.5 km is about 20 dB (noise k T_sys f_s), 32 dB above the closed form's 1e-4 crossing
    (about -12 dB), so no false estimate and a closed-form probability at the quadrature's floor (about
    1e-14)."""
    t, summary = _run(CRUISE, tmp_path, ["simulation.duration_s=10.0", SIGMA0_M20, "output.rerun=false"])
    fe = _check_false_estimates(t, summary)
    assert fe["frames"] == 11 and fe["count"] == 0
    assert 17.0 < fe["snr_db_min"] < 23.0  # sigma0 -20 dB; the shipped mars_estimate gives 13 dB more
    assert fe["closed_form_probability"] < 1e-10


@pytest.mark.slow
def test_cruise_30_minutes_at_sigma0_minus_20_db_false_estimates(tmp_path):
    """The paper's 30-minute cruise at 1 Hz over streamed craters at sigma0 -20 dB: 1800
    measurements, none false (|agl_single_m - nearest_in_beam_m| at most 30.5 m on the former 110 km mesh
    against the 50 m tolerance). 1800 frames alone bound the rate below 1.7e-3 (95 %, none seen); the closed
    form at the run's lowest per-sample SNR (19.9 dB on the former mesh) is what sits under the paper's 1e-4."""
    t, summary = _run(CRUISE, tmp_path, CRUISE_30_MIN)
    assert summary["end_reason"] == "duration"
    fe = _check_false_estimates(t, summary)
    assert fe["frames"] >= 1800 and fe["count"] == 0
    assert fe["max_abs_error_m"] < 0.75 * fe["tolerance_m"]
    assert fe["closed_form_probability"] < 1e-4
    assert summary["expect"]["pass"]
