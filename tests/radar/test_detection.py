"""Physics checks of radar.detection on tones generated here (numpy), seeded."""

import numpy as np
import pytest

from radar.detection import (
    boresight_tilt_rad,
    count_crossings,
    crb_real_tone_hz2,
    estimate_beat,
    estimate_beats,
    false_beat_probability,
    is_false_estimate,
    level_crossing_beats,
    sawtooth_range_bias_m,
    sawtooth_range_m,
    spectrum_peaks,
    triangle_range_velocity,
    vertical_range_m,
)
from radar.errors import ConfigError
from radar.waveform import FMCWParams


def real_tones(rng, n, bins, snr, trials):
    """(trials, n) real tones A cos(2 pi k n/N + phi) + unit-variance noise, SNR = A^2/2."""
    t = np.arange(n)
    phase = rng.uniform(0, 2 * np.pi, trials)
    a = np.sqrt(2 * snr)
    return a * np.cos(2 * np.pi * bins[:, None] * t / n + phase[:, None]) + rng.standard_normal((trials, n))


def rmse_over_crb(refine, snr_db, trials, seed):
    rng = np.random.default_rng(seed)
    n = 1024
    bins = rng.uniform(10, n / 2 - 10, trials)  # >= 10 bins from DC and Nyquist, random sub-bin offsets
    snr = 10 ** (snr_db / 10)
    x = real_tones(rng, n, bins, snr, trials)
    f = estimate_beats(x, 1.0, refine=refine)
    return np.sqrt(np.mean((f - bins / n) ** 2) / crb_real_tone_hz2(snr, n, 1.0))


@pytest.mark.parametrize("snr_db", [0.0, 5.0, 10.0, 15.0, 20.0])
def test_ml_refinement_meets_the_crb_bar(snr_db):
    # the bar: RMSE <= 1.2 sqrt(CRB_real), 500 trials, N 1024. Measured about 1.00-1.04.
    ratio = rmse_over_crb("ml", snr_db, 500, seed=int(100 + snr_db))
    assert 0.85 < ratio <= 1.2


@pytest.mark.parametrize("snr_db", [0.0, 20.0])
def test_three_bin_interpolator_is_reported_worse_than_ml(snr_db):
    # Jacobsen + Candan: about 1.5 x sqrt(CRB) (its variance rises towards half-bin offsets); bin-only is far off.
    r3 = rmse_over_crb("three_bin", snr_db, 500, seed=7)
    assert 1.3 < r3 < 1.8
    r0 = rmse_over_crb("none", snr_db, 500, seed=7)
    assert r0 > 10


def test_bin_only_estimate_is_a_staircase():
    n, fs = 1000, 1e6
    f0 = np.linspace(20e3, 40e3, 301)
    t = np.arange(n)
    x = np.cos(2 * np.pi * f0[:, None] * t / fs + 0.3)
    fb = estimate_beats(x, fs, refine="none")
    steps = np.unique(np.round(np.diff(fb), 6))
    assert set(steps) <= {0.0, fs / n}  # flat treads and bin-wide risers
    assert np.max(np.abs(fb - f0)) <= fs / n / 2 + 1e-6
    fr = estimate_beats(x, fs, refine="ml")
    assert np.max(np.abs(fr - f0)) < 1e-3 * fs / n


def test_ml_removes_the_image_bias_near_dc():
    # a real tone 1.3 bins from DC: the image biases the three-bin interpolator, the ML models it
    n, fs = 1024, 1.0
    t = np.arange(n)
    f0 = 1.3 / n
    errs3, errml = [], []
    for ph in np.linspace(0, np.pi, 7):
        x = np.cos(2 * np.pi * f0 * t + ph)[None]
        errs3.append(estimate_beats(x, fs, refine="three_bin")[0] - f0)
        errml.append(estimate_beats(x, fs, refine="ml")[0] - f0)
    assert np.max(np.abs(errs3)) * n > 0.01  # a visible fraction of a bin
    assert np.max(np.abs(errml)) * n < 1e-6


