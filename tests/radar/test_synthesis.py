"""Beat-signal synthesis: fast (NUFFT) against exact, beat frequencies, power and Doppler signs."""

import numpy as np
import pytest

from flightsim.bench.kernels import benchmark_synthesis
from radar import ConfigError, FMCWParams
from radar.constants import SPEED_OF_LIGHT_M_S as C
from radar.paths import PathSet
from radar.synthesis import beat_signal, sweep_phase_integral_cycles

LANDING = dict(carrier_hz=4.3e9, sweep_bandwidth_hz=200e6, modulation_hz=300.0, sample_rate_hz=1e6)
MARS = dict(carrier_hz=24.15e9, sweep_bandwidth_hz=72.6e6, modulation_hz=66.7, sample_rate_hz=400e3,
            samples_per_ramp=1024)
MARS_20HZ = dict(MARS, modulation_hz=20.0)


def rel_rms(a, b):
    return float(np.sqrt(np.mean(np.abs(a - b) ** 2) / np.mean(np.abs(b) ** 2)))


def ten_paths(rng, range_m, speed_m_s, n_elements=1):
    k = 10
    return PathSet(
        n_elements=n_elements,
        element=rng.integers(0, n_elements, k),
        delay_s=2.0 * (range_m + rng.uniform(-20.0, 20.0, k)) / C,
        delay_rate=-2.0 * speed_m_s * rng.uniform(0.5, 1.0, k) / C,
        amplitude=rng.standard_normal(k) + 1j * rng.standard_normal(k),
    )


@pytest.mark.parametrize("settings, range_m, speed", [
    (LANDING, 100.0, 2.0), (MARS, 3000.0, 10.0), (MARS_20HZ, 3000.0, 10.0)])
@pytest.mark.parametrize("sampling", ["iq", "real"])
def test_fast_matches_exact(settings, range_m, speed, sampling):
    # The acceptance: 1e-3 relative RMS on the blanked samples, 10 paths, up and down ramps.
    rng = np.random.default_rng(7)
    params = FMCWParams(sampling=sampling, installation_delay_s=5e-9, **settings)
    paths = ten_paths(rng, range_m, speed, n_elements=2)
    exact = beat_signal(params, paths, n_ramps=4, first_ramp=3, method="exact")
    fast = beat_signal(params, paths, n_ramps=4, first_ramp=3, method="fast")
    assert fast.shape == exact.shape == (2, 4, params.n_samples)
    assert fast.dtype == (np.complex128 if sampling == "iq" else np.float64)
    assert rel_rms(fast, exact) < 1e-3
    # what it actually achieves (NUFFT tolerance 1e-9): a regression guard far below the bar
    assert rel_rms(fast, exact) < 1e-7


def absolute_sweep_phase(params, t):
    """Transmit phase in cycles at absolute times t >= 0 (ramp 0 starts at 0), summed ramp by ramp."""
    tr = params.ramp_duration_s
    i = np.floor(t / tr).astype(int)
    u = t - i * tr
    f0 = np.where(i % 2 == 1, params.ramp_start_hz(1), params.ramp_start_hz(0))
    s = np.where(i % 2 == 1, params.ramp_slope_hz_per_s(1), params.ramp_slope_hz_per_s(0))
    return i * params.carrier_hz * tr + f0 * u + 0.5 * s * u * u


def test_phase_integral_against_absolute_sweep_phase():
    # The closed form, across the ramp boundary (u < tau), against Xi(t) - Xi(t - tau) from eq. (6).
    params = FMCWParams(**LANDING)
    rng = np.random.default_rng(1)
    for ramp in (1, 2, 5):
        u = rng.uniform(0.0, params.ramp_duration_s, 200)
        tau = rng.uniform(0.0, 4e-6, 200)
        u[:50] = tau[:50] * rng.uniform(0, 1, 50)  # the sample lies in the previous ramp's echo
        t = ramp * params.ramp_duration_s + u
        ref = absolute_sweep_phase(params, t) - absolute_sweep_phase(params, t - tau)
        got = sweep_phase_integral_cycles(params, ramp, u, tau)
        np.testing.assert_allclose(got, ref, rtol=0, atol=2e-5)  # absolute phases ~1e7 cycles: 1e-9 rel


