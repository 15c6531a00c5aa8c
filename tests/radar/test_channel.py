"""The receiver: noise level, high-pass filter, coupling spur, ADC."""

import math

import numpy as np
import pytest
from scipy import signal

from radar import ConfigError, FMCWParams
from radar.channel import (
    ReceiverParams,
    coupling_paths,
    filter_stationary_noise,
    highpass_response,
    noise_variance_w,
    quantize,
    receive,
)
from radar.constants import BOLTZMANN_J_K
from radar.constants import SPEED_OF_LIGHT_M_S as C
from radar.paths import PathSet
from radar.synthesis import beat_signal

LANDING = dict(carrier_hz=4.3e9, sweep_bandwidth_hz=200e6, modulation_hz=300.0, sample_rate_hz=1e6)
# The Mars paper's bench (Tables III-V, Fig. 16): 200 MHz, f_m 1 kHz, 400 kS/s, 2.25 m-equivalent cables.
BENCH = dict(carrier_hz=24.15e9, sweep_bandwidth_hz=200e6, modulation_hz=1e3, sample_rate_hz=400e3,
             installation_delay_s=2 * 2.25 / C)


def no_paths(n_elements=1):
    return PathSet(n_elements=n_elements, element=np.zeros(0, int), delay_s=np.zeros(0),
                   delay_rate=np.zeros(0), amplitude=np.zeros(0))


def _check_noise_is_k_tsys_bn(sampling):
    """The receiver's noise against k T_sys B_n computed here from the constants (not from radar.noise)."""
    params = FMCWParams(sampling=sampling, **LANDING)
    rx = ReceiverParams(noise_figure_db=6.0, antenna_temperature_k=210.0)
    t_sys = 210.0 + 290.0 * (10**0.6 - 1)
    b_n = 1e6  # f_s for both: the real IF carries the image sideband's noise too
    expected = BOLTZMANN_J_K * t_sys * b_n
    assert noise_variance_w(params, rx) == pytest.approx(expected, rel=1e-12, abs=0)
    y = receive(params, no_paths(4), rx, np.random.default_rng(11), n_ramps=4)
    assert y.shape == (4, 4, params.n_samples)
    n = y.size  # 26 592 samples: the variance estimate's standard error is 0.9% (real), 0.6% (I/Q)
    assert np.mean(np.abs(y) ** 2) == pytest.approx(expected, rel=0.03, abs=0)
    if sampling == "iq":
        assert y.dtype == np.complex128
        assert np.var(y.real) == pytest.approx(expected / 2, rel=0.04, abs=0)
        assert abs(np.mean(y * y)) < 4 * expected / math.sqrt(n)  # circular: E n^2 = 0
    else:
        assert y.dtype == np.float64


@pytest.mark.parametrize("sampling", ["real", "iq"])
def test_noise_variance_is_k_tsys_bn(sampling):
    _check_noise_is_k_tsys_bn(sampling)


@pytest.mark.parametrize("sampling", ["real", "iq"])
@pytest.mark.parametrize("where, factor", [("channel", 2.0), ("noise", 0.5)])
def test_a_doubled_or_halved_noise_power_fails_the_noise_test(monkeypatch, sampling, where, factor):
    """The noise powers are about 1e-14 W, below pytest.approx's default absolute tolerance of 1e-12: the check
    above compares with abs=0, so a receiver whose noise power is off by a factor of two fails it. Doubled in
    the receiver's noise draw (radar.channel), or k T B halved where it is computed (radar.noise)."""
    import radar.channel
    import radar.noise

    if where == "channel":
        var = radar.channel.noise_variance_w
        monkeypatch.setattr(radar.channel, "noise_variance_w", lambda p, r: factor * var(p, r))
    else:
        monkeypatch.setattr(radar.noise, "BOLTZMANN_J_K", factor * BOLTZMANN_J_K)
    with pytest.raises(AssertionError):
        _check_noise_is_k_tsys_bn(sampling)
    # and the default tolerance would have let it through: the reason the check passes abs=0
    assert factor * 1.4e-14 == pytest.approx(1.4e-14, rel=0.03)


