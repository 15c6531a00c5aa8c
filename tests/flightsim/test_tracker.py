"""The altitude trackers (flightsim.estimators.track): the Kalman filter against closed forms on synthetic
measurements (convergence, the outlier gate, no computed data after the coast time), the measurement noise
from the radar's predicted accuracy, and the tracked outputs of the shipped urban descent against its truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flightsim import Simulation, load_scenario
from flightsim.estimators.track import KalmanTrack, TrackerSettings, measurement_sigmas, settings_of
from radar import presets
from radar.detection import crb_real_tone_hz2
from tests.flightsim.test_golden import ROOT


def _descent(n: int, dt: float = 0.1, h0: float = 50.0, rate: float = -2.5):
    t = np.arange(n) * dt
    return t, h0 + rate * t, np.full(n, rate)


def test_a_constant_sink_rate_is_tracked_below_the_measurement_noise():
    rng = np.random.default_rng(3)
    t, h, v = _descent(300)
    sh, sv = 0.2, 0.5
    tr = KalmanTrack(TrackerSettings())
    out = np.array([tr.step(ti, hi + sh * rng.standard_normal(), sh, vi + sv * rng.standard_normal(), sv)
                    for ti, hi, vi in zip(t, h, v)])
    assert out[3:, 2].all()
    # after the first second the filter averages many frames: its errors are well below one measurement's
    assert np.sqrt(np.mean((out[10:, 1] - v[10:]) ** 2)) < 0.3 * sv
    assert np.sqrt(np.mean((out[10:, 0] - h[10:]) ** 2)) < 0.6 * sh


def test_an_outlier_is_gated_out_and_a_lost_track_is_no_computed_data():
    t, h, v = _descent(60)
    tr = KalmanTrack(TrackerSettings(coast_s=0.5))
    for ti, hi, vi in zip(t[:30], h[:30], v[:30]):
        tr.step(ti, hi, 0.1, vi, 0.3)
    agl, vz, ok = tr.step(t[30], h[30] + 15.0, 0.1, v[30] - 20.0, 0.3)  # a sidelobe's return, a wrong beat peak
    assert ok and agl == pytest.approx(h[30], abs=0.05) and vz == pytest.approx(v[30], abs=0.05)
    # no measurement for longer than the coast time: no computed data, then a new track from the next one
    for ti in t[31:37]:
        agl, vz, ok = tr.step(ti, math.nan, 0.1, math.nan, 0.3)
    assert not ok and math.isnan(agl) and math.isnan(vz)
    agl, vz, ok = tr.step(t[40], h[40], 0.1, v[40], 0.3)
    assert not ok and agl == h[40]  # a new track, acquiring
    for ti, hi, vi in zip(t[41:44], h[41:44], v[41:44]):
        agl, vz, ok = tr.step(ti, hi, 0.1, vi, 0.3)
    assert ok and agl == pytest.approx(h[43], abs=0.05)


def test_the_inertially_aided_track_follows_a_start_of_descent_the_constant_rate_one_lags():
    """From hover to a 2.5 m/s sink in 0.5 s (5 m/s^2, the quad's start of descent): the constant-rate model
    (0.3 m/s^2 of manoeuvre) lags by more than 1 m/s; fed with the accelerometer's velocity change (2 milli-g of
    bias, MEMS noise) the track stays within a few tenths of the truth."""
    rng = np.random.default_rng(5)
    dt, n = 0.1, 60
    t = np.arange(n) * dt
    v = -np.minimum(5.0 * t, 2.5)
    h = 100.0 + np.cumsum(np.r_[0.0, 0.5 * (v[1:] + v[:-1]) * dt])
    dv = np.r_[np.nan, np.diff(v)] + 0.02 * dt + 0.001 * math.sqrt(dt) * rng.standard_normal(n)
    sh, sv = 0.25, 0.5
    zh, zv = h + sh * rng.standard_normal(n), v + sv * rng.standard_normal(n)

    def worst(settings, aid):
        tr = KalmanTrack(settings)
        out = np.array([tr.step(t[i], zh[i], sh, zv[i], sv, dv[i] if aid else math.nan) for i in range(n)])
        assert not out[:3, 2].any() and out[3:, 2].all()  # acquiring for 0.3 s, then valid
        return float(np.max(np.abs(out[3:, 1] - v[3:])))

    assert worst(TrackerSettings(), aid=False) > 1.0
    assert worst(TrackerSettings(), aid=True) < 0.5
    assert worst(TrackerSettings(inertial=False), aid=True) > 1.0  # the switch turns the aiding off


def test_a_surface_jump_restarts_the_height_and_keeps_the_rate():
    """The nearest surface jumps 10 m (a roof edge gives way to the street): the heights are gated out while the
    rates still agree; a rate alone does not hold the track, so after the coast time it starts again at the
    height measured then, in acquisition for 0.3 s, with the aircraft's rate carried over (not 0)."""
    t, h, v = _descent(80)
    tr = KalmanTrack(TrackerSettings(coast_s=1.0))
    for i in range(30):
        tr.step(t[i], h[i], 0.2, v[i], 0.3, 0.0)
    outs = [tr.step(t[i], h[i] + 10.0, 0.2, v[i], 0.3, 0.0) for i in range(30, 60)]
    held = [o for o, ti in zip(outs, t[30:60]) if ti - t[29] <= 1.0 + 1e-9]
    assert all(o[2] and abs(o[0] - hi) < 0.3 for o, hi in zip(held, h[30:])), held  # gated, coasting
    restart = next(k for k, o in enumerate(outs) if not o[2])
    assert t[30 + restart] - t[29] == pytest.approx(1.1, abs=1e-9)
    assert outs[restart][0] == h[30 + restart] + 10.0 and outs[restart][1] == pytest.approx(-2.5, abs=0.1)
    agl, vz, ok = outs[restart + 3]
    assert ok and agl == pytest.approx(h[33 + restart] + 10.0, abs=0.2) and vz == pytest.approx(-2.5, abs=0.1)