def test_exact_against_absolute_reference_with_moving_paths():
    # Over three ramps, with the delay changing between and within ramps (tau(t) = tau + tau_dot t).
    params = FMCWParams(sampling="iq", **LANDING)
    rng = np.random.default_rng(3)
    paths = ten_paths(rng, 100.0, 30.0)
    got = beat_signal(params, paths, n_ramps=3, method="exact")[0]
    t = np.arange(3)[:, None] * params.ramp_duration_s + params.sample_times_s[None, :]
    tau_t = paths.delay_s[:, None, None] + paths.delay_rate[:, None, None] * t[None]
    phi = absolute_sweep_phase(params, t[None]) - absolute_sweep_phase(params, t[None] - tau_t)
    ref = np.sum(paths.amplitude[:, None, None] * np.exp(2j * np.pi * phi), axis=0)
    assert rel_rms(got, ref) < 1e-6


def phase_slope_hz(x, fs):
    """Frequency of a noise-free complex tone from its unwrapped phase, Hz."""
    phase = np.unwrap(np.angle(x))
    return np.polyfit(np.arange(x.size) / fs, phase, 1)[0] / (2 * np.pi)


@pytest.mark.parametrize("method", ["fast", "exact"])
def test_static_beat_and_power(method):
    params = FMCWParams(sampling="iq", installation_delay_s=10e-9, **LANDING)
    a = 3e-4 * np.exp(0.7j)
    paths = PathSet.single_element(2 * 100.0 / C, a)
    x = beat_signal(params, paths, n_ramps=1, method=method)[0, 0]
    assert phase_slope_hz(x, params.sample_rate_hz) == pytest.approx(params.beat_hz(100.0), rel=1e-9, abs=0)
    assert params.beat_hz(100.0) == pytest.approx(800.5 * 100 + 1.2e11 * 10e-9, rel=1e-3, abs=0)
    # the exact sum to the rounding, the fast one to its own accuracy (1e-9 in amplitude)
    assert np.mean(np.abs(x) ** 2) == pytest.approx(abs(a) ** 2, rel=1e-12 if method == "exact" else 1e-8, abs=0)

    real = FMCWParams(sampling="real", installation_delay_s=10e-9, **LANDING)
    y = beat_signal(real, paths, method=method)[0, 0]
    assert np.var(y) == pytest.approx(abs(a) ** 2, rel=2e-3, abs=0)  # sqrt(2) Re: variance |a|^2
    nfft = 1 << 18
    spec = np.abs(np.fft.rfft(y, nfft))
    peak_hz = np.argmax(spec) * real.sample_rate_hz / nfft
    assert peak_hz == pytest.approx(real.beat_hz(100.0), abs=real.fft_bin_hz / 20)


@pytest.mark.parametrize("method", ["fast", "exact"])
def test_doppler_signs_on_a_triangle(method):
    # Closing at 2 m/s (tau_dot < 0): up ramp f_b - f_d, down ramp -(f_b + f_d), f_d = 2 v f_c / c.
    params = FMCWParams(sampling="iq", **LANDING)
    v = 2.0
    paths = PathSet.single_element(2 * 100.0 / C, 1.0, delay_rate=-2 * v / C)
    x = beat_signal(params, paths, n_ramps=2, method=method)[0]
    f_d = params.doppler_hz(v)
    assert f_d == pytest.approx(57.37, abs=0.01)
    fs, tr = params.sample_rate_hz, params.ramp_duration_s
    t_mid = params.sample_times_s.mean()
    for r, sign in ((0, +1), (1, -1)):
        static_hz = params.slope_hz_per_s * (paths.delay_s[0] + paths.delay_rate[0] * (r * tr + t_mid))
        f = phase_slope_hz(x[r], fs)
        assert np.sign(f) == sign  # I/Q beat negative on the down ramp
        shift = abs(f) - static_hz
        # the Doppler term is -tau_dot times the transmitted frequency at the window's centre
        tau_mid = paths.delay_s[0] + paths.delay_rate[0] * (r * tr + t_mid)
        f_tx = params.ramp_start_hz(r) + params.ramp_slope_hz_per_s(r) * (t_mid - tau_mid)
        assert shift == pytest.approx(sign * paths.delay_rate[0] * f_tx, rel=1e-4, abs=0)
        assert shift == pytest.approx(-sign * f_d, rel=0.01, abs=0)
    f_b1, f_b2 = phase_slope_hz(x[0], fs), -phase_slope_hz(x[1], fs)
    # the down ramp comes T_r later, when the static beat has dropped by S |tau_dot| T_r (2.7 Hz)
    assert (f_b2 - f_b1) / 2 == pytest.approx(f_d + params.slope_hz_per_s * paths.delay_rate[0] * tr / 2,
                                              rel=1e-4, abs=0)


