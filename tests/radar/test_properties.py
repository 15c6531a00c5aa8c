"""Property-based tests: the detectors and DOA estimators give finite numbers, in their ranges, on any finite
input: silence, constants, tones from 1e-30 to 1e30, spikes, noise, and mixes of them."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from radar.array import ULA, URA
from radar.detection import estimate_beats, level_crossing_beats, spectrum_peaks
from radar.doa import aic, bartlett, esprit, mdl, music, mvdr, root_music

FS = 1.0e6
SETTINGS = settings(max_examples=30, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def signals(draw, shape, complex_=False):
    """A finite array of ``shape``: a mix of silence, a constant, tones, spikes and noise, scaled by 1e-30 to
    1e30, built from drawn parameters (the seed of its noise among them)."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    n = shape[-1]
    t = np.arange(n)
    x = np.zeros(shape, complex if complex_ else float)
    for part in draw(st.lists(st.sampled_from(["constant", "tone", "spike", "noise", "nyquist"]), max_size=4)):
        if part == "constant":
            x = x + draw(st.floats(-1.0, 1.0))
        elif part == "tone":
            f = draw(st.floats(0.0, 0.5))
            phase = rng.uniform(0, 2 * np.pi, shape[:-1] + (1,))
            x = x + (np.exp(1j * (2 * np.pi * f * t + phase)) if complex_ else np.cos(2 * np.pi * f * t + phase))
        elif part == "spike":
            x[..., draw(st.integers(0, n - 1))] += 1.0
        elif part == "nyquist":
            x = x + (-1.0) ** t
        else:
            x = x + rng.standard_normal(shape) + (1j * rng.standard_normal(shape) if complex_ else 0)
    scale = 10.0 ** draw(st.integers(-30, 30))
    out = x * scale
    assert np.all(np.isfinite(out))
    return out


@SETTINGS
@given(x=signals((3, 64)), refine=st.sampled_from(["none", "three_bin", "ml"]),
       window=st.sampled_from(["boxcar", "hann", ("chebwin", 60)]), zero_pad=st.sampled_from([1, 4]))
def test_the_fft_detector_gives_a_finite_beat_in_band_for_any_real_signal(x, refine, window, zero_pad):
    f = estimate_beats(x, FS, refine=refine, window=window, zero_pad=zero_pad)
    assert f.shape == (3,) and np.all(np.isfinite(f))
    assert np.all((f >= 0.0) & (f <= FS / 2))


@SETTINGS
@given(x=signals((2, 64), complex_=True), refine=st.sampled_from(["none", "three_bin", "ml"]))
def test_the_fft_detector_gives_a_finite_signed_beat_for_any_iq_signal(x, refine):
    f = estimate_beats(x, FS, refine=refine)
    assert np.all(np.isfinite(f)) and np.all((f >= -FS / 2) & (f < FS / 2))


@SETTINGS
@given(x=signals((64,)), gate=st.floats(0.0, 0.4))
def test_a_gated_detector_stays_in_its_gate(x, gate):
    f = estimate_beats(x, FS, min_beat_hz=gate * FS)
    assert np.isfinite(f) and gate * FS <= f <= FS / 2


@SETTINGS
@given(x=signals((128,)))
def test_spectrum_peaks_are_finite_and_in_band(x):
    peaks = spectrum_peaks(x, FS)
    f = peaks.frequency_hz
    assert np.all(np.isfinite(f)) and np.all((f >= 0) & (f <= FS / 2))
    assert np.all(np.isfinite(peaks.power_db))


@SETTINGS
@given(x=signals((2, 64)), h=st.floats(1e-12, 1e3))
def test_level_crossing_counts_are_finite_and_at_most_nyquist(x, h):
    f = level_crossing_beats(x, FS, h)
    assert np.all(np.isfinite(f)) and np.all((f >= 0) & (f <= FS / 2 + 1e-9))


def _full_rank(x) -> bool:
    """Whether the snapshots' sample covariance has no (numerically) zero eigenvalue: with noise in every
    element, as a receiver's samples always have."""
    lam = np.linalg.eigvalsh(x @ x.conj().T / x.shape[-1])
    return lam[0] > 1e-9 * lam[-1] > 0


def _check_angles(name, out, shape, full_rank):
    """Finite estimates of ``shape`` with elevations (or theta) in [-pi/2, pi/2]; NaN (invalid) allowed only
    for a rank-deficient covariance (silence, a noise-free plane wave), never inf, never an exception."""
    out = np.asarray(out)
    assert out.shape == shape, name
    assert not np.any(np.isinf(out)), (name, out)
    if full_rank:
        assert np.all(np.isfinite(out)), (name, out)
    finite = out[np.isfinite(out)]
    assert np.all(np.abs(finite) <= np.pi + 1e-12), (name, out)


@SETTINGS
@given(x=signals((8, 16), complex_=True), k=st.integers(1, 3))
def test_ula_doa_estimators_give_finite_angles_within_the_visible_range(x, k):
    ula = ULA(8)
    full = _full_rank(x)
    for name, est in (("music", music), ("root_music", root_music), ("esprit", esprit), ("bartlett", bartlett),
                      ("mvdr", mvdr)):
        theta = est(x, ula, k)
        _check_angles(name, theta, (k,), full or name != "root_music")
        assert np.all(np.abs(theta[np.isfinite(theta)]) <= np.pi / 2 + 1e-12), (name, theta)


@SETTINGS
@given(x=signals((9, 12), complex_=True), k=st.integers(1, 2))
def test_ura_doa_estimators_give_finite_directions(x, k):
    ura = URA(3, 3)
    for name, est in (("music_2d", music), ("esprit_2d", esprit)):
        azel = est(x, ura, k)
        _check_angles(name, azel, (k, 2), True)
        assert np.all(np.abs(azel[:, 1]) <= np.pi / 2 + 1e-12), name


@SETTINGS
@given(x=signals((6, 20), complex_=True))
def test_model_order_is_an_integer_in_range(x):
    for crit in (aic, mdl):
        k = np.asarray(crit(x))
        assert k.dtype.kind in "iu" and 0 <= int(k) <= 5