def test_estimate_beat_single_signal_and_iq_sign():
    fs = 400e3
    t = np.arange(1024) / fs
    assert estimate_beat(np.cos(2 * np.pi * 12345.0 * t), fs) == pytest.approx(12345.0, abs=1e-3)
    assert estimate_beat(np.exp(-2j * np.pi * 12345.0 * t), fs) == pytest.approx(-12345.0, abs=1e-3)
    assert estimate_beat(np.exp(2j * np.pi * 12345.0 * t), fs, window="hann") == pytest.approx(12345.0, abs=1e-3)
    with pytest.raises(ConfigError, match=r"^x:"):
        estimate_beat(np.zeros((2, 64)), fs)
    with pytest.raises(ConfigError, match=r"^window:"):
        estimate_beat(np.zeros(64), fs, window="nope")


def test_minimum_range_gate_skips_a_strong_low_tone():
    fs, n = 1e6, 1666
    t = np.arange(n) / fs
    x = 3 * np.cos(2 * np.pi * 700 * t) + np.cos(2 * np.pi * 8000 * t + 1.0)
    assert estimate_beats(x, fs)[()] == pytest.approx(700, abs=5)
    # the strong tone's boxcar sidelobes pull the estimate by a few hundredths of a bin (600 Hz)
    assert estimate_beats(x, fs, min_beat_hz=1200)[()] == pytest.approx(8000, abs=30)
    # a 20 dB stronger low tone: its boxcar sidelobes beat the wanted tone, Hann's do not
    x = 10 * np.cos(2 * np.pi * 700 * t) + np.cos(2 * np.pi * 8000 * t + 1.0)
    assert estimate_beats(x, fs, window="hann", min_beat_hz=1200)[()] == pytest.approx(8000, abs=5)


def test_spectrum_peaks_resolve_three_paths_with_chebyshev():
    fs, n = 1e6, 1666
    t = np.arange(n) / fs
    beats = np.array([1600.0, 4000.0, 8000.0])
    amps = np.array([1.0, 0.16, 0.04])
    x = (amps[:, None] * np.cos(2 * np.pi * beats[:, None] * t + np.array([[0.3], [1.1], [2.0]]))).sum(0)
    pk = spectrum_peaks(x, fs, window=("chebwin", 50), zero_pad=8, min_beat_hz=800, max_peaks=3)
    assert np.sort(pk.frequency_hz) == pytest.approx(beats, abs=100)
    assert pk.power_db[0] == pytest.approx(20 * np.log10(0.5), abs=0.5)  # A/2 for a real tone


def test_schmitt_trigger_counts_two_per_cycle_and_ignores_small_noise():
    fs = 1e6
    t = np.arange(10000) / fs
    x = np.sin(2 * np.pi * 1000 * t + 0.1)  # 10 cycles
    assert count_crossings(x, 0.2) in (19, 20)
    x_noisy = x + 0.05 * np.random.default_rng(0).standard_normal(t.size)
    assert count_crossings(x_noisy, 0.3) in (19, 20)
    assert count_crossings(x_noisy, 0.0) > 30  # no hysteresis: noise chatter at every crossing


def test_level_crossing_counter_frequency_and_quadrature_resolution():
    fs = 1e6
    n = 1667  # time window 1/2 T at f_m 300 Hz
    t = np.arange(n) / fs
    f0 = 8006.0
    rng = np.random.default_rng(3)
    ph = rng.uniform(0, 2 * np.pi, 400)
    z = np.exp(1j * (2 * np.pi * f0 * t + ph[:, None]))
    e_real = np.abs(level_crossing_beats(z.real, fs, 0.1) - f0) / f0
    e_quad = np.abs(level_crossing_beats(z, fs, 0.1) - f0) / f0
    # counting quantization: one crossing in 2 f T_w (26.7) or 4 f T_w (53.4)
    assert np.max(e_real) <= 1 / (2 * f0 * n / fs) + 1e-9
    assert np.max(e_quad) <= 1 / (4 * f0 * n / fs) + 1e-9
    assert np.mean(e_quad) < 0.75 * np.mean(e_real)


LANDING = dict(carrier_hz=4.3e9, sweep_bandwidth_hz=200e6, modulation_hz=300.0, sample_rate_hz=1e6)


