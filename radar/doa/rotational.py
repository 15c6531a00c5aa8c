"""ESPRIT (Roy and Kailath 1989; landing paper eqs. 22-24), total least squares, for a ULA and for a URA.

With the steering a_m = exp(-j mu (m - c)) of :mod:`radar.array`, the last M-1 rows of A equal the first
M-1 rows times Phi = diag(exp(-j mu_k)) (eq. 22); the signal subspace E_s = A T (eq. 23) inherits it,
J1 E_s Psi = J2 E_s (eq. 24), Psi = T^-1 Phi T. TLS: from the eigenvectors E of [J1 E_s, J2 E_s]^H
[J1 E_s, J2 E_s] (descending), Psi = -E_12 E_22^-1 (Golub and Van Loan; Roy and Kailath 1989, Sec. IV).
"""

from __future__ import annotations

import numpy as np

from radar.array import ULA, URA, azel_from_direction
from radar.doa._base import check_n_sources, inverse, prepared_covariance, signal_subspace
from radar.errors import ConfigError


def tls_rotation(e1: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """TLS solution Psi of e1 Psi ~ e2, e1 and e2 (..., L, K): (..., K, K) complex."""
    k = e1.shape[-1]
    c = np.concatenate([e1, e2], axis=-1)
    _, vecs = np.linalg.eigh(np.swapaxes(c.conj(), -1, -2) @ c)
    vecs = vecs[..., ::-1]  # descending
    e12 = vecs[..., :k, k:]
    e22 = vecs[..., k:, k:]
    return -e12 @ inverse(e22)


def ls_rotation(e1: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """Least-squares Psi = e1^+ e2: (..., K, K) complex."""
    return np.linalg.pinv(e1) @ e2


def esprit(snapshots, array, n_sources: int, smoothing=None, fb: bool = False, solver: str = "tls"):
    """ESPRIT direction estimates.

    Parameters
    ----------
    snapshots : (..., M, N) complex
    array : radar.array.ULA (theta) or radar.array.URA ((az, el) via :func:`esprit_2d`)
    n_sources : int
    smoothing, fb : see :func:`radar.doa.music`
    solver : {"tls", "ls"}

    Returns
    -------
    ULA: (..., K) float, theta from broadside, radians, ascending. URA: (..., K, 2) (az, el), radians.
    """
    if isinstance(array, URA):
        return esprit_2d(snapshots, array, n_sources, smoothing=smoothing, fb=fb, solver=solver)
    if not isinstance(array, ULA):
        raise ConfigError("array: ESPRIT needs a shift-invariant array: a radar.array.ULA or URA")
    r, sub = prepared_covariance(snapshots, array, smoothing, fb)
    k = check_n_sources(n_sources, sub.n_elements)
    es = signal_subspace(r, k)
    psi = _rotation(es[..., :-1, :], es[..., 1:, :], solver)
    phi = np.linalg.eigvals(psi)
    mu = -np.angle(phi)
    s = mu / (2 * np.pi * sub.spacing_wavelengths)
    return np.sort(np.arcsin(np.clip(s, -1.0, 1.0)), axis=-1)


def _rotation(e1, e2, solver: str):
    if solver == "tls":
        return tls_rotation(e1, e2)
    if solver == "ls":
        return ls_rotation(e1, e2)
    raise ConfigError(f"solver: must be 'tls' or 'ls', got {solver!r}")


def esprit_2d(snapshots, array: URA, n_sources: int, smoothing=None, fb: bool = False, solver: str = "tls",
              hemisphere: str = "lower", return_directions: bool = False):
    """2-D ESPRIT for a URA in the body x-y plane, with automatic pairing.

    Psi_x and Psi_y come from the x- and y-shifted subarrays (TLS); both equal T^-1 Phi T with the same T,
    so the eigenvectors T of Psi_x + 0.618 Psi_y (a generic combination, which separates sources that
    share one of the two phases) diagonalize both, and the diagonals exp(-j k Delta_x d_x) and
    exp(-j k Delta_y d_y) of T^-1 Psi T come paired. d_z = +/- sqrt(1 - d_x^2 - d_y^2) by ``hemisphere``
    (a planar array cannot tell above from below).

    Returns
    -------
    (..., K, 2) float (az, el), radians; with ``return_directions`` (..., K, 3) unit vectors.
    """
    if not isinstance(array, URA):
        raise ConfigError("array: esprit_2d needs a radar.array.URA")
    r, sub = prepared_covariance(snapshots, array, smoothing, fb)
    k = check_n_sources(n_sources, sub.n_elements)
    if sub.nx < 2 or sub.ny < 2:
        raise ConfigError("array: esprit_2d needs at least 2 elements along x and along y")
    es = signal_subspace(r, k)
    ix1, ix2 = sub.subarray_indices("x")
    iy1, iy2 = sub.subarray_indices("y")
    psi_x = _rotation(es[..., ix1, :], es[..., ix2, :], solver)
    psi_y = _rotation(es[..., iy1, :], es[..., iy2, :], solver)
    _, t = np.linalg.eig(psi_x + 0.618 * psi_y)
    t_inv = inverse(t)
    lx = np.diagonal(t_inv @ psi_x @ t, axis1=-2, axis2=-1)
    ly = np.diagonal(t_inv @ psi_y @ t, axis1=-2, axis2=-1)
    dx = -np.angle(lx) / (2 * np.pi * sub.spacing_wavelengths[0])
    dy = -np.angle(ly) / (2 * np.pi * sub.spacing_wavelengths[1])
    sign = {"lower": 1.0, "upper": -1.0}.get(hemisphere)
    if sign is None:
        raise ConfigError(f"hemisphere: must be 'lower' or 'upper', got {hemisphere!r}")
    norm = np.hypot(dx, dy)
    scale = np.where(norm > 1, 1 / np.where(norm > 0, norm, 1), 1.0)
    dx, dy = dx * scale, dy * scale
    d = np.stack([dx, dy, sign * np.sqrt(np.clip(1 - dx**2 - dy**2, 0, None))], axis=-1)
    if return_directions:
        return d
    az, el = azel_from_direction(d)
    return np.stack([az, el], axis=-1)
