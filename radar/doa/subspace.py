"""MUSIC (Schmidt 1986; landing paper eq. 21): 1-D for a ULA, refined beyond the grid, root-MUSIC, and
2-D (azimuth, elevation) for any array.

1-D MUSIC minimizes f(theta) = ||E_n^H a(theta)||^2 (the inverse of eq. 21's pseudo-spectrum). A coarse
grid (a tenth of the beamwidth) finds the K deepest minima; Newton steps on f with the analytic first and
second derivatives of a(theta) then polish each to machine precision, so the estimate is the exact
pseudo-spectrum peak and not the grid point nearest to it. :func:`grid_music` stops at the grid (as
pyroomacoustics does) and is kept for comparison only.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from radar.array import ULA, ArrayGeometry, azel_from_direction
from radar.doa._base import (
    check_n_sources,
    noise_subspace,
    prepared_covariance,
    theta_grid,
    top_peaks_1d,
    top_peaks_2d,
)
from radar.errors import ConfigError
from radar.numeric import cis

_NEWTON_STEPS = 6
_NEWTON_DONE_RAD = 1e-12  # a Newton step this small ends the polish (1e-12 rad: far below any CRB here)


def _require_ula(array) -> ULA:
    if not isinstance(array, ULA):
        raise ConfigError("array: 1-D theta estimation needs a radar.array.ULA; use music_2d for other arrays")
    return array


def music_spectrum(snapshots, array: ArrayGeometry, n_sources: int, directions, smoothing=None,
                   fb: bool = False) -> np.ndarray:
    """MUSIC pseudo-spectrum 1 / ||E_n^H a(d)||^2 (eq. 21) at ``directions`` (G, 3): (..., G) float."""
    r, sub = prepared_covariance(snapshots, array, smoothing, fb)
    k = check_n_sources(n_sources, sub.n_elements)
    en = noise_subspace(r, k)
    a = sub.steering(np.asarray(directions, dtype=float), include_pattern=False)
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    proj = np.einsum("gm,...mk->...gk", a.conj(), en)
    return 1.0 / np.sum(np.abs(proj) ** 2, axis=-1)


def _cost_1d(en: np.ndarray, ula: ULA, theta: np.ndarray):
    """f, f', f'' of f = ||E_n^H a||^2 at theta (..., K) for noise subspaces en (..., M, M-K)."""
    a, da, d2a = ula.steering_theta_derivatives(theta)  # (..., K, M)
    # E_n^H applied to a, a' and a'' in one matrix product: (3, ..., K, M) @ (..., M, M-K)
    pa, pda, pd2a = np.matmul(np.stack([a, da, d2a]), en.conj()[None])
    f = np.sum(np.abs(pa) ** 2, axis=-1)
    f1 = 2 * np.sum(np.real(pda.conj() * pa), axis=-1)
    f2 = 2 * np.sum(np.real(pd2a.conj() * pa) + np.abs(pda) ** 2, axis=-1)
    return f, f1, f2