def test_same_seed_same_samples():
    params = FMCWParams(sampling="iq", adc_bits=10, **LANDING)
    rx = ReceiverParams(highpass_hz=15e3, coupling_range_m=1.5, coupling_power_w=1e-9)
    paths = PathSet.single_element(2 * 100.0 / C, 1e-6)
    a = receive(params, paths, rx, np.random.default_rng(3), n_ramps=2)
    b = receive(params, paths, rx, np.random.default_rng(3), n_ramps=2)
    assert np.array_equal(a, b)


def test_highpass_attenuates_4khz_by_the_design_value():
    # Butterworth order 4 at 15 kHz: |H(4 kHz)|^2 = 1 / (1 + (15/4)^8), -45.9 dB
    design_db = -10 * math.log10(1 + (15 / 4) ** 8)
    assert design_db == pytest.approx(-45.92, abs=0.01)
    rx = ReceiverParams(highpass_hz=15e3, highpass_order=4)
    h = highpass_response(rx)
    assert 20 * np.log10(abs(h(4e3))) == pytest.approx(design_db, abs=1e-9)
    assert 20 * np.log10(abs(h(15e3))) == pytest.approx(-3.01, abs=0.01)
    assert h(-4e3) == pytest.approx(np.conj(h(4e3)))
    # a 4 kHz tone (a path 1.5 m away at the bench's slope 4e11 Hz/s) through receive(), noise-free
    params = FMCWParams(sampling="real", **{**BENCH, "installation_delay_s": 0.0})
    tau = 4e3 / params.slope_hz_per_s
    paths = PathSet.single_element(tau, 1e-3)
    quiet = ReceiverParams(antenna_temperature_k=0.0, noise_figure_db=0.0)
    plain = receive(params, paths, quiet, np.random.default_rng(0), n_ramps=2)
    filt = receive(params, paths, ReceiverParams(antenna_temperature_k=0.0, noise_figure_db=0.0,
                                                 highpass_hz=15e3), np.random.default_rng(0), n_ramps=2)
    measured_db = 10 * np.log10(np.mean(filt**2) / np.mean(plain**2))
    assert measured_db == pytest.approx(design_db, abs=0.05)
    # a time-domain digital Butterworth run long past its transient agrees (bilinear warping: < 0.3 dB)
    fs = params.sample_rate_hz
    t = np.arange(40000) / fs
    sos = signal.butter(4, 15e3, "highpass", fs=fs, output="sos")
    y = signal.sosfilt(sos, np.cos(2 * np.pi * 4e3 * t))[20000:]
    assert 10 * np.log10(2 * np.mean(y**2)) == pytest.approx(design_db, abs=0.3)


def test_highpass_shapes_the_noise():
    params = FMCWParams(sampling="real", **BENCH)
    rx = ReceiverParams(highpass_hz=15e3)
    y = receive(params, no_paths(8), rx, np.random.default_rng(2), n_ramps=16)
    # white noise over 0..200 kHz through |H|^2: the mean of |H|^2 over the band
    f = np.linspace(0, 200e3, 200001)[1:]
    kept = np.mean(1 / (1 + (15e3 / f) ** 8))
    assert kept == pytest.approx(1 - 15 / 200 * 0.9, abs=0.02)  # loses ~ the band below f_hp
    assert np.var(y) / noise_variance_w(params, rx) == pytest.approx(kept, rel=0.03, abs=0)
    # and the noise spectrum is high-passed: the bins below 5 kHz hold almost nothing
    spec = np.mean(np.abs(np.fft.rfft(y, axis=-1)) ** 2, axis=(0, 1))
    freqs = np.fft.rfftfreq(y.shape[-1], 1 / params.sample_rate_hz)
    assert np.mean(spec[(freqs > 0) & (freqs < 5e3)]) < 1e-2 * np.mean(spec[freqs > 50e3])


def test_filter_stationary_noise_complex_matches_real():
    rng = np.random.default_rng(4)
    h = highpass_response(ReceiverParams(highpass_hz=20e3))
    x = rng.standard_normal((3, 512))
    np.testing.assert_allclose(filter_stationary_noise(x + 0j, 400e3, h).real,
                               filter_stationary_noise(x, 400e3, h), atol=1e-12)