def test_sawtooth_ramps_all_beat_below_for_a_closing_target():
    params = FMCWParams(sampling="iq", shape="sawtooth", **LANDING)
    v = 5.0
    paths = PathSet.single_element(2 * 50.0 / C, 1.0, delay_rate=-2 * v / C)
    x = beat_signal(params, paths, n_ramps=2)[0]
    t_mid = params.sample_times_s.mean()
    for r in range(2):
        static_hz = params.slope_hz_per_s * (paths.delay_s[0] + paths.delay_rate[0] * (
            r * params.ramp_duration_s + t_mid))
        shift = phase_slope_hz(x[r], params.sample_rate_hz) - static_hz
        assert shift == pytest.approx(-params.doppler_hz(v), rel=0.03, abs=0)


def test_elements_get_their_own_paths():
    params = FMCWParams(sampling="iq", **LANDING)
    paths = PathSet(n_elements=3, element=[2, 0, 2], delay_s=np.array([60.0, 80.0, 90.0]) * 2 / C,
                    delay_rate=0.0, amplitude=[1.0, 2.0, 3.0])
    x = beat_signal(params, paths)
    assert np.all(x[1] == 0)
    only0 = beat_signal(params, PathSet.single_element(80.0 * 2 / C, 2.0))
    np.testing.assert_allclose(x[0], only0[0], atol=1e-9)
    assert np.mean(np.abs(x[2]) ** 2) == pytest.approx(1 + 9, rel=0.01, abs=0)


def test_coupling_paths_get_no_installation_delay():
    params = FMCWParams(sampling="iq", installation_delay_s=15e-9, **LANDING)
    coupling = PathSet.single_element(10e-9, 1.0, target_class=np.array([6]))  # "coupling"
    x = beat_signal(params, coupling)[0, 0]
    assert phase_slope_hz(x, params.sample_rate_hz) == pytest.approx(params.slope_hz_per_s * 10e-9, rel=1e-6, abs=0)


def test_if_response_agrees_between_methods():
    params = FMCWParams(sampling="real", **LANDING)
    rng = np.random.default_rng(5)
    paths = ten_paths(rng, 30.0, 10.0)

    def h(f):
        return 1.0 / (1.0 + 1j * 20e3 / np.asarray(f))  # a first-order high-pass, Hermitian

    fast = beat_signal(params, paths, n_ramps=2, if_response=h)
    exact = beat_signal(params, paths, n_ramps=2, method="exact", if_response=h)
    # fast: H at the window-centre beat; exact: H at each sample's instantaneous beat (it chirps by
    # 2 c2 u ~ 13 Hz over the ramp at 10 m/s), so they differ by |dH/df| 13 Hz ~ 3e-4
    assert rel_rms(fast, exact) < 1e-3
    plain = beat_signal(params, paths, n_ramps=2)
    assert np.mean(fast ** 2) < 0.9 * np.mean(plain ** 2)


