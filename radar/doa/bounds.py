"""Cramer-Rao bounds on ULA directions theta (Stoica and Nehorai 1989, 1990).

For K sources with steering A (M x K), derivatives D = [da/dtheta_k], P_perp = I - A (A^H A)^-1 A^H,
source covariance P, white noise variance sigma^2 and N snapshots:

    deterministic (conditional) model:  CRB_det = sigma^2 / (2N) {Re[(D^H P_perp D) . P^T]}^-1,
    stochastic (unconditional) model:   CRB_sto = sigma^2 / (2N) {Re[(D^H P_perp D) . (P A^H R^-1 A P)^T]}^-1,

with R = A P A^H + sigma^2 I and . the elementwise product. CRB_sto >= CRB_det; MUSIC attains CRB_sto
for uncorrelated sources as N grows. For one source on a ULA at element SNR s:
CRB_sto = (1 + 1/(M s)) / (2 N s (2 pi Delta/lambda)^2 cos^2(theta) M (M^2 - 1)/12).
"""

from __future__ import annotations

import numpy as np

from radar.array import ULA
from radar.errors import ConfigError


def _check_noise(noise_var, n_snapshots) -> None:
    if not (n_snapshots >= 1):
        raise ConfigError(f"n_snapshots: must be >= 1, got {n_snapshots!r}")
    if not (noise_var > 0):
        raise ConfigError(f"noise_var: must be positive, got {noise_var!r}")


def _projected(a, d):
    """A^H and D^H P_perp D for steering A (..., M, K) and its derivatives D (..., M, K'), P_perp the
    projector onto the orthogonal complement of A's columns."""
    ah = np.swapaxes(a.conj(), -1, -2)
    p_perp = np.eye(a.shape[-2]) - a @ np.linalg.solve(ah @ a, ah)
    return ah, np.swapaxes(d.conj(), -1, -2) @ p_perp @ d


def _stochastic_weight(a, ah, p, noise_var):
    """P A^H R^-1 A P with R = A P A^H + sigma^2 I: what the stochastic bound weights D^H P_perp D by."""
    r = a @ p @ ah + noise_var * np.eye(a.shape[-2])
    return p @ ah @ np.linalg.solve(r, a) @ p


def _setup(array, theta_rad, source_cov, noise_var, n_snapshots):
    if not isinstance(array, ULA):
        raise ConfigError("array: these bounds are for theta of a radar.array.ULA")
    _check_noise(noise_var, n_snapshots)
    th = np.atleast_1d(np.asarray(theta_rad, dtype=float))
    k = th.shape[-1]
    p = np.asarray(source_cov, dtype=complex)
    if p.ndim == 0 or (p.shape[-1:] == (k,) and p.ndim == 1):
        p = np.eye(k) * p if p.ndim == 0 else np.diag(p)
    a, da, _ = array.steering_theta_derivatives(th)  # (..., K, M)
    a = np.swapaxes(a, -1, -2)
    ah, h = _projected(a, np.swapaxes(da, -1, -2))
    return a, ah, h, p


def crb_stochastic(array: ULA, theta_rad, source_cov, noise_var: float, n_snapshots: int) -> np.ndarray:
    """Stochastic CRB on theta.

    Parameters
    ----------
    array : ULA
    theta_rad : (..., K) float, radians
    source_cov : scalar power, (K,) powers or (K, K) covariance, same units as ``noise_var``
    noise_var : float
    n_snapshots : int

    Returns
    -------
    (..., K, K) float, rad^2 (the diagonal is the per-source variance bound).
    """
    a, ah, h, p = _setup(array, theta_rad, source_cov, noise_var, n_snapshots)
    b = _stochastic_weight(a, ah, p, noise_var)
    fim = np.real(h * np.swapaxes(b, -1, -2))
    return noise_var / (2 * n_snapshots) * np.linalg.inv(fim)


def crb_deterministic(array: ULA, theta_rad, source_cov, noise_var: float, n_snapshots: int) -> np.ndarray:
    """Deterministic CRB on theta for sources of (sample) covariance ``source_cov``; (..., K, K) rad^2."""
    _a, _ah, h, p = _setup(array, theta_rad, source_cov, noise_var, n_snapshots)
    fim = np.real(h * np.swapaxes(p, -1, -2))
    return noise_var / (2 * n_snapshots) * np.linalg.inv(fim)


def _azel_setup(array, az_rad, el_rad, source_cov, noise_var, n_snapshots, step=1e-6):
    from radar.array import ArrayGeometry, direction_from_azel

    if not isinstance(array, ArrayGeometry):
        raise ConfigError("array: must be a radar.array geometry")
    _check_noise(noise_var, n_snapshots)
    az = np.atleast_1d(np.asarray(az_rad, dtype=float))
    el = np.atleast_1d(np.asarray(el_rad, dtype=float))
    az, el = np.broadcast_arrays(az, el)
    k = az.shape[-1]
    p = np.asarray(source_cov, dtype=complex)
    if p.ndim == 0:
        p = np.eye(k) * p
    elif p.ndim == 1:
        p = np.diag(p)

    def steer(a_, e_):  # (..., M, K), the element pattern left out (it is common to all elements)
        return np.swapaxes(array.steering(direction_from_azel(a_, e_), include_pattern=False), -1, -2)

    a = steer(az, el)
    d_az = (steer(az + step, el) - steer(az - step, el)) / (2 * step)
    d_el = (steer(az, el + step) - steer(az, el - step)) / (2 * step)
    ah, h = _projected(a, np.concatenate([d_az, d_el], axis=-1))  # D (..., M, 2K)
    return a, ah, h, p


def crb_stochastic_azel(array, az_rad, el_rad, source_cov, noise_var: float, n_snapshots: int) -> np.ndarray:
    """Stochastic CRB on (azimuth, elevation) of K sources for any array (Stoica and Nehorai 1990,
    two parameters per source): sigma^2/(2N) {Re[(D^H P_perp D) . (1_2x2 kron (P A^H R^-1 A P)^T)]}^-1 with
    D = [da/daz_1 .. da/daz_K, da/del_1 .. da/del_K] (central differences).

    Parameters
    ----------
    array : ArrayGeometry
    az_rad, el_rad : (..., K) float, radians
    source_cov, noise_var, n_snapshots : as :func:`crb_stochastic`

    Returns
    -------
    (..., 2K, 2K) float, rad^2, parameters ordered (az_1..az_K, el_1..el_K).
    """
    a, ah, h, p = _azel_setup(array, az_rad, el_rad, source_cov, noise_var, n_snapshots)
    b = _stochastic_weight(a, ah, p, noise_var)
    bb = np.kron(np.ones((2, 2)), np.swapaxes(b, -1, -2))
    return noise_var / (2 * n_snapshots) * np.linalg.inv(np.real(h * bb))


def crb_deterministic_azel(array, az_rad, el_rad, source_cov, noise_var: float, n_snapshots: int) -> np.ndarray:
    """Deterministic CRB on (azimuth, elevation); (..., 2K, 2K) rad^2, as :func:`crb_stochastic_azel`."""
    _, _, h, p = _azel_setup(array, az_rad, el_rad, source_cov, noise_var, n_snapshots)
    pp = np.kron(np.ones((2, 2)), np.swapaxes(p, -1, -2))
    return noise_var / (2 * n_snapshots) * np.linalg.inv(np.real(h * pp))
