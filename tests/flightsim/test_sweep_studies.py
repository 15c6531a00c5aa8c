"""The built-in sweep studies: in this process, and the shipped pitch sweep on a 2-worker cluster."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from flightsim.errors import UserError
from flightsim.studies import STUDIES, beat_crb_hz2, beat_snr, noise_free_ramps, pitch_doppler
from flightsim.sweep import dask_client, expand_runs, load_sweep, run_sweep
from radar.channel import ReceiverParams, noise_variance_w
from radar.paths import PathSet
from radar.synthesis import beat_signal
from radar.waveform import FMCWParams


@pytest.mark.parametrize(("shape", "sampling"), [("triangle", "iq"), ("sawtooth", "real"), ("sawtooth", "iq")])
def test_beat_snr_measures_snr_and_range_for_every_shape_and_sampling(shape, sampling):
    # 16 ramps x 1024 samples: noise power to ~1 % (0.04 dB); the noise is over f_s for real and I/Q (the real
    # IF holds the image sideband's noise), so a wrong bandwidth is 3 dB off. Triangle I/Q down-ramp beats are
    # negative: the estimate is |f|.
    row = beat_snr({"shape": shape, "sampling": sampling, "snr_db": 0.0, "trials": 16, "altitude_m": 800.0}, 5)
    assert abs(row["snr_db_measured"]) < 0.2
    assert row["p_false"] == 0.0
    assert abs(row["range_error_mean_m"]) < 0.1 * row["range_bin_m"]
    assert row["range_rmse_m"] < 5 * row["range_crb_m"]


def test_beat_snr_takes_an_explicit_received_power():
    radar = FMCWParams(carrier_hz=24.15e9, sweep_bandwidth_hz=72.6e6, modulation_hz=66.7, sample_rate_hz=400e3,
                       samples_per_ramp=1024)
    noise = noise_variance_w(radar, ReceiverParams(noise_figure_db=6.0, antenna_temperature_k=210.0))
    # T_sys = 210 + 290 (10^0.6 - 1) = 1073.4 K over f_s = 400 kHz (real samples, both sidebands): 5.93e-15 W
    assert noise == pytest.approx(1.380649e-23 * (210 + 290 * (10**0.6 - 1)) * 400e3, rel=1e-12, abs=0)
    row = beat_snr({"power_w": 20 * noise, "trials": 8}, 2)
    assert row["snr_db_requested"] == pytest.approx(10 * math.log10(20), abs=1e-9)
    assert row["snr_db_measured"] == pytest.approx(row["snr_db_requested"], abs=0.25)


def test_beat_crb_is_the_closed_form():
    # 12 f_s^2 / ((2 pi)^2 SNR N (N^2 - 1)) for a real tone, half of it for a complex one
    assert beat_crb_hz2(400e3, 10.0, 1024, "real") == pytest.approx(4.5296, rel=1e-4, abs=0)
    assert beat_crb_hz2(400e3, 10.0, 1024, "iq") == pytest.approx(4.5296 / 2, rel=1e-4, abs=0)


def test_beat_snr_refuses_what_the_radar_cannot_measure():
    with pytest.raises(UserError, match="altitude_m: 5000 m is beyond"):
        beat_snr({"altitude_m": 5000.0, "trials": 2}, 0)
    with pytest.raises(UserError, match="give snr_db or power_w"):
        STUDIES["beat_snr"].validate({"snr_db": 1.0, "power_w": 1e-12}, "here")
    with pytest.raises(UserError, match="here: trials = 0"):
        STUDIES["beat_snr"].validate({"trials": 0}, "here")


def test_beat_snr_is_reproducible_from_its_seed():
    a, b, c = (beat_snr({"trials": 4}, s) for s in (7, 7, 8))
    assert a == b and a["snr_db_measured"] != c["snr_db_measured"]


@pytest.mark.parametrize("shape", ["triangle", "sawtooth"])
def test_noise_free_ramps_of_a_static_target_are_the_full_synthesis(shape):
    radar = FMCWParams(carrier_hz=24.15e9, sweep_bandwidth_hz=72.6e6, modulation_hz=66.7, sample_rate_hz=400e3,
                       samples_per_ramp=256, shape=shape)
    paths = PathSet.single_element(2 * 1234.5 / 299792458.0, 1e-7 * (0.6 + 0.8j))
    full = beat_signal(radar, paths, n_ramps=5)[0]
    assert np.array_equal(noise_free_ramps(radar, paths, 5, "fast"), full)


# --- pitch_doppler ------------------------------------------------------------------------------------
SWEEPS = Path(__file__).resolve().parents[2] / "scenarios" / "sweeps"
C = 299_792_458.0
F_C, B, F_M = 24.15e9, 72.6e6, 66.7  # the Mars altimeter, Table II
V_H = 58.0  # the Mars airplane's cruise airspeed


@pytest.fixture(scope="module")
def pitch_rows(tmp_path_factory):
    """The shipped pitch sweep, one repeat of 16 triangles (or up ramps) a point, on a 2-worker cluster."""
    out = tmp_path_factory.mktemp("pitch")
    with dask_client(workers=2) as client:
        report = run_sweep(SWEEPS / "pitch_doppler.toml", out, client=client, progress=False,
                           overrides=["sweep.repeats=1", "sweep.base.trials=16"])
    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert report.errors == 0, [r["error"] for r in rows]
    return rows


def test_measured_doppler_follows_closing_v_h_sin_psi_within_3_percent(pitch_rows):
    tri = [r for r in pitch_rows if r["shape"] == "triangle"]
    psi = np.radians([r["pitch_deg"] for r in tri])
    assert np.degrees(psi).tolist() == pytest.approx([-10.0, -7.5, -5.0, -2.5, 0.0, 2.5, 5.0, 7.5, 10.0])
    closed = 2 * V_H * np.sin(psi) * F_C / C  # nose-up closes: f_d > 0 (1622.6 Hz at 10 deg)
    measured = np.array([r["doppler_hz"] for r in tri])
    assert np.array([r["doppler_closed_form_hz"] for r in tri]) == pytest.approx(closed, rel=1e-12, abs=1e-9)
    assert np.all(np.sign(measured[psi != 0]) == np.sign(psi[psi != 0]))
    assert np.all(np.abs(measured - closed) <= 0.03 * np.where(psi != 0, np.abs(closed), closed.max()))
    # what is left is the range's shrinking between the up and the down ramp: f_d (1 - B / 2 f_c), -0.15 %
    assert np.all(np.abs(measured[psi != 0] / closed[psi != 0] - (1 - B / (2 * F_C))) < 0.002)
    assert max(abs(r["vz_error_mps"]) for r in tri) < 0.05  # level flight: truth 0, 0.1 m/s of Doppler is 6 Hz
    assert max(abs(r["range_error_m"]) for r in tri) < 0.1 and all(r["range_error_closed_form_m"] == 0 for r in tri)


def test_sawtooth_range_error_is_the_range_doppler_coupling(pitch_rows):
    saw = [r for r in pitch_rows if r["shape"] == "sawtooth"]
    v_r = V_H * np.sin(np.radians([r["pitch_deg"] for r in saw]))
    closed = -v_r * F_C / (B * F_M)  # -v_r f_c / S, S = B f_m: -50.2 m at 10 deg
    measured = np.array([r["range_error_m"] for r in saw])
    assert np.array([r["range_error_closed_form_m"] for r in saw]) == pytest.approx(closed, rel=1e-12, abs=1e-9)
    # 2 % of the bias (a factor of two, or the triangle's S = 2 B f_m, is 50 %), 0.1 m at pitch 0
    assert np.all(np.abs(measured - closed) <= 0.02 * np.abs(closed) + 0.1)
    assert all(math.isnan(r["doppler_hz"]) and math.isnan(r["vz_error_mps"]) for r in saw)  # no down ramp


def test_pitch_doppler_signs_hold_with_iq_samples_and_a_descent():
    # I/Q: the down ramp's beat is negative, the estimate its magnitude; descending at 3 m/s adds 3 cos(psi) closing
    row = pitch_doppler({"sampling": "iq", "pitch_deg": 5.0, "vertical_speed_m_s": -3.0, "trials": 8}, 4)
    v_r = V_H * math.sin(math.radians(5.0)) + 3.0 * math.cos(math.radians(5.0))
    assert row["radial_velocity_closed_form_mps"] == pytest.approx(v_r, rel=1e-12, abs=0)
    assert row["doppler_hz"] == pytest.approx(2 * v_r * F_C / C, rel=0.005, abs=0)
    assert abs(row["vz_error_mps"]) < 0.05


def test_pitch_doppler_is_reproducible_and_refuses_what_it_cannot_measure():
    a, b, c = (pitch_doppler({"pitch_deg": 3.0, "trials": 4}, s) for s in (7, 7, 8))
    assert a == b and a["doppler_hz"] != c["doppler_hz"]
    too_far = r"altitude_m, pitch_deg: the slant range 3046.28 m is beyond .* \(3000 m, max_range_m\)"
    with pytest.raises(UserError, match=too_far):
        pitch_doppler({"altitude_m": 3000.0, "pitch_deg": 10.0, "trials": 2}, 0)
    with pytest.raises(UserError, match="here: .*pitch_degs"):
        STUDIES["pitch_doppler"].validate({"pitch_degs": 1.0}, "here")


def test_the_shipped_pitch_sweep_is_the_grid_it_says():
    runs = expand_runs(load_sweep(SWEEPS / "pitch_doppler.toml"))
    assert len(runs) == 54
    assert {r.overrides["shape"] for r in runs} == {"triangle", "sawtooth"}
    assert min(r.overrides["pitch_deg"] for r in runs) == -10.0 and max(r.overrides["pitch_deg"] for r in runs) == 10.0


# --- the shipped gust sweep (task "scenario") -------------------------------------------------------
def test_the_shipped_gust_sweep_loads_every_magnitude_into_the_mars_gust_scenario():
    sweep = load_sweep(SWEEPS / "gust_magnitude.toml")  # loads the scenario with each magnitude
    assert sweep.task == "scenario" and Path(sweep.base).name == "mars_gust_doppler.toml"
    runs = expand_runs(sweep)
    assert len(runs) == 12  # modest: runnable on 2 workers in a couple of minutes
    assert sorted({r.overrides["wind.gusts.0.magnitude_m_s"] for r in runs}) == [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
    larger = load_sweep(SWEEPS / "gust_magnitude.toml",
                        ["sweep.repeats=20", "sweep.parameter.0.values=[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, "
                         "8.0, 9.0, 10.0]"])  # the larger run its comment gives
    assert len(expand_runs(larger)) == 220


@pytest.mark.slow
def test_the_gust_sweep_scores_the_mars_airplane_with_and_without_a_gust(tmp_path):
    sets = ["sweep.repeats=1", "sweep.parameter.0.values=[0.0, 10.0]"]
    report = run_sweep(SWEEPS / "gust_magnitude.toml", tmp_path, overrides=sets, workers=2, progress=False)
    rows = pq.read_table(tmp_path / "results.parquet").to_pylist()
    assert report.errors == 0, [r["error"] for r in rows]
    assert [r["wind.gusts.0.magnitude_m_s"] for r in rows] == [0.0, 10.0]
    assert [r["expect.pass"] for r in rows] == [False, True]  # the bounds need a gust: std(vz_true) >= 1.5 m/s
    assert all(r["rmse.vz_single_mps.rmse"] < 0.7 and r["rmse.agl_single_m.rmse"] < 6.0 for r in rows)
