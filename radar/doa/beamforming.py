"""Bartlett (conventional) and MVDR (Capon 1969) beamformers.

Both use the steering vector normalized to |a| = 1: P_Bartlett(d) = a^H R a (the output power of a
phase-only beam of unit white-noise gain) and P_MVDR(d) = 1 / (a^H R^-1 a) (the distortionless
minimum-variance beam's output power).
"""

from __future__ import annotations

import numpy as np

from radar.array import ULA
from radar.doa._base import check_n_sources, inverse, prepared_covariance, theta_grid, top_peaks_1d
from radar.errors import ConfigError


def _unit_steering(array, directions):
    a = array.steering(np.asarray(directions, dtype=float), include_pattern=False)
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def bartlett_spectrum(snapshots, array, directions, smoothing=None, fb: bool = False) -> np.ndarray:
    """a^H R a for unit-norm a at ``directions`` (G, 3): (..., G) float, W (snapshot power units)."""
    r, sub = prepared_covariance(snapshots, array, smoothing, fb)
    a = _unit_steering(sub, directions)
    return np.real(np.einsum("gm,...mn,gn->...g", a.conj(), r, a))


def mvdr_spectrum(snapshots, array, directions, smoothing=None, fb: bool = False,
                  diagonal_loading: float = 0.0) -> np.ndarray:
    """1 / (a^H (R + eps tr(R)/M I)^-1 a) for unit-norm a: (..., G) float."""
    r, sub = prepared_covariance(snapshots, array, smoothing, fb)
    m = r.shape[-1]
    if diagonal_loading:
        load = diagonal_loading * np.real(np.trace(r, axis1=-2, axis2=-1))[..., None, None] / m
        r = r + load * np.eye(m)
    ri = inverse(r)  # a singular R (silence, no noise): the pseudo-inverse
    a = _unit_steering(sub, directions)
    q = np.real(np.einsum("gm,...mn,gn->...g", a.conj(), ri, a))
    return 1.0 / np.where(q == 0.0, np.finfo(float).tiny, q)  # a^H R^+ a = 0: the largest power, not inf


def _theta_estimator(spectrum_fn, snapshots, array, n_sources, grid_step_rad, **kw):
    if not isinstance(array, ULA):
        raise ConfigError("array: the 1-D beamformer estimators need a radar.array.ULA")
    k = check_n_sources(n_sources, array.n_elements)
    grid = theta_grid(grid_step_rad)
    p = spectrum_fn(snapshots, array, array.direction_from_theta(grid), **kw)
    idx = top_peaks_1d(p, k)
    # parabolic interpolation of the peak on the dB spectrum
    lp = np.log(np.maximum(p, 1e-300))
    i = np.clip(idx, 1, grid.size - 2)
    y0 = np.take_along_axis(lp, i - 1, -1)
    y1 = np.take_along_axis(lp, i, -1)
    y2 = np.take_along_axis(lp, i + 1, -1)
    den = y0 - 2 * y1 + y2
    off = np.where(den < 0, 0.5 * (y0 - y2) / np.where(den < 0, den, -1.0), 0.0)
    return np.sort(grid[i] + np.clip(off, -0.5, 0.5) * (grid[1] - grid[0]), axis=-1)


def bartlett(snapshots, array: ULA, n_sources: int, grid_step_rad: float = np.radians(0.25), **kw):
    """Bartlett DOA estimates (peaks of :func:`bartlett_spectrum`, parabolic interpolation): (..., K) theta."""
    return _theta_estimator(bartlett_spectrum, snapshots, array, n_sources, grid_step_rad, **kw)


def mvdr(snapshots, array: ULA, n_sources: int, grid_step_rad: float = np.radians(0.25), **kw):
    """MVDR DOA estimates (peaks of :func:`mvdr_spectrum`, parabolic interpolation): (..., K) theta."""
    return _theta_estimator(mvdr_spectrum, snapshots, array, n_sources, grid_step_rad, **kw)