def test_the_measurement_noise_is_the_radars_predicted_accuracy():
    fm = presets.get("landing_paper").fmcw  # triangle, B = 200 MHz: range resolution 0.75 m
    grid = fm.range_resolution_m / 8
    sigma_h, sigma_v = measurement_sigmas(fm, 30.0, 2, 1, grid)
    crb_m = math.sqrt(crb_real_tone_hz2(1e3, fm.n_samples, fm.sample_rate_hz) * (0.5 if fm.sampling == "iq" else 1)
                      ) / fm.beat_hz_per_m
    assert sigma_h == pytest.approx(math.hypot(crb_m / math.sqrt(2), fm.range_resolution_m / math.sqrt(12)))
    # the rate: half the up/down edge difference, each edge its CRB and its grid quantization
    edge = math.hypot(crb_m, grid / math.sqrt(12))
    assert sigma_v == pytest.approx(0.5 * math.sqrt(2) * edge * fm.beat_hz_per_m * 299_792_458.0 / (2 * fm.carrier_hz))
    assert 0.4 < sigma_v < 0.7 and 0.2 < sigma_h < 0.25  # 0.53 m/s and 0.22 m at 30 dB
    # more SNR cannot beat the surface's floor; an array's coherent gain lowers only the CRB part
    assert measurement_sigmas(fm, 90.0, 2, 9, grid)[0] == pytest.approx(fm.range_resolution_m / math.sqrt(12),
                                                                        rel=1e-6, abs=0)


def test_processing_tracker_overrides_the_defaults():
    sc = load_scenario(ROOT / "scenarios" / "tilted_ground.toml", ["processing.tracker.gate_sigma=5.0"])
    s = settings_of(sc.config.processing)
    assert s.gate_sigma == 5.0 and s.accel_noise_mps2 == TrackerSettings().accel_noise_mps2


@pytest.fixture(scope="module")
def urban():
    sim = Simulation(load_scenario(ROOT / "scenarios" / "earth_landing_urban.toml", ["output.rerun=false"]))
    rows = [f.estimates for f in sim.frames()]
    return {k: np.array([r[k] for r in rows], float) for k in rows[0] if not isinstance(rows[0][k], list)}


def test_urban_descent_tracked_sink_rate_and_altitude(urban):
    """The shipped urban descent (2.5 m/s into a street, 100 m to touchdown): the raw vertical speeds spike to
    25 m/s (RMS 2.2 m/s single, 4.1 m/s array, against 2.5 m/s for guessing zero); the tracked ones are 0.41 m/s
    (single: its heights jump between roof edges and the street) and 0.11 m/s (array) RMS, no tracked frame off
    by more than 0.9 m/s (the start of the descent, 5 m/s^2, included), the array's tracked AGL 0.26 m RMS above
    2 m. A track is no computed data while it acquires (its first 0.3 s) and again for 0.3 s when it starts anew
    on a surface that jumped (the array once, 64 m up; the single antenna three times from 42 m down to 26 m,
    between the roof edges and the street): 97-99 % of the frames are valid."""
    vz, agl = urban["vz_true_mps"], urban["agl_true_m"]
    zero = np.sqrt(np.mean(vz**2))

    def rmse(col, sel=None):
        e = urban[col] - (agl if col.startswith("agl") else vz)
        ok = np.isfinite(e) & (True if sel is None else sel)
        return float(np.sqrt(np.mean(e[ok] ** 2))), float(np.mean(ok))

    for raw in ("vz_single_mps", "vz_array_mps"):
        assert np.nanmax(np.abs(urban[raw] - vz)) > 10.0  # the outliers the trackers gate out
    assert rmse("vz_array_mps")[0] > zero
    assert rmse("vz_array_track_mps")[0] < 0.3
    assert rmse("vz_single_track_mps")[0] < 0.5
    assert rmse("agl_array_track_m", agl >= 2.0)[0] < 0.4
    for name in ("array", "single"):
        valid = urban[f"{name}_track_valid"].astype(bool)
        assert not valid[:3].any() and valid.mean() > 0.95  # acquiring for 0.3 s, then tracking to touchdown
        assert np.max(np.abs(urban[f"vz_{name}_track_mps"][valid] - vz[valid])) < 1.5
    assert np.array_equal(urban["vz_array_valid"].astype(bool), np.isfinite(urban["vz_array_mps"]))
