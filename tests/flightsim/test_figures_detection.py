"""The detection figures' headline numbers (what the papers' figures must show), on the project's synthesis."""

import numpy as np
import pytest

from flightsim.figures import detection as fd
from flightsim.figures import registry, run_figure
from radar.detection import estimate_beats, false_beat_probability, spectrum_peaks, triangle_range_velocity
from radar.frames import body_to_ned
from radar.waveform import FMCWParams

DETECTION_FIGURES = ("landing_fig5", "landing_fig6", "landing_fig7", "landing_fig8", "landing_fig9", "landing_fig11",
                     "landing_fig13", "landing_fig14", "landing_fig15", "mars_fig9", "mars_fig16", "mars_fig17",
                     "ext_mars_doppler_pitch")


def test_detection_figures_are_registered():
    names = registry()
    for name in DETECTION_FIGURES:
        assert name in names


def test_fig11_fft_needs_15_db_less_snr_than_quadrature_level_crossing():
    # landing paper Fig. 11: 10 m, window T/2, real sampling 1 MS/s, noise white to 500 kHz, hysteresis +/-2 sigma.
    # FFT at -13.5 dB is below 5%, the quadrature level crossing 15 dB higher (+1.5 dB) is still above 5%.
    rng = np.random.default_rng(2024)
    err = fd.fig11_errors([-13.5, 1.5], 400, rng)
    assert err["fft"][0].mean() < 0.05
    assert err["lcq_h2"][1].mean() > 0.05
    assert err["lc_h2"][1].mean() > 0.05
    # and at high SNR both work: the level crossing's floor is its counting quantization (about 1%)
    hi = fd.fig11_errors([30.0], 200, rng)
    assert hi["fft"].mean() < 1e-3
    assert 0.004 < hi["lcq_h2"].mean() < 0.015


def test_fig11_csv_contract():
    res = run_figure(registry()["landing_fig11"], seed=1, trials=20)
    for col in ("snr_db", "rel_err_fft", "rel_err_lc", "rel_err_lc_quadrature"):
        assert col in res.columns
    assert res.columns["snr_db"].shape == res.columns["rel_err_fft"].shape


def test_fig13_interferer_below_minus_3_db_los_above_plus_3_db():
    rng = np.random.default_rng(13)
    sir = np.array([-12.0, -6.0, -3.0, 3.0, 6.0, 12.0])
    est = fd.fig13_estimates(sir, 200, rng)
    bin_m = fd.landing_params(0.5).fft_bin_range_m
    p_int = np.mean(np.abs(est - 15.0) < bin_m, axis=-1)
    p_los = np.mean(np.abs(est - 10.0) < bin_m, axis=-1)
    assert np.all(p_int[sir <= -3] >= 0.95)
    assert np.all(p_los[sir >= 3] >= 0.95)


def test_fig14_peaks_at_2_5_10_m_with_chebyshev_and_gate():
    rng = np.random.default_rng(14)
    p = fd.landing_params(0.5)
    x = fd.fig14_signal(rng, trials=20)
    for t in range(x.shape[0]):
        pk = spectrum_peaks(x[t], p.sample_rate_hz, window=("chebwin", 50), zero_pad=8,
                            min_beat_hz=p.beat_hz(1.0), max_peaks=3)
        r = np.sort(p.range_from_beat_m(pk.frequency_hz))
        assert r == pytest.approx(fd.FIG14_RANGES_M, abs=0.2)


def test_fig9_simulation_on_synthesis_matches_closed_form():
    rng = np.random.default_rng(9)
    trials = 8000
    snr_db = np.array([-14.0, -12.0])
    counts, f_true = fd.simulate_p_false(snr_db, trials, rng)
    assert f_true == pytest.approx(10e3, abs=1e-6)
    p_cf = false_beat_probability(10 ** (snr_db / 10), 1024, f_true, 400e3)
    sd = np.sqrt(p_cf * (1 - p_cf) / trials)
    assert np.all(np.abs(counts / trials - p_cf) < 3.5 * sd)


def test_mars_bench_coupling_wins_without_highpass_and_highpass_restores_10_m():
    rng = np.random.default_rng(16)
    p = fd.bench_params()
    spur_hz = p.slope_hz_per_s * 2 * fd.BENCH_COUPLING_M / fd.C
    assert spur_hz == pytest.approx(4000, rel=0.01, abs=0)  # the paper's ~4 kHz spur
    no_hp = fd.bench_ranges([10.0], rng, highpass=False, frames=3)
    with_hp = fd.bench_ranges([10.0, 5.0, 24.0], rng, highpass=True, frames=3)
    spur_range = p.range_from_beat_m(spur_hz)
    assert no_hp == pytest.approx(spur_range, abs=0.1)
    assert with_hp[0] == pytest.approx(10.0, abs=0.1)
    assert with_hp[:, 0] == pytest.approx([10.0, 5.0, 24.0], abs=0.1)


def test_doppler_from_pitch_signs_on_synthesized_ramps():
    # nose-up pitch tilts the nadir beam forward: v_r = +v_h sin(psi) > 0 (closing, docs/conventions.md); the
    # up-ramp beat f_b1 = f_b - f_d is below f_b
    p = FMCWParams(carrier_hz=24.15e9, sweep_bandwidth_hz=72.6e6, modulation_hz=66.7, sample_rate_hz=400e3,
                   shape="triangle", sampling="real", samples_per_ramp=1024, max_range_m=3000.0)
    psi = np.deg2rad(10.0)
    v_r = 100.0 * np.sin(psi)
    beam = body_to_ned(0.0, psi, 0.0) @ [0.0, 0.0, 1.0]  # the body-fixed nadir beam, NED, heading north
    assert v_r == pytest.approx(np.array([100.0, 0.0, 0.0]) @ beam)  # the velocity along the look direction
    z = fd.unit_iq(p, [1000.0 / np.cos(psi)], n_ramps=2, radial_velocity_m_s=v_r)[0]
    f1, f2 = estimate_beats(np.sqrt(2) * z.real, p.sample_rate_hz)
    r_tri, v_est = triangle_range_velocity(f1, f2, p)
    assert v_est == pytest.approx(v_r, abs=0.05)
    assert f1 < f2  # closing: f_d > 0
    assert r_tri == pytest.approx(1000.0 / np.cos(psi), abs=0.1)
    assert p.range_from_beat_m(f1) - 1000.0 / np.cos(psi) == pytest.approx(-v_r * p.carrier_hz / p.slope_hz_per_s,
                                                                           abs=0.1)


@pytest.mark.parametrize("name", ["landing_fig5", "landing_fig13", "landing_fig14", "mars_fig16", "mars_fig17",
                                  "ext_mars_doppler_pitch"])
def test_fast_figures_claims_pass_with_few_trials(name):
    res = run_figure(registry()[name], seed=3, trials=10)
    failed = [c.text for c in res.claims if c.passed is False]
    assert not failed


@pytest.mark.slow
@pytest.mark.parametrize("name", DETECTION_FIGURES)
def test_every_detection_figure_passes_at_the_papers_counts(name):
    res = run_figure(registry()[name], seed=0)
    failed = [(c.text, c.measured) for c in res.claims if c.passed is False]
    assert not failed