@lru_cache(maxsize=16)
def _theta_grid_steering(ula: ULA, step_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """The theta grid and the conjugate steering vectors on it, (G,) and (G, M), kept per array and step
    (read-only): every MUSIC call on that array scans the same grid."""
    grid = theta_grid(step_rad)
    a_conj = np.ascontiguousarray(ula.steering_theta(grid).conj())
    grid.setflags(write=False)
    a_conj.setflags(write=False)
    return grid, a_conj


def _grid_minima(en, ula: ULA, k: int, step_rad: float):
    grid, a_conj = _theta_grid_steering(ula, float(step_rad))
    proj = np.matmul(a_conj, en)  # (..., G, M-K)
    cost = np.sum(np.abs(proj) ** 2, axis=-1)  # (..., G)
    idx = top_peaks_1d(-cost, k)
    return grid[idx], grid


def music(snapshots, array: ArrayGeometry, n_sources: int, smoothing=None, fb: bool = False,
          method: str = "newton", grid_step_rad: float | None = None, sort: bool = True) -> np.ndarray:
    """MUSIC direction estimates.

    Parameters
    ----------
    snapshots : (..., M, N) complex
        Elements x snapshots, any leading batch axes.
    array : radar.array.ULA for theta; any other array gives (azimuth, elevation) via :func:`music_2d`.
    n_sources : int
    smoothing : int or (int, int), optional
        Spatial smoothing subarray size (coherent sources).
    fb : bool
        Forward-backward averaging.
    method : {"newton", "root"}
        ULA only: grid + Newton polishing on the pseudo-spectrum, or root-MUSIC.
    grid_step_rad : float, optional
        Coarse grid step; default a tenth of the -3 dB beamwidth, at most 0.5 deg.
    sort : bool
        Sort the angles ascending.

    Returns
    -------
    ULA: (..., K) float, theta from broadside, radians. Other arrays: (..., K, 2) float, (az, el) radians.
    """
    if not isinstance(array, ULA):
        return music_2d(snapshots, array, n_sources, smoothing=smoothing, fb=fb)
    if method == "root":
        return root_music(snapshots, array, n_sources, smoothing=smoothing, fb=fb)
    if method != "newton":
        raise ConfigError(f"method: must be 'newton' or 'root', got {method!r}")
    r, sub = prepared_covariance(snapshots, array, smoothing, fb)
    k = check_n_sources(n_sources, sub.n_elements)
    en = noise_subspace(r, k)
    if grid_step_rad is None:
        grid_step_rad = min(np.radians(0.5), sub.beamwidth_rad(-3.0) / 10) if sub.n_elements > 1 else np.radians(0.5)
    theta, _ = _grid_minima(en, sub, k, grid_step_rad)
    theta = _newton_polish(en, sub, theta, grid_step_rad)
    return np.sort(theta, axis=-1) if sort else theta


def _newton_polish(en, ula: ULA, theta, step_rad: float) -> np.ndarray:
    """Newton steps on f = ||E_n^H a(theta)||^2, each clamped to one grid step; a step is taken only
    where f'' > 0 (a minimum), otherwise the point stays."""
    lim = np.pi / 2
    for _ in range(_NEWTON_STEPS):
        _, f1, f2 = _cost_1d(en, ula, theta)
        step = np.where(f2 > 0, -f1 / np.where(f2 > 0, f2, 1.0), 0.0)
        theta = np.clip(theta + np.clip(step, -step_rad, step_rad), -lim, lim)
        if np.all(np.abs(step) < _NEWTON_DONE_RAD):  # converged (quadratically): further steps move nothing
            break
    return theta


def grid_music(snapshots, array: ULA, n_sources: int, grid_step_rad: float = np.radians(0.1),
               smoothing=None, fb: bool = False) -> np.ndarray:
    """MUSIC stopped at the grid (0.1 deg by default, as pyroomacoustics does): (..., K) theta, radians.
    Kept to show what the off-grid refinement of :func:`music` buys."""
    ula = _require_ula(array)
    r, sub = prepared_covariance(snapshots, ula, smoothing, fb)
    k = check_n_sources(n_sources, sub.n_elements)
    theta, _ = _grid_minima(noise_subspace(r, k), sub, k, grid_step_rad)
    return np.sort(theta, axis=-1)


def root_music(snapshots, array: ULA, n_sources: int, smoothing=None, fb: bool = False) -> np.ndarray:
    """Root-MUSIC (Barabell 1983) for a ULA: (..., K) theta, radians.

    With a_m = z^-(m - c), z = exp(j mu), a^H C a = sum_l c_l z^l, c_l the sum of the l-th diagonal of
    C = E_n E_n^H (l = i - j). The K roots inside the unit circle nearest to it give mu = arg z and
    theta = asin(mu / (2 pi Delta / lambda)). Roots come from the batched companion-matrix eigenvalues. A
    batch item whose leading coefficient vanishes (a silent or noise-free covariance) is NaN: invalid.
    """
    ula = _require_ula(array)
    r, sub = prepared_covariance(snapshots, ula, smoothing, fb)
    m = sub.n_elements
    k = check_n_sources(n_sources, m)
    en = noise_subspace(r, k)
    c = en @ np.swapaxes(en.conj(), -1, -2)
    # coefficient of z^l for l = M-1 down to -(M-1): sum of the l-th diagonal (i - j = l)
    coeffs = np.stack([np.trace(c, offset=-l, axis1=-2, axis2=-1) for l in range(m - 1, -m, -1)], axis=-1)
    deg = 2 * m - 2
    lead = coeffs[..., :1]
    # a zero leading coefficient (a silent or noise-free covariance: a degenerate noise subspace) leaves the
    # polynomial without its 2M - 2 roots: those estimates are NaN (invalid), the others go on
    degenerate = np.abs(lead[..., 0]) <= 1e-12 * np.max(np.abs(coeffs), axis=-1)
    lead = np.where(degenerate[..., None], 1.0, lead)
    comp = np.zeros((*coeffs.shape[:-1], deg, deg), dtype=complex)
    comp[..., 0, :] = -coeffs[..., 1:] / lead
    comp[..., np.arange(1, deg), np.arange(deg - 1)] = 1.0
    roots = np.linalg.eigvals(comp)
    mag = np.abs(roots)
    inside = mag <= 1.0
    dist = np.where(inside, 1.0 - mag, np.inf)
    order = np.argsort(dist, axis=-1)[..., :k]
    z = np.take_along_axis(roots, order, axis=-1)
    s = np.angle(z) / (2 * np.pi * sub.spacing_wavelengths)
    theta = np.sort(np.arcsin(np.clip(s, -1, 1)), axis=-1)
    return np.where(degenerate[..., None], np.nan, theta)


def _uv_directions(u, v, hemisphere: float):
    w2 = 1.0 - u**2 - v**2
    w = hemisphere * np.sqrt(np.clip(w2, 0.0, None))
    return np.stack([u, v, w], axis=-1), w2 >= 0


_GRID_CACHE: dict[tuple, tuple] = {}


def _music_2d_grid(sub: ArrayGeometry, grid_points: int, sign: float):
    """The (u, v) grid of :func:`music_2d` and its conjugated, normalized steering vectors.

    Fixed for an array, a grid size and a hemisphere, so computed once and kept (a few arrays per run).

    Returns
    -------
    g : (P,) float, the grid's axis; uu, vv : (P, P) float, direction cosines; valid : (P, P) bool, inside
    the unit disc; a_grid_conj : (G, M) complex, conj(a / |a|) at the valid points (read-only).
    """
    rel = sub.relative_positions_m
    key = (rel.tobytes(), rel.shape, float(sub.wavenumber_rad_m), int(grid_points), float(sign))
    hit = _GRID_CACHE.get(key)
    if hit is not None:
        return hit
    g = np.linspace(-1.0, 1.0, grid_points)
    uu, vv = np.meshgrid(g, g, indexing="ij")
    dirs, valid = _uv_directions(uu, vv, sign)
    a_grid = sub.steering(dirs[valid], include_pattern=False)
    a_grid = a_grid / np.linalg.norm(a_grid, axis=-1, keepdims=True)
    a_grid_conj = a_grid.conj()
    for arr in (g, uu, vv, valid, a_grid_conj):
        arr.setflags(write=False)
    if len(_GRID_CACHE) >= 16:
        _GRID_CACHE.clear()
    _GRID_CACHE[key] = hit = (g, uu, vv, valid, a_grid_conj)
    return hit


def music_2d(snapshots, array: ArrayGeometry, n_sources: int, smoothing=None, fb: bool = False,
             grid_points: int = 81, hemisphere: str = "lower", return_directions: bool = False):
    """2-D MUSIC over direction cosines (u, v) = (d_x, d_y), d_z = +sqrt(1 - u^2 - v^2) ("lower": below
    the body x-y plane, where a downward-looking planar array sees) or negative ("upper").

    A ``grid_points`` x ``grid_points`` grid on the unit disc finds the K deepest minima of
    f = ||E_n^H a||^2; Newton steps on a local quadratic fit (central differences, step shrinking from a
    grid cell to 1e-7 in direction cosine: by 4 per iteration, or at once to four times the step the fit
    proposed when that is smaller) then refine each estimate beyond the grid.

    Returns
    -------
    (..., K, 2) float: (azimuth, elevation), radians; with ``return_directions`` the unit vectors
    (..., K, 3) instead.
    """
    r, sub = prepared_covariance(snapshots, array, smoothing, fb)
    k = check_n_sources(n_sources, sub.n_elements)
    sign = {"lower": 1.0, "upper": -1.0}.get(hemisphere)
    if sign is None:
        raise ConfigError(f"hemisphere: must be 'lower' or 'upper', got {hemisphere!r}")
    m_el = sub.n_elements
    _, vecs = np.linalg.eigh(r)
    en = vecs[..., : m_el - k]
    g, uu, vv, valid, a_grid_conj = _music_2d_grid(sub, grid_points, sign)
    if k < m_el - k:
        # |a| = 1 and the eigenvectors are orthonormal: ||E_n^H a||^2 = 1 - ||E_s^H a||^2, K vectors instead
        # of M - K
        proj = np.einsum("gm,...mr->...gr", a_grid_conj, vecs[..., m_el - k:])
        c_valid = 1.0 - np.sum(proj.real**2 + proj.imag**2, axis=-1)
    else:
        proj = np.einsum("gm,...mr->...gr", a_grid_conj, en)
        c_valid = np.sum(np.abs(proj) ** 2, axis=-1)
    spec = np.full(en.shape[:-2] + valid.shape, np.nan)
    spec[..., valid] = -c_valid
    flat = top_peaks_2d(spec, k)
    u = uu.ravel()[flat]
    v = vv.ravel()[flat]

    # the steering vectors of sub.steering(d, include_pattern=False), the array's geometry taken once:
    # a_m = exp(j phase_m) / sqrt(M), phase = -k0 (u x_m + v y_m + w z_m)
    coef = -sub.wavenumber_rad_m * np.asarray(sub.relative_positions_m, dtype=float).T  # (3, M)
    en_conj = en.conj()
    scale = 1.0 / math.sqrt(m_el)

    def f(u_, v_):
        r2 = u_**2 + v_**2
        w = sign * np.sqrt(np.clip(1.0 - r2, 0.0, None))
        phase = u_[..., None] * coef[0] + v_[..., None] * coef[1] + w[..., None] * coef[2]  # (..., K, M)
        a = cis(phase)
        a *= scale
        p = np.einsum("...mr,...km->...kr", en_conj, a)
        out = np.sum(p.real**2 + p.imag**2, axis=-1)
        return np.where(r2 < 1.0, out, np.inf)

    # Newton steps with a step size per estimate set (one per batch entry, shared by its K sources): the
    # batch entries refine exactly as they would one by one, and a finished one stays put
    h = np.full(u.shape[:-1] + (1,), g[1] - g[0])
    for _ in range(80):
        live = h >= 1e-7
        if not np.any(live):
            break
        # the centre and its six probes in one evaluation, stacked on a leading axis
        probes = f(np.stack([u, u + h, u - h, u, u, u + h, u - h]),
                   np.stack([v, v, v, v + h, v - h, v + h, v - h]))
        f0, fu_p, fu_m, fv_p, fv_m, fpp, fmm = probes
        # a probe outside the unit circle is +inf by design: its differences are NaN, and `ok` drops them
        with np.errstate(invalid="ignore"):
            gu = (fu_p - fu_m) / (2 * h)
            gv = (fv_p - fv_m) / (2 * h)
            huu = (fu_p - 2 * f0 + fu_m) / h**2
            hvv = (fv_p - 2 * f0 + fv_m) / h**2
            huv = (fpp + fmm + 2 * f0 - fu_p - fu_m - fv_p - fv_m) / (2 * h**2)
            det = huu * hvv - huv**2
            ok = np.isfinite(det) & (det > 0) & (huu > 0) & live
            safe = np.where(ok, det, 1.0)
            du = np.where(ok, -(hvv * gu - huv * gv) / safe, 0.0)
            dv = np.where(ok, -(huu * gv - huv * gu) / safe, 0.0)
        du, dv = np.clip(du, -h, h), np.clip(dv, -h, h)
        better = (f(u + du, v + dv) <= f0) & live
        u = np.where(better, u + du, u)
        v = np.where(better, v + dv, v)
        full = np.any(better & ((np.abs(du) >= h) | (np.abs(dv) >= h)), axis=-1, keepdims=True)
        # shrink to a quarter, or at once to four times the step the fit proposed when that is smaller (the
        # differences need h only a little wider than the distance left; at most 256 times per iteration)
        near = 4.0 * np.max(np.maximum(np.abs(du), np.abs(dv)), axis=-1, keepdims=True)
        h = np.where(live & ~full, np.maximum(np.minimum(h / 4, near), h / 256), h)
    d, _ = _uv_directions(u, v, sign)
    if return_directions:
        return d
    az, el = azel_from_direction(d)
    return np.stack([az, el], axis=-1)
