"""The FFT beat detector: the strongest peak of each spectrum above the minimum-range gate, refined below a
bin (:func:`estimate_beats`, :func:`estimate_beat`), and every peak of one spectrum for multipath
(:func:`spectrum_peaks`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal as _sig

from radar.detection.refine import _ml_refine, _three_bin_delta
from radar.detection.spectrum import _check_signal, _gate_mask, beat_spectrum, window_samples
from radar.errors import ConfigError

REFINEMENTS = ("none", "three_bin", "ml")

#: Bins each side of the peak (unpadded) that the least-squares refinement fits.
ML_HALF_BAND = 5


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
        Sub-bin refinement (:mod:`radar.detection`). ``"ml"`` uses the window as least-squares weights (the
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
    if not real:  # a complex beat is periodic in f_s: the refinement may step past -f_s/2, back into range
        f = np.where((f < -sample_rate_hz / 2) | (f >= sample_rate_hz / 2),
                     (f + sample_rate_hz / 2) % sample_rate_hz - sample_rate_hz / 2, f)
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
