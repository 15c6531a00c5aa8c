"""Single-antenna FM-CW detection: FFT beat estimation, level crossing, range and velocity from ramps.

Conventions (docs/conventions.md): SNR without a qualifier is the per-sample IF SNR, signal variance over
noise variance at the ADC (landing paper eq. 25); for a real tone A cos(.) in white noise of variance
sigma^2 it is A^2 / (2 sigma^2). Beats of real samples are >= 0; beats of complex (I/Q) samples are signed.

FFT detector
    :func:`estimate_beats` (batched over leading axes) and :func:`estimate_beat` (one 1-D signal):
    window by :func:`scipy.signal.get_window` name, zero padding, a peak search above a minimum beat (the
    minimum-range gate), then one of three refinements:

    - ``"none"``: the bin frequency k f_s / N_fft (the staircase of the landing paper's Fig. 5);
    - ``"three_bin"``: a three-bin interpolator on the complex spectrum (Jacobsen's estimator with
      Candan's bias correction for the unpadded boxcar; a Gaussian, log-magnitude parabola otherwise);
    - ``"ml"``: least squares over one bin around the three-bin estimate with the full real-signal model
      a cos(w n) + b sin(w n), so the negative-frequency image is modelled (for a real tone near DC or
      Nyquist the image biases the interpolators that treat the positive-frequency peak alone). For white
      Gaussian noise and the boxcar window it is the maximum-likelihood estimator and reaches the
      Cramer-Rao bound :func:`crb_real_tone_hz2` above the threshold SNR.

    :func:`spectrum_peaks` returns every peak (frequency, power) of one spectrum, for multipath.

Level crossing
    :func:`level_crossing_beats`: a comparator with hysteresis (a Schmitt trigger at +/- h) feeding a
    counter over the time window; with a quadrature beat both I and Q are counted (four crossings per
    cycle instead of two). Landing paper Sec. II and Figs. 6-7, after Vidmar's altimeter.

Ramps
    :func:`triangle_range_velocity` (f_b = (f_b1 + f_b2)/2, f_d = (f_b2 - f_b1)/2, the signs of
    docs/conventions.md) and :func:`sawtooth_range_m` with :func:`sawtooth_range_bias_m` (the range-Doppler
    coupling), and the slant-range correction :func:`vertical_range_m`.

False beat estimate
    :func:`false_beat_probability`: the closed-form probability that the FFT peak lies more than one bin
    from a real tone's frequency (Mars paper Fig. 9).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal as _sig
from scipy import special as _special

from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError
from radar.numeric import tones
from radar.waveform import FMCWParams

REFINEMENTS = ("none", "three_bin", "ml")
#: Bins each side of the peak (unpadded) that the least-squares refinement fits.
ML_HALF_BAND = 5

# --------------------------------------------------------------------------------------------------------
# Cramer-Rao bound
# --------------------------------------------------------------------------------------------------------


def crb_real_tone_hz2(snr, n_samples: int, sample_rate_hz: float):
    """Cramer-Rao bound on the variance of a real tone's frequency, Hz^2.

    CRB_real = 12 f_s^2 / ((2 pi)^2 SNR N (N^2 - 1)), SNR = A^2 / (2 sigma^2) linear (docs/conventions.md,
    the Rife-Boorstyn bound for a tone away from DC and Nyquist).

    Parameters
    ----------
    snr : float or array, linear (not dB)
    n_samples : int
    sample_rate_hz : float
    """
    snr = np.asarray(snr, dtype=float)
    n = float(n_samples)
    return 12.0 * sample_rate_hz**2 / ((2 * np.pi) ** 2 * snr * n * (n * n - 1.0))


# --------------------------------------------------------------------------------------------------------
# Spectrum
# --------------------------------------------------------------------------------------------------------


def window_samples(window, n_samples: int) -> np.ndarray:
    """(n_samples,) float: a window by :func:`scipy.signal.get_window` name (``"boxcar"``, ``"hann"``,
    ``("chebwin", 50)``), symmetric (``fftbins=False``)."""
    try:
        return np.asarray(_sig.get_window(window, n_samples, fftbins=False), dtype=float)
    except (ValueError, TypeError) as err:
        raise ConfigError(f"window: {window!r} is not a scipy.signal.get_window name ({err})") from None


def _check_signal(x, sample_rate_hz: float, zero_pad: int) -> np.ndarray:
    x = np.asarray(x)
    if x.ndim < 1 or x.shape[-1] < 4:
        raise ConfigError(f"x: need at least 4 samples along the last axis, got shape {x.shape}")
    if not (np.isfinite(sample_rate_hz) and sample_rate_hz > 0):
        raise ConfigError(f"sample_rate_hz: must be a finite positive number, got {sample_rate_hz!r}")
    if not (isinstance(zero_pad, int | np.integer) and zero_pad >= 1):
        raise ConfigError(f"zero_pad: must be an integer >= 1, got {zero_pad!r}")
    if not np.iscomplexobj(x):
        x = x.astype(float, copy=False)
    return x


def beat_spectrum(x, sample_rate_hz: float, *, window="boxcar", zero_pad: int = 1):
    """Windowed, zero-padded spectrum of the beat signal.

    Parameters
    ----------
    x : (..., N) float or complex
        Real samples give the one-sided spectrum (rfft, 0 ... f_s/2); complex I/Q samples the two-sided
        one (fft, in ``numpy.fft.fftfreq`` order, signed frequencies).
    sample_rate_hz : float
    window : str or tuple
        :func:`scipy.signal.get_window` name.
    zero_pad : int
        FFT length is ``zero_pad * N``.

    Returns
    -------
    freq_hz : (N_fft or N_fft//2 + 1,) float, Hz
    spectrum : (..., len(freq_hz)) complex
        The DFT of the windowed signal, scaled so that a tone A exp(j w n) of unit-gain window peaks at
        A (complex) or a real tone A cos(w n) at A/2: X_k / sum(window).
    """
    x = _check_signal(x, sample_rate_hz, zero_pad)
    n = x.shape[-1]
    w = window_samples(window, n)
    nfft = int(zero_pad) * n
    if np.iscomplexobj(x):
        spec = np.fft.fft(x * w, n=nfft, axis=-1)
        freq = np.fft.fftfreq(nfft, d=1.0 / sample_rate_hz)
    else:
        spec = np.fft.rfft(x * w, n=nfft, axis=-1)
        freq = np.fft.rfftfreq(nfft, d=1.0 / sample_rate_hz)
    return freq, spec / w.sum()


def _gate_mask(freq_hz: np.ndarray, min_beat_hz: float, max_beat_hz: float | None) -> np.ndarray:
    af = np.abs(freq_hz)
    mask = af >= min_beat_hz
    if max_beat_hz is not None:
        mask &= af <= max_beat_hz
    return mask


# --------------------------------------------------------------------------------------------------------
# Sub-bin refinement
# --------------------------------------------------------------------------------------------------------


def _three_bin_delta(xm, x0, xp, *, jacobsen: bool, n_samples: int):
    """Sub-bin offset (in FFT bins) of the peak from three complex bins (..,) each.

    Jacobsen: delta = Re[(X_{k-1} - X_{k+1}) / (2 X_k - X_{k-1} - X_{k+1})], times Candan's correction
    tan(pi/N)/(pi/N) (E. Jacobsen, P. Kootsookos, IEEE SP Mag. 2007; C. Candan, IEEE SPL 2011). Otherwise
    the Gaussian interpolator: a parabola through the log magnitudes.
    """
    if jacobsen:
        den = 2 * x0 - xm - xp
        safe = np.where(np.abs(den) > 0, den, 1.0)
        delta = np.real((xm - xp) / safe)
        delta *= np.tan(np.pi / n_samples) / (np.pi / n_samples)
    else:
        tiny = np.finfo(float).tiny
        lm, l0, lp = (np.log(np.abs(v) + tiny) for v in (xm, x0, xp))
        den = 2 * l0 - lm - lp
        safe = np.where(den > 0, den, 1.0)
        delta = np.where(den > 0, (lp - lm) / (2 * safe), 0.0)
    return np.clip(delta, -0.5, 0.5)


def _band_columns(weights, omega, kbins, nfft: int, real: bool):
    """DFT of the windowed model tone at the bins ``kbins`` (m, B): (m, B, 2) real-model columns or (m, B).

    E+_k = sum_n w_n exp(j(omega - 2 pi k / N_fft) n), one FFT of w exp(j omega n) per signal;
    E-_k = sum_n w_n exp(j(-omega - 2 pi k / N_fft) n) = conj(E+ at bin -k) for a real window. The real
    model a cos + b sin has the columns C = (E+ + E-)/2 and S = (E+ - E-)/(2j), so the negative-frequency
    image is part of the model.
    """
    tone = tones(omega, weights.shape[0])
    tone *= weights
    full = np.fft.fft(tone, n=nfft, axis=-1)
    ep = np.take_along_axis(full, kbins % nfft, axis=-1)
    if not real:
        return ep
    em = np.conj(np.take_along_axis(full, (-kbins) % nfft, axis=-1))
    return np.stack([(ep + em) / 2, (ep - em) / 2j], axis=-1)


def _band_objective(xk, weights, omega, kbins, nfft: int, real: bool):
    """Concentrated least-squares objective of one tone fitted to the spectrum bins ``kbins``, (m,).

    Real: J = g^T G^{-1} g with g_i = Re sum conj(M_i) X, G_ij = Re sum conj(M_i) M_j over the model
    columns M = (C, S); complex: J = |sum conj(E+) X|^2 / sum |E+|^2.
    """
    cols = _band_columns(weights, omega, kbins, nfft, real)
    if not real:
        return np.abs(np.sum(np.conj(cols) * xk, axis=-1)) ** 2 / np.sum(np.abs(cols) ** 2, axis=-1)
    g = np.real(np.einsum("mbi,mb->mi", np.conj(cols), xk))
    gm = np.real(np.einsum("mbi,mbj->mij", np.conj(cols), cols))
    det = gm[:, 0, 0] * gm[:, 1, 1] - gm[:, 0, 1] ** 2
    det = np.where(det > 1e-12 * (gm[:, 0, 0] * gm[:, 1, 1] + 1e-300), det, np.inf)
    return (gm[:, 1, 1] * g[:, 0] ** 2 - 2 * gm[:, 0, 1] * g[:, 0] * g[:, 1] + gm[:, 0, 0] * g[:, 1] ** 2) / det


def _ml_refine(spec, k, weights, omega0, nfft: int, real: bool, half_band: int):
    """Maximize the band objective near ``omega0`` (m,) rad/sample by finite-difference Newton steps,
    each clipped to half a bin (2 pi / N), the result kept within one bin of ``omega0``.

    ``spec`` (m, n_bins) is the unnormalized windowed DFT of length ``nfft``; ``k`` (m,) the peak bins. The
    fit uses the 2 ``half_band`` + 1 bins around the peak (in units of the unpadded bin), so tones
    outside the band enter only through their sidelobes there.
    """
    n = weights.shape[0]
    pad = nfft // n
    nbins = spec.shape[-1]
    offsets = np.arange(-half_band * pad, half_band * pad + 1, pad)
    kb = k[:, None] + offsets[None, :]
    if real:  # reflect below DC / beyond Nyquist onto valid bins (conjugate symmetry)
        kb = np.abs(kb)
        kb = np.where(kb > nbins - 1, 2 * (nbins - 1) - kb, kb)
    else:
        kb = kb % nbins
    xk = np.take_along_axis(spec, kb, axis=-1)
    bin_rad = 2 * np.pi / n
    omega = omega0.copy()
    m = omega.shape[0]
    xk3, kb3 = np.concatenate([xk] * 3), np.concatenate([kb] * 3)
    for frac in (0.05, 0.01, 0.002, 0.0005):
        h = frac * bin_rad
        # the three probes of every signal in one evaluation (one FFT batch instead of three)
        j3 = _band_objective(xk3, weights, np.concatenate([omega - h, omega, omega + h]), kb3, nfft, real)
        jm, j0, jp = j3[:m], j3[m:2 * m], j3[2 * m:]
        curv = jm - 2 * j0 + jp
        concave = curv < 0
        step = np.where(concave, h * (jm - jp) / (2 * np.where(concave, curv, -1.0)), np.sign(jp - jm) * 0.25 * bin_rad)
        step = np.clip(step, -0.5 * bin_rad, 0.5 * bin_rad)
        omega = np.clip(omega + step, omega0 - bin_rad, omega0 + bin_rad)
    if real:
        omega = np.clip(omega, 1e-9, np.pi - 1e-9)
    return omega


# --------------------------------------------------------------------------------------------------------
# FFT detector
# --------------------------------------------------------------------------------------------------------


def estimate_beats(
    x,
    sample_rate_hz: float,
    *,
    window="boxcar",
    refine: str = "ml",
    zero_pad: int = 1,
    min_beat_hz: float = 0.0,
    max_beat_hz: float | None = None,
) -> np.ndarray:
    """Beat frequency of the strongest spectral peak of each signal, vectorized over leading axes.

    Parameters
    ----------
    x : (..., N) float or complex
        Beat samples; the last axis is time. Real samples give beats in [0, f_s/2]; complex I/Q samples
        signed beats in [-f_s/2, f_s/2).
    sample_rate_hz : float
    window : str or tuple
        :func:`scipy.signal.get_window` name: ``"boxcar"``, ``"hann"``, ``("chebwin", 50)``, ...
    refine : {"none", "three_bin", "ml"}
        Sub-bin refinement (module docstring). ``"ml"`` uses the window as least-squares weights (the
        maximum-likelihood estimator for the boxcar).
    zero_pad : int
        FFT length ``zero_pad * N`` for the peak search.
    min_beat_hz : float
        Minimum-range gate: peaks with |f| below it are ignored (an installation's minimum range).
    max_beat_hz : float, optional
        Peaks with |f| above it are ignored.

    Returns
    -------
    beat_hz : (...,) float, Hz
    """
    if refine not in REFINEMENTS:
        raise ConfigError(f"refine: must be one of {', '.join(REFINEMENTS)}, got {refine!r}")
    if not (np.isfinite(min_beat_hz) and min_beat_hz >= 0):
        raise ConfigError(f"min_beat_hz: must be finite and >= 0, got {min_beat_hz!r}")
    x = _check_signal(x, sample_rate_hz, zero_pad)
    real = not np.iscomplexobj(x)
    n = x.shape[-1]
    nfft = int(zero_pad) * n
    freq, spec = beat_spectrum(x, sample_rate_hz, window=window, zero_pad=zero_pad)
    power = spec.real**2 + spec.imag**2
    mask = _gate_mask(freq, min_beat_hz, max_beat_hz)
    if not mask.any():
        raise ConfigError(f"min_beat_hz: the gate {min_beat_hz:g} Hz .. {max_beat_hz} Hz leaves no FFT bin")
    # a peak is a local maximum inside the gate (not the gate's edge on the skirt of a gated-out tone)
    if mask.all():  # no gate: the largest bin is a local maximum
        k = np.argmax(power, axis=-1)
    else:
        if real:
            left = np.concatenate([power[..., :1], power[..., :-1]], axis=-1)
            right = np.concatenate([power[..., 1:], power[..., -1:]], axis=-1)
        else:
            left, right = np.roll(power, 1, axis=-1), np.roll(power, -1, axis=-1)
        local = (power >= left) & (power >= right) & mask
        local |= mask & ~local.any(axis=-1, keepdims=True)  # no local maximum: the gated maximum
        k = np.argmax(np.where(local, power, -1.0), axis=-1)
    if refine == "none":
        return freq[k]
    if real:  # interpolation needs both neighbours; the refinement moves the estimate back towards DC/Nyquist
        k = np.clip(k, 1, spec.shape[-1] - 2)

    nbins = spec.shape[-1]
    if real:
        km, kp = np.clip(k - 1, 0, nbins - 1), np.clip(k + 1, 0, nbins - 1)
    else:
        km, kp = (k - 1) % nbins, (k + 1) % nbins
    take = lambda idx: np.take_along_axis(spec, idx[..., None], axis=-1)[..., 0]  # noqa: E731
    jac = zero_pad == 1 and _is_boxcar(window)
    delta = _three_bin_delta(take(km), take(k), take(kp), jacobsen=jac, n_samples=n)
    bins = k + delta
    if not real:
        bins = np.where(bins >= nfft / 2, bins - nfft, bins)
    f3 = bins * sample_rate_hz / nfft
    if refine == "three_bin":
        return np.clip(f3, 0.0, sample_rate_hz / 2) if real else f3
    weights = window_samples(window, n)
    omega0 = 2 * np.pi * f3 / sample_rate_hz
    if real:
        omega0 = np.clip(omega0, 1e-6, np.pi - 1e-6)
    raw = spec * weights.sum()  # back to the unnormalized DFT
    shape = omega0.shape
    raw2, k2, o2 = raw.reshape(-1, raw.shape[-1]), k.reshape(-1), omega0.reshape(-1)
    band = 2 * ML_HALF_BAND + 1
    chunk = max(1, (1 << 22) // (band * n * (2 if real else 1)))
    omega = np.concatenate([
        _ml_refine(raw2[i:i + chunk], k2[i:i + chunk], weights, o2[i:i + chunk], nfft, real, ML_HALF_BAND)
        for i in range(0, o2.size, chunk)
    ]).reshape(shape)
    f = omega * sample_rate_hz / (2 * np.pi)
    if min_beat_hz > 0:  # the refinement stays inside the gate
        f = np.where(np.abs(f) < min_beat_hz, np.where(f < 0, -min_beat_hz, min_beat_hz), f)
    return f


def _is_boxcar(window) -> bool:
    name = window[0] if isinstance(window, tuple) else window
    return name in ("boxcar", "box", "ones", "rect", "rectangular")


def estimate_beat(x, sample_rate_hz: float, *, window="boxcar", interpolate: bool = True) -> float:
    """Beat frequency of one signal, Hz (signed for complex I/Q input).

    Parameters
    ----------
    x : (N,) float or complex
    sample_rate_hz : float
    window : str or tuple
        :func:`scipy.signal.get_window` name.
    interpolate : bool
        True: the least-squares refinement with the real-signal image modelled (``refine="ml"`` of
        :func:`estimate_beats`, which meets RMSE <= 1.2 sqrt(CRB_real) for 0-20 dB SNR); False: the FFT
        bin frequency.
    """
    x = np.asarray(x)
    if x.ndim != 1:
        raise ConfigError(f"x: must be 1-D, got shape {x.shape}; use estimate_beats for batches")
    return float(estimate_beats(x, sample_rate_hz, window=window, refine="ml" if interpolate else "none"))


@dataclass(frozen=True)
class SpectrumPeaks:
    """Peaks of one beat spectrum, strongest first.

    Attributes
    ----------
    frequency_hz : (P,) float, Hz (refined by a log-magnitude parabola on the zero-padded spectrum)
    power : (P,) float
        Peak power |X|^2 of the normalized spectrum (:func:`beat_spectrum`), linear.
    """

    frequency_hz: np.ndarray
    power: np.ndarray

    @property
    def power_db(self) -> np.ndarray:
        return 10 * np.log10(np.maximum(self.power, np.finfo(float).tiny))


def spectrum_peaks(
    x,
    sample_rate_hz: float,
    *,
    window=("chebwin", 50),
    zero_pad: int = 8,
    min_beat_hz: float = 0.0,
    max_beat_hz: float | None = None,
    threshold_db: float = 40.0,
    max_peaks: int | None = None,
) -> SpectrumPeaks:
    """Every local maximum of the spectrum within ``threshold_db`` of the strongest (multipath).

    Parameters
    ----------
    x : (N,) float or complex
    sample_rate_hz : float
    window, zero_pad, min_beat_hz, max_beat_hz
        As in :func:`estimate_beats`; a low-sidelobe window keeps weak paths above the sidelobes.
    threshold_db : float
        Peaks more than this below the strongest are dropped.
    max_peaks : int, optional
    """
    x = np.asarray(x)
    if x.ndim != 1:
        raise ConfigError(f"x: must be 1-D, got shape {x.shape}")
    freq, spec = beat_spectrum(x, sample_rate_hz, window=window, zero_pad=zero_pad)
    if np.iscomplexobj(x):
        order = np.argsort(freq)
        freq, spec = freq[order], spec[order]
    power = np.abs(spec) ** 2
    mask = _gate_mask(freq, min_beat_hz, max_beat_hz)
    gated = np.where(mask, power, 0.0)
    idx, _ = _sig.find_peaks(gated)
    if idx.size == 0:
        return SpectrumPeaks(np.empty(0), np.empty(0))
    idx = idx[gated[idx] >= gated[idx].max() * 10 ** (-threshold_db / 10)]
    tiny = np.finfo(float).tiny
    lm, l0, lp = (np.log(power[j] + tiny) for j in (idx - 1, idx, idx + 1))
    den = 2 * l0 - lm - lp
    delta = np.where(den > 0, (lp - lm) / (2 * np.where(den > 0, den, 1.0)), 0.0)
    df = freq[1] - freq[0]
    f = freq[idx] + np.clip(delta, -0.5, 0.5) * df
    p = np.exp(l0 - (lp - lm) ** 2 / (8 * np.where(den > 0, den, np.inf)))
    order = np.argsort(-p)
    if max_peaks is not None:
        order = order[:max_peaks]
    return SpectrumPeaks(f[order], p[order])


# --------------------------------------------------------------------------------------------------------
# Level crossing
# --------------------------------------------------------------------------------------------------------


def count_crossings(x, hysteresis: float) -> np.ndarray:
    """Number of output toggles of a comparator with hysteresis (Schmitt trigger), vectorized.

    The comparator output goes high when x > +h and low when x < -h and holds otherwise; a toggle is one
    level crossing. Samples before the first threshold excursion set no state.

    Parameters
    ----------
    x : (..., N) float
    hysteresis : float
        Half-width h of the hysteresis band, in the units of x (> 0).

    Returns
    -------
    (...,) int
    """
    x = np.asarray(x, dtype=float)
    event = np.where(x > hysteresis, 1, np.where(x < -hysteresis, -1, 0)).astype(np.int8)
    idx = np.where(event != 0, np.arange(x.shape[-1]), 0)
    idx = np.maximum.accumulate(idx, axis=-1)
    state = np.take_along_axis(event, idx, axis=-1)
    toggles = (state[..., 1:] != state[..., :-1]) & (state[..., :-1] != 0)
    return toggles.sum(axis=-1)


def level_crossing_beats(x, sample_rate_hz: float, hysteresis: float) -> np.ndarray:
    """Beat frequency from a level-crossing counter over the time window, vectorized.

    Real beat (no quadrature): f = n / (2 T_w), n the toggles of one comparator over the window
    T_w = N / f_s (two crossings per cycle). Quadrature beat (complex x = I + jQ): both channels have a
    comparator, f = (n_I + n_Q) / (4 T_w) (four crossings per cycle). Landing paper Sec. II, Figs. 6-7.

    Parameters
    ----------
    x : (..., N) float or complex
    sample_rate_hz : float
    hysteresis : float
        Comparator hysteresis h (thresholds at +/- h), in the units of x; state it relative to the signal
        amplitude or the noise standard deviation where it is used.

    Returns
    -------
    (...,) float, Hz (unsigned)
    """
    x = np.asarray(x)
    if x.ndim < 1 or x.shape[-1] < 2:
        raise ConfigError(f"x: need at least 2 samples along the last axis, got shape {x.shape}")
    if not (np.isfinite(hysteresis) and hysteresis >= 0):
        raise ConfigError(f"hysteresis: must be finite and >= 0, got {hysteresis!r}")
    t_window = x.shape[-1] / sample_rate_hz
    if np.iscomplexobj(x):
        n = count_crossings(x.real, hysteresis) + count_crossings(x.imag, hysteresis)
        return n / (4.0 * t_window)
    return count_crossings(x, hysteresis) / (2.0 * t_window)


# --------------------------------------------------------------------------------------------------------
# Range and velocity from ramps
# --------------------------------------------------------------------------------------------------------


def triangle_range_velocity(up_beat_hz, down_beat_hz, params: FMCWParams):
    """Range and radial velocity from a triangle's up- and down-ramp beats (the signs of docs/conventions.md).

    f_b1 = f_b - f_d (up), f_b2 = f_b + f_d (down), so f_b = (f_b1 + f_b2)/2 and f_d = (f_b2 - f_b1)/2
    (Mars paper eqs. 4-5; its eq. 6 prints the opposite sign). R from f_b with the installation delay
    removed; v_r = f_d c / (2 f_c), > 0 closing.

    Parameters
    ----------
    up_beat_hz, down_beat_hz : float or array, Hz
        Beats as measured (real sampling: magnitudes, valid while f_b > |f_d|).
    params : FMCWParams
        A triangle.

    Returns
    -------
    range_m : float or array, m
    radial_velocity_m_s : float or array, m/s
    """
    if params.shape != "triangle":
        raise ConfigError(f"shape: triangle_range_velocity needs a triangle sweep, got {params.shape!r}")
    f1 = np.asarray(up_beat_hz, dtype=float)
    f2 = np.asarray(down_beat_hz, dtype=float)
    fb = 0.5 * (f1 + f2)
    fd = 0.5 * (f2 - f1)
    return params.range_from_beat_m(fb), fd * SPEED_OF_LIGHT_M_S / (2.0 * params.carrier_hz)


def sawtooth_range_m(beat_hz, params: FMCWParams):
    """Range from a sawtooth (up-ramp) beat, m: the range-Doppler coupled estimate.

    The up-ramp beat is f_b - f_d, so R_hat = R + :func:`sawtooth_range_bias_m` (v_r). Works for any
    shape's up ramp (a triangle's up ramp alone has the same coupling).
    """
    return params.range_from_beat_m(np.asarray(beat_hz, dtype=float))


def sawtooth_range_bias_m(radial_velocity_m_s, params: FMCWParams):
    """Range error of an up-ramp-only estimate, m: -f_d / (2S/c) = -v_r f_c / S (closing reads short)."""
    v = np.asarray(radial_velocity_m_s, dtype=float)
    return -v * params.carrier_hz / params.slope_hz_per_s


def boresight_tilt_rad(roll_rad, pitch_rad):
    """Angle between a body-+z (nadir) antenna's boresight and the local vertical, rad.

    cos(theta) = cos(roll) cos(pitch) (the body z axis in a level frame after yaw-pitch-roll).
    """
    return np.arccos(np.clip(np.cos(roll_rad) * np.cos(pitch_rad), -1.0, 1.0))


def vertical_range_m(slant_range_m, tilt_rad):
    """Altitude from a range measured along a tilted boresight: R = R' cos(theta) (Mars paper Sec. IV-E,
    R' = R sec(theta)), m.

    Valid only when nadir is outside the beam: then the range measured is the slant range along the
    boresight. When the beam still covers nadir the nearest return comes from directly below, the range
    measured is already the altitude, and this correction would make it too short.

    Parameters
    ----------
    slant_range_m : float or array, m
    tilt_rad : float or array, rad
        Boresight angle from the vertical (:func:`boresight_tilt_rad`).
    """
    tilt = np.asarray(tilt_rad, dtype=float)
    if np.any(np.abs(tilt) >= np.pi / 2):
        raise ConfigError("tilt_rad: the boresight must point below the horizon (|tilt| < pi/2)")
    return np.asarray(slant_range_m, dtype=float) * np.cos(tilt)


# --------------------------------------------------------------------------------------------------------
# Probability of a false beat estimate (closed form)
# --------------------------------------------------------------------------------------------------------


def false_beat_probability(
    snr,
    n_samples: int,
    beat_hz: float,
    sample_rate_hz: float,
    *,
    n_phases: int = 4,
    n_grid: int = 1500,
) -> np.ndarray:
    """Probability that the FFT peak of a real tone in white Gaussian noise lies more than one bin from
    the tone (boxcar window, no zero padding): the outlier probability of Mars paper Fig. 9.

    Derivation. x_n = A cos(2 pi f0 n / f_s + phi) + w_n, w_n ~ N(0, sigma^2), SNR = A^2/(2 sigma^2). The
    rfft bins X_k = s_k(phi) + W_k are independent (the boxcar DFT of white noise is white): W_k is
    circular complex Gaussian with E|W_k|^2 = N sigma^2 for 0 < k < N/2, real with variance N sigma^2 at
    DC and Nyquist. s_k(phi) is the tone's DFT: the scalloped main lobe at the two bins around f0, the
    boxcar's sidelobe leakage into every other bin, and the negative-frequency image. So |X_k|^2 / (N
    sigma^2 / 2) is non-central chi-square with 2 degrees of freedom (1 at DC and Nyquist) and
    non-centrality |s_k|^2 / (N sigma^2 / 2): Rician magnitudes in the signal bins, nearly Rayleigh in
    the rest. With C the bins within one bin of f0 (they do not count as false) and F_k the CDFs,

        P_correct(phi) = int dF_C(m) prod_{k not in C} F_k(m),   F_C = prod_{k in C} F_k,

    the probability that the largest bin of C exceeds every other bin; integrated numerically over the
    signal-bin power m, averaged over the phase phi (uniform), P_false = 1 - P_correct.

    Parameters
    ----------
    snr : float or (S,) array, linear per-sample SNR
    n_samples : int
    beat_hz, sample_rate_hz : float
    n_phases : int
        Phase quadrature points (the phase matters only through the image and DC leakage).
    n_grid : int
        Points of the integration grid over the bin power.

    Returns
    -------
    p_false : float or (S,) array
    """
    snr_arr = np.atleast_1d(np.asarray(snr, dtype=float))
    n = int(n_samples)
    k0 = beat_hz * n / sample_rate_hz
    t = np.arange(n)
    bins = np.arange(n // 2 + 1)
    in_c = np.abs(bins - k0) <= 1.0
    real_bin = (bins == 0) | ((n % 2 == 0) & (bins == n // 2))
    dof = np.where(real_bin, 1.0, 2.0)
    # noise scale per bin: complex bins have E|W|^2 = N (sigma = 1) -> N/2 per real dimension
    scale = np.where(real_bin, float(n), n / 2.0)
    phases = (np.arange(n_phases) + 0.5) * 2 * np.pi / n_phases
    unit = np.fft.rfft(np.cos(2 * np.pi * k0 * t[None, :] / n + phases[:, None]), axis=-1)  # A = 1
    out = np.empty(snr_arr.shape)
    for i, s in enumerate(snr_arr):  # a handful of SNR points; the bins and the grid are vectorized
        lam = 2.0 * s * np.abs(unit) ** 2 / scale  # (phases, bins) non-centralities, A^2 = 2 SNR
        # grid over the bin power (units of N/2, sigma = 1) where the largest C bin has its mass
        lam_c = lam[:, in_c].max()
        coarse = np.linspace(0.0, lam_c + 60 + 20 * np.sqrt(1 + lam_c), 4000)
        f_coarse = np.prod(_special.chndtr(coarse[:, None], 2.0, lam[:, in_c].min(axis=0)[None, :]), axis=1)
        lo = coarse[max(np.searchsorted(f_coarse, 1e-13) - 1, 0)]
        f_coarse = np.prod(_special.chndtr(coarse[:, None], 2.0, lam[:, in_c].max(axis=0)[None, :]), axis=1)
        hi = coarse[min(np.searchsorted(f_coarse, 1 - 1e-13) + 1, coarse.size - 1)]
        m = np.linspace(lo, hi, n_grid)
        y = m[:, None] * (n / 2.0) / scale[None, :]
        weak = lam.max(axis=0) < 1e-9  # noise-only bins: central chi-square, closed form
        log_weak = np.sum(np.where(real_bin[weak][None, :],
                                   np.log(np.maximum(_special.erf(np.sqrt(y[:, weak] / 2)), 1e-300)),
                                   np.log1p(-np.exp(-y[:, weak] / 2) + 0.0)), axis=1) if weak.any() else 0.0
        strong_rest = (~in_c) & (~weak)
        p_correct = 0.0
        for j in range(n_phases):
            f_c = np.prod(_special.chndtr(y[:, in_c], dof[in_c], lam[j, in_c]), axis=1)
            cdf = np.clip(_special.chndtr(y[:, strong_rest], dof[strong_rest], lam[j, strong_rest]), 1e-300, 1.0)
            rest = np.exp(np.sum(np.log(cdf), axis=1) + log_weak)
            p_correct += np.sum(np.diff(f_c) * 0.5 * (rest[1:] + rest[:-1])) + f_c[0] * rest[0]
        out[i] = 1.0 - p_correct / n_phases
    out = np.clip(out, 0.0, 1.0)
    return out if np.ndim(snr) else float(out[0])


def is_false_estimate(beat_hat_hz, beat_hz: float, sample_rate_hz: float, n_samples: int):
    """(...,) bool: the estimate lies more than one FFT bin (f_s/N) from the true beat."""
    return np.abs(np.asarray(beat_hat_hz) - beat_hz) > sample_rate_hz / n_samples * (1 + 1e-9)