def peak_hz(x, fs, nfft=1 << 16, min_hz=500.0):
    spec = np.abs(np.fft.rfft(x * np.hanning(x.size), nfft))
    f = np.fft.rfftfreq(nfft, 1 / fs)
    spec[f < min_hz] = 0
    return f[np.argmax(spec)]


def test_coupling_spur_beats_at_its_equivalent_range():
    # 1.5 m equivalent (total delay 10 ns) at the bench's 4e11 Hz/s: the paper's ~4 kHz spur
    params = FMCWParams(sampling="iq", **BENCH)
    rx = ReceiverParams(coupling_range_m=1.5, coupling_power_w=1e-6, coupling_phase_rad=0.3)
    cp = coupling_paths(rx, 2)
    assert cp.n_paths == 2 and np.all(cp.target_class == 6) and np.all(cp.object_id == -1)
    x = beat_signal(params, cp)
    phase = np.unwrap(np.angle(x[1, 0]))
    f = np.polyfit(np.arange(phase.size) / params.sample_rate_hz, phase, 1)[0] / (2 * np.pi)
    assert f == pytest.approx(params.slope_hz_per_s * 2 * 1.5 / C, rel=1e-9, abs=0)
    assert f == pytest.approx(4.0e3, rel=0.01, abs=0)
    # without cables the same spur sits at the radar's beat of 1.5 m
    bare = FMCWParams(sampling="iq", **{**BENCH, "installation_delay_s": 0.0})
    xb = beat_signal(bare, cp)[0, 0]
    phase = np.unwrap(np.angle(xb))
    fb = np.polyfit(np.arange(phase.size) / bare.sample_rate_hz, phase, 1)[0] / (2 * np.pi)
    assert fb == pytest.approx(bare.beat_hz(1.5), rel=1e-9, abs=0)
    assert np.mean(np.abs(x) ** 2) == pytest.approx(1e-6, rel=1e-8, abs=0)  # the fast synthesis: 1e-9 in amplitude
    assert coupling_paths(ReceiverParams(), 3).n_paths == 0


def test_bench_coupling_wins_without_highpass_and_the_wall_wins_with_it():
    # Fig. 16: a wall at 10 m (beat 32.7 kHz with the cables) and a 20 dB stronger coupling spur at 4 kHz
    params = FMCWParams(sampling="real", **BENCH)
    wall = PathSet.single_element(2 * 10.0 / C, 1e-5)
    wall_hz = params.beat_hz(10.0)
    assert wall_hz == pytest.approx(32.7e3, rel=0.01, abs=0)
    rng = np.random.default_rng(9)
    base = dict(coupling_range_m=1.5, coupling_power_w=1e-8)
    y0 = receive(params, wall, ReceiverParams(**base), rng)[0, 0]
    y1 = receive(params, wall, ReceiverParams(highpass_hz=15e3, **base), rng)[0, 0]
    assert peak_hz(y0, params.sample_rate_hz) == pytest.approx(4.0e3, abs=params.fft_bin_hz / 2)
    assert peak_hz(y1, params.sample_rate_hz) == pytest.approx(wall_hz, abs=params.fft_bin_hz / 2)


def test_loss_scales_the_scene_paths_only():
    params = FMCWParams(sampling="iq", **LANDING)
    paths = PathSet.single_element(2 * 100.0 / C, 1e-3)
    quiet = dict(antenna_temperature_k=0.0, noise_figure_db=0.0)
    y = receive(params, paths, ReceiverParams(loss_db=3.0, **quiet), np.random.default_rng(0))
    assert np.mean(np.abs(y) ** 2) == pytest.approx(1e-6 * 10**-0.3, rel=1e-9, abs=0)


def test_quantizer_error_and_clipping():
    rng = np.random.default_rng(5)
    x = rng.uniform(-1, 1, 200000)
    q = quantize(x, 8, 1.0)
    step = 2 / 256
    assert np.var(q - x) == pytest.approx(step**2 / 12, rel=0.02, abs=0)
    assert len(np.unique(q)) == 256
    assert np.all(quantize(np.array([5.0, -5.0]), 8, 1.0) == [1 - step / 2, -1 + step / 2])
    z = quantize(x + 1j * x[::-1], 4, 1.0)
    assert np.array_equal(z.real, quantize(x, 4, 1.0))


