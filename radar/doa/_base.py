"""Shared base of the DOA estimators: input checks, the covariance pipeline, grids, peak search and
off-grid refinement.

Every estimator takes ``snapshots`` (..., M, N) complex and an array from :mod:`radar.array`; the leading
axes are a batch (Monte Carlo trials) carried through covariance, ``eigh`` and refinement without loops.
"""

from __future__ import annotations

import numpy as np

from radar.array import ULA, URA, ArrayGeometry
from radar.doa.covariance import (
    as_snapshots,
    forward_backward,
    sample_covariance,
    smoothing_indices_ula,
    smoothing_indices_ura,
    spatial_smoothing,
)
from radar.errors import ConfigError


def check_n_sources(n_sources, n_elements: int) -> int:
    if not (isinstance(n_sources, int | np.integer) and 1 <= n_sources < n_elements):
        raise ConfigError(f"n_sources: must be an integer from 1 to {n_elements - 1}, got {n_sources!r}")
    return int(n_sources)


def check_array(array, n_elements: int) -> ArrayGeometry:
    if not isinstance(array, ArrayGeometry):
        raise ConfigError(f"array: must be a radar.array geometry, got {type(array).__name__}")
    if array.n_elements != n_elements:
        raise ConfigError(f"array: has {array.n_elements} elements but snapshots have {n_elements} rows")
    return array


def prepared_covariance(snapshots, array, smoothing=None, fb: bool = False):
    """Covariance after optional spatial smoothing and forward-backward averaging.

    Parameters
    ----------
    snapshots : (..., M, N) complex
    array : ULA, URA or ArrayGeometry
    smoothing : int or (int, int), optional
        Subarray size (ULA) or (lx, ly) (URA); the estimators then work on that subarray.
    fb : bool

    Returns
    -------
    covariance : (..., L, L) complex
    array : the (sub)array the covariance belongs to
    """
    x = as_snapshots(snapshots)
    check_array(array, x.shape[-2])
    r = sample_covariance(x)
    if smoothing is None:
        return (forward_backward(r) if fb else r), array
    if isinstance(array, ULA):
        idx = smoothing_indices_ula(array.n_elements, int(smoothing))
        sub = ULA(int(smoothing), array.spacing_wavelengths, array.carrier_hz, axis=array.axis,
                  element_pattern=array.element_pattern, allow_grating_lobes=True)
    elif isinstance(array, URA):
        lx, ly = np.broadcast_to(np.asarray(smoothing, dtype=int), (2,))
        idx = smoothing_indices_ura(array.nx, array.ny, int(lx), int(ly))
        sub = URA(int(lx), int(ly), array.spacing_wavelengths, array.carrier_hz,
                  element_pattern=array.element_pattern, allow_grating_lobes=True)
    else:
        raise ConfigError("smoothing: needs a ULA or a URA (translation-invariant subarrays)")
    return spatial_smoothing(r, idx, fb=fb), sub


def inverse(a: np.ndarray) -> np.ndarray:
    """The inverse of (..., K, K) matrices; the pseudo-inverse when one is singular (a silent or noise-free
    covariance, whose subspaces are degenerate), so an estimate stays finite instead of raising."""
    try:
        return np.linalg.inv(a)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(a)


def noise_subspace(covariance, n_sources: int) -> np.ndarray:
    """Eigenvectors of the M - K smallest eigenvalues (``eigh``, ascending): (..., M, M-K) complex."""
    _, vecs = np.linalg.eigh(covariance)
    return vecs[..., : covariance.shape[-1] - n_sources]


def signal_subspace(covariance, n_sources: int) -> np.ndarray:
    """Eigenvectors of the K largest eigenvalues: (..., M, K) complex."""
    _, vecs = np.linalg.eigh(covariance)
    return vecs[..., covariance.shape[-1] - n_sources:]


def theta_grid(step_rad: float, limit_rad: float = np.pi / 2) -> np.ndarray:
    """Uniform grid of theta in [-limit, limit] with the given step (end points included)."""
    if not (step_rad > 0):
        raise ConfigError(f"grid_step_rad: must be positive, got {step_rad!r}")
    n = int(np.ceil(2 * limit_rad / step_rad)) + 1
    return np.linspace(-limit_rad, limit_rad, n)


def top_peaks_1d(spectrum, n_peaks: int) -> np.ndarray:
    """Indices of the ``n_peaks`` largest local maxima along the last axis (end points count as maxima
    when larger than their one neighbour): (..., G) -> (..., n_peaks) int. Missing peaks are filled with
    the largest remaining values."""
    s = np.asarray(spectrum, dtype=float)
    left = np.concatenate([np.full((*s.shape[:-1], 1), -np.inf), s[..., :-1]], axis=-1)
    right = np.concatenate([s[..., 1:], np.full((*s.shape[:-1], 1), -np.inf)], axis=-1)
    is_peak = (s >= left) & (s > right)
    span = np.ptp(s, axis=-1, keepdims=True) + 1.0
    score = np.where(is_peak, s, s - span)
    order = np.argsort(-score, axis=-1)
    return order[..., :n_peaks]


def top_peaks_2d(spectrum, n_peaks: int) -> np.ndarray:
    """Flat indices of the ``n_peaks`` largest 8-neighbour local maxima of (..., G1, G2) maps (NaN
    outside the domain): -> (..., n_peaks) int."""
    s = np.asarray(spectrum, dtype=float)
    s = np.where(np.isfinite(s), s, -np.inf)
    pad = np.pad(s, [(0, 0)] * (s.ndim - 2) + [(1, 1), (1, 1)], constant_values=-np.inf)
    g1, g2 = s.shape[-2:]
    is_peak = np.isfinite(s)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di == 0 and dj == 0:
                continue
            nb = pad[..., 1 + di:1 + di + g1, 1 + dj:1 + dj + g2]
            is_peak &= (s > nb) if (di, dj) > (0, 0) else (s >= nb)
    score = np.where(is_peak, s, -np.inf).reshape((*s.shape[:-2], g1 * g2))
    return np.argsort(-score, axis=-1)[..., :n_peaks]
