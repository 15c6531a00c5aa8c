"""The level-crossing detector: a comparator with hysteresis (a Schmitt trigger) feeding a counter over the
time window (landing paper Sec. II and Figs. 6-7, after Vidmar's altimeter)."""

from __future__ import annotations

import numpy as np

from radar.errors import ConfigError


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
