"""Sample covariance (landing paper eq. 18), forward-backward averaging and spatial smoothing.

Multipath returns of one transmitter are coherent: their source covariance has rank one and MUSIC or
ESPRIT on the plain sample covariance fail. Spatial smoothing (Shan, Wax and Kailath 1985) averages the
covariances of shifted subarrays and restores the rank; forward-backward averaging (for a centro-symmetric
array) doubles the number of subarrays.
"""

from __future__ import annotations

import numpy as np

from radar.errors import ConfigError


def as_snapshots(snapshots) -> np.ndarray:
    """Validate ``snapshots`` (..., M, N) and return it as complex128."""
    x = np.asarray(snapshots)
    if x.ndim < 2:
        raise ConfigError(f"snapshots: shape {x.shape}, expected (..., n_elements, n_snapshots)")
    if x.shape[-1] < 1:
        raise ConfigError("snapshots: needs at least one snapshot")
    if not np.all(np.isfinite(x)):
        raise ConfigError("snapshots: must be finite")
    return x.astype(np.complex128, copy=False)


def sample_covariance(snapshots) -> np.ndarray:
    """R = X X^H / N (eq. 18).

    Parameters
    ----------
    snapshots : (..., M, N) complex

    Returns
    -------
    (..., M, M) complex, Hermitian.
    """
    x = as_snapshots(snapshots)
    return x @ np.swapaxes(x.conj(), -1, -2) / x.shape[-1]


def forward_backward(covariance) -> np.ndarray:
    """(R + J R* J) / 2, J the exchange matrix; (..., M, M) -> (..., M, M).

    Valid for a centro-symmetric array (ULA, URA about its centre), whose steering vectors satisfy
    J a* = a about the phase centre.
    """
    r = np.asarray(covariance, dtype=complex)
    return 0.5 * (r + r[..., ::-1, ::-1].conj())


def smoothing_indices_ula(n_elements: int, subarray_size: int) -> np.ndarray:
    """Element indices of the n_elements - L + 1 overlapping ULA subarrays of size L: (S, L) int."""
    if not (isinstance(subarray_size, int | np.integer) and 2 <= subarray_size <= n_elements):
        raise ConfigError(f"subarray_size: must be an integer from 2 to {n_elements}, got {subarray_size!r}")
    s = n_elements - subarray_size + 1
    return np.arange(s)[:, None] + np.arange(subarray_size)[None, :]


def smoothing_indices_ura(nx: int, ny: int, lx: int, ly: int) -> np.ndarray:
    """Indices (element ``ix * ny + iy``) of the (nx-lx+1)(ny-ly+1) URA subarrays of lx x ly: (S, lx*ly)."""
    if not (1 <= lx <= nx and 1 <= ly <= ny):
        raise ConfigError(f"subarray_size: ({lx}, {ly}) must fit in ({nx}, {ny})")
    idx = np.arange(nx * ny).reshape(nx, ny)
    subs = [idx[i:i + lx, j:j + ly].ravel() for i in range(nx - lx + 1) for j in range(ny - ly + 1)]
    return np.array(subs)


def spatial_smoothing(covariance, subarrays, fb: bool = False) -> np.ndarray:
    """Average of the subarray covariances R[idx, idx] over the rows of ``subarrays``.

    Parameters
    ----------
    covariance : (..., M, M) complex
    subarrays : (S, L) int
        Element indices of each subarray, all translates of one another.
    fb : bool
        Forward-backward average the result too.

    Returns
    -------
    (..., L, L) complex
    """
    r = np.asarray(covariance, dtype=complex)
    idx = np.asarray(subarrays)
    sub = r[..., idx[:, :, None], idx[:, None, :]]  # (..., S, L, L)
    out = sub.mean(axis=-3)
    return forward_backward(out) if fb else out