def test_triangle_range_and_velocity_signs():
    p = FMCWParams(**LANDING, shape="triangle", max_range_m=100)
    r, v = 20.0, 3.0  # closing
    fb, fd = p.beat_hz(r), p.doppler_hz(v)
    rng_m, vel = triangle_range_velocity(fb - fd, fb + fd, p)  # f_b1 = f_b - f_d on the up ramp
    assert rng_m == pytest.approx(r, rel=1e-12, abs=0)
    assert vel == pytest.approx(v, rel=1e-12, abs=0)
    with pytest.raises(ConfigError, match=r"^shape:"):
        triangle_range_velocity(1.0, 1.0, FMCWParams(**LANDING, shape="sawtooth", max_range_m=100))


def test_sawtooth_range_doppler_coupling():
    p = FMCWParams(**LANDING, shape="sawtooth", max_range_m=100)
    r, v = 20.0, 3.0
    up_beat = p.beat_hz(r) - p.doppler_hz(v)
    bias = sawtooth_range_bias_m(v, p)
    assert bias == pytest.approx(-v * p.carrier_hz / p.slope_hz_per_s, rel=1e-12, abs=0)
    assert bias == pytest.approx(-0.215, abs=1e-3)  # 3 m/s * 4.3 GHz / 6e10 Hz/s
    assert sawtooth_range_m(up_beat, p) == pytest.approx(r + bias, rel=1e-12, abs=0)


def test_slant_range_correction():
    tilt = boresight_tilt_rad(np.deg2rad(10.0), np.deg2rad(20.0))
    assert np.cos(tilt) == pytest.approx(np.cos(np.deg2rad(10)) * np.cos(np.deg2rad(20)), rel=1e-12, abs=0)
    assert vertical_range_m(10_000 / np.cos(0.5), 0.5) == pytest.approx(10_000, rel=1e-12, abs=0)
    with pytest.raises(ConfigError, match=r"^tilt_rad:"):
        vertical_range_m(1.0, np.pi / 2)


def test_false_beat_closed_form_matches_monte_carlo():
    # Mars paper Fig. 9: real 10 kHz, f_s 400 kS/s, N 1024, boxcar, false = more than one bin away
    fs, n, f0, trials = 400e3, 1024, 10e3, 6000
    rng = np.random.default_rng(11)
    snr_db = np.array([-16.0, -13.0])
    p_cf = false_beat_probability(10 ** (snr_db / 10), n, f0, fs)
    t = np.arange(n)
    for s_db, p in zip(snr_db, p_cf):
        s = 10 ** (s_db / 10)
        ph = rng.uniform(0, 2 * np.pi, trials)
        x = np.sqrt(2 * s) * np.cos(2 * np.pi * f0 * t / fs + ph[:, None]) + rng.standard_normal((trials, n))
        p_mc = is_false_estimate(estimate_beats(x, fs, refine="none"), f0, fs, n).mean()
        sd = np.sqrt(p * (1 - p) / trials)
        assert abs(p_mc - p) < 3.5 * sd, (s_db, p_mc, p)


def test_false_beat_1e4_crossing_near_minus_10_5_db():
    from scipy.optimize import brentq

    def g(s_db):
        return np.log10(false_beat_probability(10 ** (s_db / 10), 1024, 10e3, 400e3)) + 4

    crossing = brentq(g, -13, -8, xtol=0.01)
    assert -11.1 < crossing < -9.9  # measured -10.1 dB; the paper's 6 dB is not reproduced under eq. (25)
    assert false_beat_probability(10 ** 0.6, 1024, 10e3, 400e3) < 1e-12


@pytest.mark.parametrize("window", ["boxcar", "hann", ("chebwin", 50)])
@pytest.mark.parametrize("zero_pad", [1, 2])
def test_noise_free_tones_anywhere_from_dc_to_nyquist(window, zero_pad):
    # real tones 1 bin from DC to 1 bin from Nyquist, any phase: the image-aware refinement is exact
    rng = np.random.default_rng(21)
    n = 512
    k = rng.uniform(1.0, n / 2 - 1.0, 600)
    ph = rng.uniform(0, 2 * np.pi, 600)
    x = np.cos(2 * np.pi * k[:, None] * np.arange(n) / n + ph[:, None])
    err_bins = np.abs(estimate_beats(x, float(n), window=window, zero_pad=zero_pad) - k)
    assert err_bins.max() < 1e-3
    z = np.exp(-2j * np.pi * k[:, None] * np.arange(n) / n)
    assert np.abs(estimate_beats(z, float(n), window=window, zero_pad=zero_pad) + k).max() < 1e-4
