"""The beat spectrum: windows by :func:`scipy.signal.get_window` name, the windowed and zero-padded FFT of
the beat samples (one-sided for real samples, two-sided for I/Q), and the beat gate."""

from __future__ import annotations

import numpy as np
from scipy import signal as _sig

from radar.errors import ConfigError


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
