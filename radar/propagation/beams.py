"""Beam rays: where the transmitter's rays go and the solid angle each carries.

``n_rays`` rays leave the transmit antenna, distributed over the front hemisphere with a density q(psi) per
steradian proportional to the two-way pattern G_t G_r (azimuth-averaged), mixed with a uniform share
(``uniform_fraction``) so the sidelobes and the rim are sampled too; psi is stratified through the inverse
CDF and azimuth follows the golden angle (a deterministic spiral). Ray i carries the solid angle
dOmega_i = 1 / (n q(psi_i)) and, where it hits, the surface patch dA_i = R_i^2 dOmega_i / cos(theta_i) (a
ray tube).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from radar.errors import ConfigError
from radar.numeric import matmul_rows

_GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))


@dataclass(frozen=True)
class BeamRays:
    """Beam rays in the body frame: directions (n, 3) unit, solid angle per ray (n,) sr, density q (n,)."""

    directions: np.ndarray
    solid_angle_sr: np.ndarray


def _frame(axis: np.ndarray) -> np.ndarray:
    z = axis / np.linalg.norm(axis)
    ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(ref, z)
    x /= np.linalg.norm(x)
    return np.vstack([x, np.cross(z, x), z])


_BEAM_CACHE: dict = {}


def beam_rays(tx_pattern, rx_pattern, n_rays: int, uniform_fraction: float = 0.1, support_level: float = 1e-6,
              n_grid: int = 2048, n_azimuth: int = 8) -> BeamRays:
    """Deterministic beam rays with density proportional to the two-way pattern (see the module docstring).

    The pdf per steradian is q(psi) = (1 - f) g2(psi) / int g2 dOmega + f / Omega_s over the support
    psi <= psi_s (g2 the azimuth-averaged G_t G_r, f = ``uniform_fraction``, Omega_s = 2 pi (1 - cos psi_s));
    ray i sits at psi_i = CDF^-1((i + 1/2) / n), azimuth i times the golden angle, and carries
    dOmega_i = 1 / (n q(psi_i)), so sum_i f(dir_i) dOmega_i estimates int f dOmega.

    Results are memoised per (patterns, settings) when the patterns are hashable (frozen dataclasses): a
    pure function of its arguments, so the cache changes no number.
    """
    try:
        key = (tx_pattern, rx_pattern, int(n_rays), float(uniform_fraction), float(support_level), n_grid, n_azimuth)
        hit = _BEAM_CACHE.get(key)
    except TypeError:
        key, hit = None, None
    if hit is not None:
        return hit
    rays = _beam_rays(tx_pattern, rx_pattern, n_rays, uniform_fraction, support_level, n_grid, n_azimuth)
    if key is not None:
        if len(_BEAM_CACHE) > 64:
            _BEAM_CACHE.clear()
        _BEAM_CACHE[key] = rays
    return rays


def _beam_rays(tx_pattern, rx_pattern, n_rays, uniform_fraction, support_level, n_grid, n_azimuth) -> BeamRays:
    axis = np.asarray(getattr(tx_pattern, "boresight", (0.0, 0.0, 1.0)), dtype=float)
    frame = _frame(axis)
    psi = np.linspace(0.0, 0.5 * math.pi, n_grid)
    az = (np.arange(n_azimuth) + 0.5) * 2.0 * math.pi / n_azimuth
    local = np.stack([np.sin(psi)[:, None] * np.cos(az)[None, :], np.sin(psi)[:, None] * np.sin(az)[None, :],
                      np.broadcast_to(np.cos(psi)[:, None], (n_grid, n_azimuth))], axis=-1)
    dirs = matmul_rows(local.reshape(-1, 3), frame)
    g2 = (tx_pattern.gain_direction(dirs) * rx_pattern.gain_direction(dirs)).reshape(n_grid, n_azimuth).mean(axis=1)
    if not np.all(np.isfinite(g2)) or g2.max() <= 0:
        raise ConfigError("tx_pattern/rx_pattern: two-way gain must be finite and positive somewhere in front")
    above = np.flatnonzero(g2 >= support_level * g2.max())
    i_max = min(int(above[-1]) + 1, n_grid - 1)
    psi_s = psi[i_max]
    psi, g2 = psi[: i_max + 1], g2[: i_max + 1]
    omega_s = 2.0 * math.pi * (1.0 - math.cos(psi_s))
    s = np.sin(psi)
    norm = np.sum(0.5 * (g2[1:] * s[1:] + g2[:-1] * s[:-1]) * np.diff(psi)) * 2.0 * math.pi
    q = (1.0 - uniform_fraction) * g2 / norm + uniform_fraction / omega_s
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] * s[1:] + q[:-1] * s[:-1]) * np.diff(psi))]) * 2 * math.pi
    cdf /= cdf[-1]
    u = (np.arange(n_rays) + 0.5) / n_rays
    psi_i = np.interp(u, cdf, psi)
    q_i = np.interp(psi_i, psi, q)
    phi_i = np.arange(n_rays) * _GOLDEN_ANGLE
    loc = np.column_stack([np.sin(psi_i) * np.cos(phi_i), np.sin(psi_i) * np.sin(phi_i), np.cos(psi_i)])
    weights = 1.0 / (n_rays * q_i)
    return BeamRays(np.ascontiguousarray(matmul_rows(loc, frame)), weights)
