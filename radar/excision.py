"""FM-CW burst excision: the chirp-crossing bursts of another FM-CW radar found in the IF samples and blanked,
or interpolated across, before the range FFT.

Another radar whose sweep crosses ours (a different slope, or the same slope from another start) beats
against our transmitted sweep at a frequency that runs through the IF band at the difference of the slopes:
it is in the band, below the anti-alias filter's edge, only for the time it takes to cross it, a burst of a
few microseconds to a fraction of the ramp that the IF filter shapes. After the range FFT a burst short in
time spreads over every range bin and lifts the noise floor of its ramp; in the time domain it is a short
run of samples whose envelope stands far above the ramp's, which is made of the ground's beat tones and the
noise.

:func:`burst_mask` finds them per ramp and element: the envelope |x| of each sample (for real samples
sqrt(2) times their RMS over ``REAL_ENVELOPE_SAMPLES`` samples, a tone's amplitude: the analytic signal's
envelope would spread a strong burst over hundreds of samples through the Hilbert transform's 1 / t kernel)
against a robust level, the median of the
ramp's envelope (a burst of up to half the ramp does not move it), and a sample is a burst's when its
envelope exceeds that median by ``threshold_db`` (in power, 20 log10 of the amplitude ratio). The mask is
widened by ``guard`` samples on either side: a burst's skirts, shaped by the IF filter, lie below the
threshold but far above the noise. The threshold against Gaussian noise alone: the Rayleigh envelope
exceeds its median m = sigma sqrt(2 ln 2) by a factor g with probability 2^(-g^2), so 12 dB (g = 3.98) marks
one sample in 60 000 and 10 dB one in 1 000 (a real IF's RMS over five samples, a chi-square of five degrees
of freedom, exceeds its median so far more rarely still); a ground return well above the noise makes the envelope of a
single tone nearly constant, and a ramp of several strong tones beats between them (K equal tones peak at
K times one tone's amplitude, against a median of about sqrt(K) times it: 12 dB admits some sixteen).

:func:`excise_bursts` then, on a copy:

- "blank": sets the marked samples to zero. The range FFT of the ramp loses the energy of the blanked time
  and its window gets a hole, whose sidelobes are those of the gap's rectangle under the window.
- "interpolate": fills the marked samples with the most likely continuation of the ramp's beats across the
  gap (:func:`interpolate_masked`): the samples a stationary Gaussian signal of the ramp's power spectrum
  (:func:`ramp_spectra`: the periodogram of the gapped ramps, averaged over the elements) takes given the
  unmarked ones; a ramp marked over more than a quarter of its samples (or 256) is left blank there.
  Blanking instead convolves the range spectrum with the gap's: a gap of G of the ramp's N
  samples lays a copy of each strong return, about G / N of it in amplitude (more where the window is
  high), over N / G FFT bins on either side, and a leading-edge detector with tens of dB of SNR fires on that
  skirt before the ground (tests/radar/test_excision.py: the array altimeter reads the ground 8 m short at
  50-70 m).
  A straight line across the gap is worse for a beat of a few samples a cycle (the gap then holds the beat's
  negative, broadband), and a fill limited to the design range's whole beat band recovers little (a gap of
  30 samples there holds a dozen degrees of freedom the band does not fix: measured, 88 % of the gap's
  energy in error, against 1.8 % for the spectrum-weighted fill, whose floor is the noise's 0.9 %).

Shapes: (..., N) along the last axis, a frame's IF (elements, ramps, samples) in the pipeline; real or
complex. Vectorized over every ramp and element at once.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import uniform_filter1d

from radar.errors import ConfigError

#: Samples of a real IF over which its envelope is taken (the RMS, times sqrt(2)): :func:`burst_mask`.
REAL_ENVELOPE_SAMPLES = 5

#: The excision modes of :func:`excise_bursts` ("off" leaves the samples as they are).
EXCISION_MODES = ("off", "blank", "interpolate")


def default_guard(n_samples: int) -> int:
    """Samples added to each side of a detected burst by default: 1 % of the ramp, at least two."""
    return max(2, int(np.ceil(0.01 * n_samples)))


def burst_mask(x, threshold_db: float = 12.0, guard: int | None = None) -> np.ndarray:
    """(..., N) bool: the samples of chirp-crossing bursts (see the module).

    Parameters
    ----------
    x : (..., N) float or complex, IF samples along the last axis (one ramp per row)
    threshold_db : float, dB: the envelope's power above the ramp's median envelope power
    guard : int, optional: samples marked on either side of a detected one (default :func:`default_guard`)
    """
    x = np.asarray(x)
    if x.ndim < 1 or x.shape[-1] < 2:
        raise ConfigError(f"if_samples: shape {x.shape}, expected (..., samples) with at least 2 samples")
    if not threshold_db > 0:
        raise ConfigError(f"threshold_db: must be > 0, got {threshold_db!r}")
    n = x.shape[-1]
    g = default_guard(n) if guard is None else int(guard)
    if g < 0:
        raise ConfigError(f"guard: must be >= 0, got {guard!r}")
    if np.iscomplexobj(x):
        env = np.abs(x)
    else:  # a real IF: sqrt(2) times the RMS over a few samples (a tone's amplitude, and a burst's)
        env = np.sqrt(2.0 * np.maximum(uniform_filter1d(x * x, REAL_ENVELOPE_SAMPLES, axis=-1, mode="nearest"), 0.0))
    level = np.median(env, axis=-1, keepdims=True) * 10 ** (threshold_db / 20)
    hit = env > level
    if g == 0 or not hit.any():
        return hit
    # widen by g on either side: a sample is marked when a hit lies within g of it (a running count of hits)
    c = np.cumsum(hit, axis=-1, dtype=np.int64)
    c = np.concatenate([np.zeros(c.shape[:-1] + (1,), np.int64), c], axis=-1)  # c[i] = hits before sample i
    idx = np.arange(n)
    hi = np.minimum(idx + g + 1, n)
    lo = np.maximum(idx - g, 0)
    return (c[..., hi] - c[..., lo]) > 0


def ramp_spectra(x, mask, smooth_bins: int = 9) -> np.ndarray:
    """(..., N) float: the power spectrum each ramp's samples are taken to have, for :func:`interpolate_masked`:
    the periodogram of the ramp with its gaps zeroed, averaged over the first axis (the elements, which see
    the same ground), smoothed over ``smooth_bins`` FFT bins and raised to at least the spectrum's tenth
    percentile (the noise floor, so that no frequency is taken as certain to be empty)."""
    x0 = np.where(mask, 0.0, x)
    n = x.shape[-1]
    frac = np.maximum(1.0 - mask.mean(axis=-1, keepdims=True), 1.0 / n)
    s = np.mean(np.abs(np.fft.fft(x0, axis=-1)) ** 2 / frac, axis=0, keepdims=True)
    s = uniform_filter1d(s, size=max(1, int(smooth_bins)), axis=-1, mode="wrap")  # the FFT's bins are circular
    floor = np.quantile(s, 0.1, axis=-1, keepdims=True)
    return np.broadcast_to(np.maximum(s, np.maximum(floor, np.finfo(float).tiny)), x.shape)


def interpolate_masked(x, mask, spectrum=None) -> np.ndarray:
    """``x`` (..., N) with the samples where ``mask`` is True filled in (see the module): the most likely
    samples of a stationary signal of power spectrum ``spectrum`` ((..., N) over the FFT bins, broadcast
    against ``x``; default :func:`ramp_spectra`) given the unmarked ones.

    For a Gaussian signal of spectrum S the log-likelihood of a ramp y is -y^H C y, C = F^H diag(1 / S) F the
    circulant of c = ifft(1 / S) (the inverse of its covariance), so the G gap samples solve
    C_gg y_g = -(C x_0)_g, x_0 the ramp with its gaps zeroed: a G x G system per ramp. A beat's frequencies
    carry the weight of their power, the empty band the noise's: the gap is filled with the ground's beats
    continued across it (the autoregressive interpolation of audio restoration, with the spectrum taken from
    the frame)."""
    x = np.asarray(x)
    mask = np.asarray(mask, dtype=bool)
    rows = np.flatnonzero(mask.reshape(-1, x.shape[-1]).any(axis=-1))
    if rows.size == 0:
        return x.copy()
    if spectrum is None:
        spectrum = ramp_spectra(x, mask)
    n = x.shape[-1]
    flat_x = x.reshape(-1, n)
    m = mask.reshape(-1, n)[rows]
    inv = 1.0 / np.broadcast_to(np.asarray(spectrum, dtype=float), x.shape).reshape(-1, n)[rows]
    inv = inv / inv.max(axis=-1, keepdims=True)
    x0 = np.where(m, 0.0, flat_x[rows])
    rhs_full = -np.fft.ifft(inv * np.fft.fft(x0, axis=-1), axis=-1)  # -(C x_0), (P, N)
    c = np.fft.ifft(inv, axis=-1)  # (P, N): C[i, j] = c[(i - j) mod N]
    filled = x0.astype(complex)
    g_count = m.sum(axis=-1)
    fill = g_count <= max_fill(n)  # a longer gap is left blank (its system would be large and ill-posed)
    todo = np.flatnonzero(fill)
    todo = todo[np.argsort(g_count[todo], kind="stable")]  # chunks of similar gap counts: little padding
    for start in range(0, todo.size, _CHUNK_ROWS):
        sel = todo[start:start + _CHUNK_ROWS]
        filled[sel] = _fill_rows(x0[sel], m[sel], c[sel], rhs_full[sel])
    out = flat_x.copy() if np.iscomplexobj(x) else flat_x.astype(float, copy=True)
    out[rows] = filled if np.iscomplexobj(x) else filled.real
    return out.reshape(x.shape).astype(x.dtype, copy=False)


#: Gapped ramps solved together (bounds the (rows, G, G) work array).
_CHUNK_ROWS = 16


def max_fill(n_samples: int) -> int:
    """The most samples of one ramp :func:`interpolate_masked` fills (a quarter of the ramp, at most 256);
    a ramp with more marked samples is left blank there."""
    return min(256, n_samples // 4)


def _fill_rows(x0, m, c, rhs_full):
    """The gap samples of rows x0 (P, N) (gaps zeroed, ``m`` their mask) from C_gg y_g = rhs_g, C[i, j] =
    c[(i - j) mod N] per row; returns the rows with their gaps filled."""
    n = x0.shape[-1]
    g_count = m.sum(axis=-1)
    g_max = int(g_count.max())
    filled = x0.astype(complex)
    if g_max == 0:
        return filled
    # each row's gap indices, padded (a padded unknown gets an identity row and a zero right-hand side)
    order = np.argsort(~m, axis=-1, kind="stable")[:, :g_max]  # the masked indices first, in order
    valid = np.arange(g_max)[None, :] < g_count[:, None]
    gi = np.where(valid, order, 0)
    rows = x0.shape[0]
    diff = (gi[:, :, None] - gi[:, None, :]) % n
    a = np.take_along_axis(c, diff.reshape(rows, -1), axis=-1).reshape(rows, g_max, g_max)
    both = valid[:, :, None] & valid[:, None, :]
    eye = np.eye(g_max, dtype=bool)[None]
    a = np.where(both, a, np.where(eye, 1.0, 0.0))
    rhs = np.where(valid, np.take_along_axis(rhs_full, gi, axis=-1), 0.0)
    y = np.linalg.solve(a, rhs[..., None])[..., 0]
    r_idx = np.broadcast_to(np.arange(rows)[:, None], gi.shape)
    filled[r_idx[valid], gi[valid]] = y[valid]
    return filled


def excise_bursts(x, mode: str, threshold_db: float = 12.0, guard: int | None = None):
    """The IF ``x`` (elements, ramps, N) (or any (..., N) whose first axis sees one ground) with its
    chirp-crossing bursts excised (see the module): ``mode`` "blank" or "interpolate" ("off": ``x`` itself).
    Returns (samples, mask), the samples a new array and the mask (..., N) bool of the excised ones (None when
    off)."""
    if mode not in EXCISION_MODES:
        raise ConfigError(f"burst_excision: must be one of {EXCISION_MODES}, got {mode!r}")
    if mode == "off":
        return x, None
    mask = burst_mask(x, threshold_db, guard)
    x = np.asarray(x)
    if mode == "blank":
        return np.where(mask, np.zeros((), x.dtype), x), mask
    return interpolate_masked(x, mask), mask


__all__ = ["EXCISION_MODES", "burst_mask", "default_guard", "excise_bursts", "interpolate_masked"]