def test_adc_with_automatic_gain_keeps_the_signal():
    params = FMCWParams(sampling="real", adc_bits=12, **LANDING)
    paths = PathSet.single_element(2 * 100.0 / C, 1e-6)
    rx = ReceiverParams()
    y = receive(params, paths, rx, np.random.default_rng(1))
    ideal = receive(FMCWParams(sampling="real", **LANDING), paths, rx, np.random.default_rng(1))
    # 12 bits, full scale 4x RMS: step D = 8 RMS / 4096, error D^2/12 over RMS^2: -65.0 dB
    err_db = 10 * np.log10(np.var(y - ideal) / np.var(ideal))
    assert err_db == pytest.approx(10 * np.log10(64 / (12 * 4096**2)), abs=0.5)
    clipped = receive(params, paths, ReceiverParams(adc_full_scale=1e-7), np.random.default_rng(1))
    assert np.max(np.abs(clipped)) <= 1e-7


def test_receiver_params_validation():
    with pytest.raises(ConfigError, match=r"^noise_figure_db"):
        ReceiverParams(noise_figure_db=-1.0)
    with pytest.raises(ConfigError, match=r"^highpass_hz"):
        ReceiverParams(highpass_hz=0.0)
    with pytest.raises(ConfigError, match=r"^highpass_order"):
        ReceiverParams(highpass_order=0)
    with pytest.raises(ConfigError, match=r"^coupling_power_w"):
        ReceiverParams(coupling_power_w=float("nan"))
    with pytest.raises(ConfigError, match=r"^rng"):
        receive(FMCWParams(**LANDING), no_paths(), ReceiverParams(), rng=42)
    assert ReceiverParams(noise_figure_db=6.0, antenna_temperature_k=210.0).system_temperature_k == (
        pytest.approx(210 + 290 * (10**0.6 - 1)))


def urban_like_paths(rng, n_elements=2, per_element=600):
    """Many paths 80-200 m away closing at 1.5-2.5 m/s, amplitudes over 40 dB, per-sample SNR ~45 dB."""
    k = n_elements * per_element
    amp = 10 ** (rng.uniform(-2.0, 0.0, k)) * 3e-6 * np.exp(2j * np.pi * rng.uniform(0, 1, k))
    return PathSet(n_elements=n_elements, element=np.tile(np.arange(n_elements), per_element),
                   delay_s=2 * rng.uniform(80.0, 200.0, k) / C, delay_rate=-2 * rng.uniform(1.5, 2.5, k) / C,
                   amplitude=amp)


@pytest.mark.parametrize("sampling", ["real", "iq"])
def test_fast_synthesis_error_is_a_hundredth_of_the_noise(sampling):
    # receive() lets the NUFFT tolerance follow the noise: the samples differ from the exact synthesis's (same
    # noise draw) by an RMS of at most SYNTHESIS_NOISE_FRACTION of the noise's RMS per real channel, although
    # the signal is ~45 dB above the noise and the tolerance it picks is far looser than the 1e-9 default.
    from radar import synthesis
    from radar.channel import SYNTHESIS_NOISE_FRACTION

    params = FMCWParams(sampling=sampling, samples_per_ramp=512, **LANDING)
    rx = ReceiverParams()
    paths = urban_like_paths(np.random.default_rng(3))
    sigma = math.sqrt(noise_variance_w(params, rx) / 2.0)
    fast = receive(params, paths, rx, np.random.default_rng(9), n_ramps=2)
    exact = receive(params, paths, rx, np.random.default_rng(9), n_ramps=2, method="exact")
    clean = beat_signal(params, paths, n_ramps=2, method="exact")
    assert 10 * math.log10(np.mean(np.abs(clean) ** 2) / (2 * sigma**2)) > 35.0
    err = float(np.sqrt(np.mean(np.abs(fast - exact) ** 2)))
    assert err < SYNTHESIS_NOISE_FRACTION * sigma
    weights = np.abs(paths.amplitude[paths.element == 0])
    eps = float(synthesis._element_eps(np.sum(weights), 1e-9, SYNTHESIS_NOISE_FRACTION * sigma))
    assert 1e-8 <= eps <= 1e-5  # the noise, not the 1e-9 default, set it