def test_bad_input():
    params = FMCWParams(**LANDING)  # blanking: the 625 m Nyquist range
    paths = PathSet.single_element(2 * 100.0 / C, 1.0)
    with pytest.raises(ConfigError, match=r"^method"):
        beat_signal(params, paths, method="slow")
    with pytest.raises(ConfigError, match=r"^n_ramps"):
        beat_signal(params, paths, n_ramps=0)
    far = PathSet.single_element(2 * 700.0 / C, 1.0)
    with pytest.raises(ConfigError, match=r"^delay_s"):
        beat_signal(params, far)
    beat_signal(params, far, method="exact")  # the reference models the previous ramp instead
    with pytest.raises(ConfigError, match=r"^delay_s"):
        beat_signal(params, PathSet.single_element(params.ramp_duration_s, 1.0), method="exact")
    with pytest.raises(ConfigError, match=r"^nufft_eps"):
        beat_signal(params, paths, nufft_eps=0.5)
    with pytest.raises(ConfigError, match=r"^delay_rate"):
        beat_signal(params, PathSet.single_element(1e-7, 1.0, delay_rate=-1e-4), n_ramps=4)


def test_first_ramp_sets_the_ramp_and_t0_is_only_a_reference():
    params = FMCWParams(sampling="iq", **LANDING)
    paths = PathSet.single_element(2 * 80.0 / C, 1.0)  # static
    two = beat_signal(params, paths, n_ramps=2, first_ramp=0)
    down = beat_signal(params, paths, n_ramps=1, first_ramp=1, t0_s=12.5)
    np.testing.assert_allclose(down[0, 0], two[0, 1], atol=1e-9)
    assert np.max(np.abs(two[0, 0] - two[0, 1])) > 1.0  # up and down ramps differ


def test_no_paths_gives_zeros():
    params = FMCWParams(sampling="iq", **LANDING)
    empty = PathSet(n_elements=2, element=np.zeros(0, int), delay_s=np.zeros(0), delay_rate=np.zeros(0),
                    amplitude=np.zeros(0))
    x = beat_signal(params, empty, n_ramps=2)
    assert x.shape == (2, 2, params.n_samples) and not np.any(x)


def test_benchmark_keys():
    out = benchmark_synthesis(n_paths=50, n_elements=2, n_samples=256, repeats=1)
    for key in ("fast_s", "exact_s", "fft_s", "synthesis_speedup", "synthesis_vs_fft"):
        assert np.isfinite(out[key]) and out[key] > 0
    assert out["max_rel_diff"] < 1e-6


@pytest.mark.parametrize("max_error", [1e-3, 1e-5])
def test_max_error_bounds_the_fast_error(max_error):
    # max_error is a bound on the RMS error per sample of each element: about 1.1 eps sum |a_k|; here sum |a_k|
    # is ~125 per element, so the tolerances are 1e-6 and 1e-8 instead of the default 1e-9
    rng = np.random.default_rng(11)
    params = FMCWParams(sampling="iq", samples_per_ramp=512, **LANDING)
    k = 200
    paths = PathSet(n_elements=2, element=rng.integers(0, 2, k), delay_s=2 * rng.uniform(50.0, 150.0, k) / C,
                    delay_rate=-2 * rng.uniform(0.0, 3.0, k) / C,
                    amplitude=rng.standard_normal(k) + 1j * rng.standard_normal(k))
    exact = beat_signal(params, paths, n_ramps=2, method="exact")
    fast = beat_signal(params, paths, n_ramps=2, max_error=max_error)
    for e in range(2):
        err = float(np.sqrt(np.mean(np.abs(fast[e] - exact[e]) ** 2)))
        assert err < max_error
    # looser than the default, and still far below the signal
    default = beat_signal(params, paths, n_ramps=2)
    assert rel_rms(fast, exact) > rel_rms(default, exact)
    with pytest.raises(ConfigError, match=r"^max_error"):
        beat_signal(params, paths, max_error=-1.0)


def nufft_terms(monkeypatch) -> list[int]:
    """The Taylor terms (n_trans) of every NUFFT plan the fast synthesis asks for from now on, in order."""
    from radar import synthesis

    calls = []
    orig = synthesis._nufft_plan
    monkeypatch.setattr(synthesis, "_nufft_plan", lambda n_modes, n_trans, eps: calls.append(n_trans)
                        or orig(n_modes, n_trans, eps))
    return calls


def test_shared_chirp_needs_no_taylor_terms(monkeypatch):
    # paths closing at one speed share one chirp: it is factored out, a single NUFFT term is exact
    params = FMCWParams(sampling="iq", **LANDING)
    rng = np.random.default_rng(2)
    k = 20
    paths = PathSet(n_elements=1, element=np.zeros(k, int), delay_s=2 * rng.uniform(50.0, 150.0, k) / C,
                    delay_rate=np.full(k, -2 * 10.0 / C), amplitude=rng.standard_normal(k) + 0j)
    calls = nufft_terms(monkeypatch)
    fast = beat_signal(params, paths, n_ramps=2)
    assert calls == [1, 1]
    assert rel_rms(fast, beat_signal(params, paths, n_ramps=2, method="exact")) < 1e-7


def test_residual_chirp_is_expanded_about_the_middle_of_the_window(monkeypatch):
    """A landing frame's paths close at 0 to 3 m/s (the descent seen at every angle): their chirps over a
    1600-sample window spread over 0 .. 1.5e-3 cycles. Expanded about mu^2 = 0 the Taylor remainder after
    3 terms, (2 pi 7.7e-4)^3 / 3!, is 1.9e-8, above the 1e-8 the 1e-7 tolerance leaves it; about the middle
    of the window (nu = mu^2 - 1/2, half the reach) it is 2.3e-9: 3 NUFFT terms instead of 4, and the samples
    still within the tolerance's bound of the exact sum."""
    params = FMCWParams(sampling="iq", samples_per_ramp=1600, **LANDING)
    rng = np.random.default_rng(5)
    k = 400
    paths = PathSet(n_elements=1, element=np.zeros(k, int), delay_s=2 * rng.uniform(20.0, 60.0, k) / C,
                    delay_rate=-2 * np.concatenate([[0.0, 3.0], rng.uniform(0.0, 3.0, k - 2)]) / C,
                    amplitude=rng.standard_normal(k) + 1j * rng.standard_normal(k))
    calls = nufft_terms(monkeypatch)
    fast = beat_signal(params, paths, n_ramps=2, nufft_eps=1e-7)
    assert calls == [3, 3]
    exact = beat_signal(params, paths, n_ramps=2, method="exact")
    err = np.sqrt(np.mean(np.abs(fast - exact) ** 2, axis=-1))
    assert np.all(err < 1.1e-7 * np.sum(np.abs(paths.amplitude)))
    assert rel_rms(fast, exact) < 1e-5


def test_phasors_from_the_table_match_the_exponential():
    from radar.synthesis import _cis_cycles

    rng = np.random.default_rng(8)
    phase = np.concatenate([rng.uniform(0.0, 1.0, 100_000), [0.0, 0.25, 0.5, 1.0 - 1e-16, 1.0 / 4096]])
    got = _cis_cycles(phase)
    assert np.max(np.abs(got - np.exp(2j * np.pi * phase))) < 2e-15
    assert np.max(np.abs(np.abs(got) - 1.0)) < 2e-15


def test_fast_synthesis_is_the_same_on_one_and_on_two_threads():
    """The transforms (one per element and ramp) spread over threads write their own outputs: the samples
    are bit for bit those of one thread."""
    from radar import synthesis

    rng = np.random.default_rng(21)
    params = FMCWParams(carrier_hz=4.3e9, sweep_bandwidth_hz=200e6, modulation_hz=300.0, sample_rate_hz=1e6,
                        sampling="iq", samples_per_ramp=512)
    k, n_el = 3000, 6
    paths = PathSet(n_elements=n_el, element=rng.integers(0, n_el, k),
                    delay_s=2.0 * rng.uniform(20.0, 120.0, k) / 299_792_458.0,
                    delay_rate=-2.0 * rng.uniform(0.0, 4.0, k) / 299_792_458.0,
                    amplitude=rng.standard_normal(k) + 1j * rng.standard_normal(k))
    before = synthesis.set_threads(1)
    try:
        one = beat_signal(params, paths, n_ramps=2)
        synthesis.set_threads(2)
        assert synthesis.synthesis_threads() == 2
        two = beat_signal(params, paths, n_ramps=2)
    finally:
        synthesis.set_threads(before)
    assert np.array_equal(one, two)
    assert np.max(np.abs(one)) > 0
    with pytest.raises(ConfigError, match="threads"):
        synthesis.set_threads(0)
