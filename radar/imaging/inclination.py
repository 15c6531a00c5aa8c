"""Ground inclination: the slope and aspect of the ground below, from one frame's range cube.

- :class:`PlaneFit`, :func:`fit_plane`: a plane z = a x + b y + c in the scene frame (total least squares
  through points (P, 3), metres) with its upward normal (3,), its slope (angle to the horizontal) and aspect
  (compass bearing of the downhill direction, from North towards East), radians, and its residual RMS,
  metres.
- :func:`ground_inclination`: by default :func:`fit_plane_model`, a maximum-likelihood fit of a tilted
  plane's expected range-angle covariance (:func:`plane_covariance_model`, (W, M, M) complex over W range
  bins) to the cube's per-bin sample covariances under the complex Wishart (Gaussian speckle) likelihood,
  with its Cramer-Rao bound on the normal's direction; or from the direction of the ground's first return,
  the foot of the perpendicular (``"foot"``), or from a plane fit to beam-sweep points (``"sweep"``).

Frames: the foot direction in the body FRD frame of the array; planes, normals and points in the
East-North-Up scene through the (3, 3) body-to-scene rotation. Distances in metres, angles in radians,
powers in W (the diffuse power's scale relative).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from radar.array import ArrayGeometry
from radar.errors import ConfigError
from radar.frames import body_to_scene, true_nadir_body
from radar.imaging.beams import beam_sweep, first_return, look_directions, noise_floor
from radar.imaging.cube import RangeCube


@dataclass(frozen=True)
class PlaneFit:
    """Plane z = a x + b y + c (scene frame) with its ``normal`` (3,) (upward), ``slope_rad`` (angle to the
    horizontal), ``aspect_rad`` (compass bearing of the downhill direction, from North towards East) and
    ``rms_m`` (residual RMS). From :func:`fit_plane_model` also ``distance_m`` (array phase centre to the
    plane) and ``crb_normal_rad``, the Cramer-Rao bound on the normal's direction error (RMS angle,
    radians) at the fitted parameters; NaN otherwise."""

    coefficients: np.ndarray
    normal: np.ndarray
    slope_rad: float
    aspect_rad: float
    rms_m: float
    distance_m: float = float("nan")
    crb_normal_rad: float = float("nan")


def fit_plane(points) -> PlaneFit:
    """Total-least-squares plane through ``points`` (P, 3) metres (NaN rows ignored)."""
    p = np.asarray(points, dtype=float)
    p = p[np.all(np.isfinite(p), axis=1)]
    if p.shape[0] < 3:
        raise ConfigError(f"points: need at least 3 finite points for a plane, got {p.shape[0]}")
    c = p.mean(axis=0)
    _, s, vt = np.linalg.svd(p - c, full_matrices=False)
    n = vt[-1]
    if n[2] < 0:
        n = -n
    a, b = -n[0] / n[2], -n[1] / n[2]
    slope = float(np.arccos(np.clip(n[2], -1, 1)))
    aspect = float(np.arctan2(n[0], n[1]) % (2 * np.pi))  # the upward normal leans downhill
    rms = float(s[-1] / np.sqrt(p.shape[0]))
    return PlaneFit(np.array([a, b, c[2] - a * c[0] - b * c[1]]), n, slope, aspect, rms)


def ground_inclination(cube: RangeCube, array: ArrayGeometry, rotation=None, position_m=(0.0, 0.0, 0.0),
                       method: str = "model", span_kernels: float = 0.5,
                       max_off_axis_rad: float = np.radians(30.0), step_rad: float = np.radians(2.0),
                       taper: str | None = "hann", independent_looks: float = 1.0,
                       max_off_foot_rad: float = np.radians(45.0)) -> PlaneFit:
    """Slope and aspect of the ground below.

    ``method="model"`` (default): :func:`fit_plane_model`, the maximum-likelihood fit of a tilted
    plane's range-angle covariance to the cube (started from the ``"foot"`` estimate), unbiased by the
    element pattern, over the rings up to ``max_off_foot_rad`` from the foot; ``independent_looks`` only
    scales its Cramer-Rao bound.

    ``method="foot"`` (default): the first return of a plane comes from the foot of the perpendicular
    from the array, and every later range bin from a ring of directions centred on it. The spatial
    covariance summed over the bins from the leading edge to ``span_kernels`` range-kernel widths after
    it (all ramps, i.e. all looks) therefore has its principal direction along the foot: one-source 2-D
    MUSIC on it gives the direction -n of the plane's normal, and the leading-edge range its distance.
    The returned plane passes through the foot point with that normal. This is exact for the specular
    (LOS) return of a smooth plane, which comes from the foot itself. For a purely diffuse (speckled)
    plane the leading bins see a patch of directions around the foot, weighted by the two-way element
    pattern, so the estimate is pulled towards boresight and scattered by speckle: with a 3 x 3 URA,
    16 looks and a 10 deg plane, errors of 0.3-2.5 deg at 100 m and 2-7 deg at 20 m were measured;
    it is the model fit's start.

    ``method="sweep"``: a total-least-squares plane fit to beam-sweep points (:func:`beam_sweep`), first
    about true nadir, then about the fitted normal (a leading edge comes from the part of a wide beam
    nearest the foot point, so sweep points lie in front of the surface, symmetrically about the normal;
    a second sweep symmetric about it cancels that bias in the tilt).
    """
    from radar.doa import music_2d

    rot = body_to_scene() if rotation is None else np.asarray(rotation, dtype=float)
    if method == "model":
        start = ground_inclination(cube, array, rot, position_m, "foot", span_kernels)
        return fit_plane_model(cube, array, rot, position_m, start, max_off_foot_rad, independent_looks)
    if method == "foot":
        p = cube.element_power()[None]
        rng, _, _ = first_return(p, cube.range_m, None, 20.0, 0.0, cube.kernel_width_m, kernel=cube.kernel)
        if not np.isfinite(rng[0]):
            raise ConfigError("cube: no strong return to take the ground's inclination from")
        sel = (cube.range_m >= rng[0]) & (cube.range_m <= rng[0] + span_kernels * cube.kernel_width_m)
        x = cube.spectra[:, :, sel].reshape(cube.n_elements, -1)
        d = music_2d(x, array, 1, return_directions=True)[0]
        n = -(rot @ d)
        n = n / np.linalg.norm(n)
        dist = rng[0]
        foot = np.asarray(position_m, dtype=float) + (array.phase_centre_m + dist * d) @ rot.T
        # points on that plane around the foot, so the result is the same PlaneFit as the sweep's
        e1 = np.cross(n, [1.0, 0.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        pts = foot + np.array([[0, 0], [1, 0], [0, 1], [-1, 0], [0, -1]]) @ np.stack([e1, e2])
        return fit_plane(pts)
    if method != "sweep":
        raise ConfigError(f"method: must be 'model', 'foot' or 'sweep', got {method!r}")
    axis = true_nadir_body(rot)
    fit = None
    for _ in range(2):
        d = look_directions(max_off_axis_rad, step_rad, axis)
        pts = beam_sweep(cube, array, d, rot, position_m, taper).point_scene
        fit = fit_plane(pts)
        axis = rot.T @ (-fit.normal)  # towards the ground's foot point, body frame
    return fit


def _tangent_basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing a unit ``axis`` to a right-handed basis: e1 = axis x x-hat (y-hat when the
    axis is near x) normalised, e2 = axis x e1; written out in scalars (np.cross's fixed overhead dwarfs the
    arithmetic on 3-vectors, and the plane model asks for a basis at every evaluation)."""
    ax, ay, az = (float(c) for c in axis)
    if abs(ax) < 0.9:  # axis x (1, 0, 0)
        x, y, z = 0.0, az, -ay
    else:  # axis x (0, 1, 0)
        x, y, z = -az, 0.0, ax
    n = math.sqrt(x * x + y * y + z * z)
    x, y, z = x / n, y / n, z / n
    return np.array([x, y, z]), np.array([ay * z - az * y, az * x - ax * z, ax * y - ay * x])


def plane_covariance_model(array: ArrayGeometry, carrier_hz: float, foot_body, distance_m: float, range_m,
                           kernel, kernel_width_m: float, diffuse_power: float, specular_power: float,
                           noise_power: float, max_range_m: float, n_azimuth: int | None = None) -> np.ndarray:
    """Expected spatial covariance per range bin of a uniform (constant sigma0) tilted plane.

    R(r_i) = P_d sum_j K(r_i - rho_j) B(rho_j) d rho + P_s K(r_i - D) a(f) a(f)^H + sigma^2 I, with
    B(rho) = rho^-3 mean_phi G(d)^2 a(d) a(d)^H over the ring d(psi, phi) at psi = arccos(D / rho) about
    the foot direction f (the range sphere cut by the plane; area 2 pi rho d rho per ring, 1 / rho^4 per
    scatterer, the two-way element gain G^2), K the window's power kernel, a the plane-wave steering
    without pattern and P_s the specular return of a smooth surface from the foot. Rings beyond
    ``max_range_m`` are left out (the part of the plane the fit uses).

    Parameters
    ----------
    array : ArrayGeometry
    carrier_hz : float, Hz
    foot_body : (3,) float, unit direction to the foot of the perpendicular (-normal), body frame
    distance_m : float, metres, D
    range_m : (W,) float, metres, the bins
    kernel : (offsets_m (L,), power (L,)), the range kernel (:attr:`RangeCube.kernel`)
    kernel_width_m : float, metres
    diffuse_power, specular_power, noise_power : float, W (the scale of P_d is relative)
    max_range_m : float, metres
    n_azimuth : int, optional
        Samples around each ring; default 8 + 4 pi D_a / lambda (D_a the aperture), twice what the
        aperture resolves around a ring at 90 deg.

    Returns
    -------
    (W, M, M) complex
    """
    diffuse, specular = _plane_components(array, carrier_hz, foot_body, distance_m, range_m, kernel,
                                          kernel_width_m, max_range_m, n_azimuth)
    m = array.n_elements
    return diffuse_power * diffuse + specular_power * specular + noise_power * np.eye(m)[None]


def _plane_components(array: ArrayGeometry, carrier_hz: float, foot_body, distance_m: float, range_m, kernel,
                      kernel_width_m: float, max_range_m: float, n_azimuth: int | None = None):
    """The two parts of :func:`plane_covariance_model` at unit power, each (W, M, M): the diffuse plane's
    and the specular return's (the model is linear in their powers)."""
    f = np.asarray(foot_body, dtype=float)
    f = f / np.linalg.norm(f)
    e1, e2 = _tangent_basis(f)
    if n_azimuth is None:
        n_azimuth = 8 + int(np.ceil(4 * np.pi * array.aperture_m / array.wavelength_m))
    step = kernel_width_m / 4
    rho = distance_m + np.arange(0.0, max(max_range_m - distance_m, 0.0) + step / 2, step)
    psi = np.arccos(np.clip(distance_m / rho, -1.0, 1.0))
    phi = 2 * np.pi * np.arange(n_azimuth) / n_azimuth
    ring = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
    d = np.cos(psi)[:, None, None] * f + np.sin(psi)[:, None, None] * ring[None]  # (P, A, 3)
    a = array.steering(d, carrier_hz=carrier_hz, include_pattern=False)  # (P, A, M)
    g = array.element_pattern.gain_direction(d) ** 2 / (n_azimuth * rho[:, None] ** 3)
    k_off, k_pow = kernel
    r = np.asarray(range_m, dtype=float)
    k = np.interp(r[:, None] - rho[None, :], k_off, k_pow, left=0.0, right=0.0) * step  # (W, P)
    # sum_p k_ip sum_a g_pa a_pam conj(a_pan), as one matrix product
    ka = np.sqrt(g)[..., None] * a  # (P, A, M)
    outer = np.matmul(ka.transpose(0, 2, 1), ka.conj()).reshape(rho.size, -1)
    m = array.n_elements
    diffuse = (k @ outer).reshape(r.size, m, m)
    a0 = array.steering(f, carrier_hz=carrier_hz, include_pattern=False)
    ks = np.interp(r - distance_m, k_off, k_pow, left=0.0, right=0.0)
    return diffuse, ks[:, None, None] * np.outer(a0, a0.conj())[None]


def _wishart_nll(cov: np.ndarray, sample_cov: np.ndarray) -> float:
    """sum_i [ln det R_i + tr(R_i^-1 S_i)] (per look), +inf where a model covariance is not positive."""
    try:
        c = np.linalg.cholesky(cov)
    except np.linalg.LinAlgError:
        return float("inf")
    logdet = 2 * np.sum(np.log(np.real(np.diagonal(c, axis1=1, axis2=2))), axis=1)
    tr = np.real(np.einsum("imn,inm->i", np.linalg.inv(cov), sample_cov))
    return float(np.sum(logdet + tr))


def fit_plane_model(cube: RangeCube, array: ArrayGeometry, rotation=None, position_m=(0.0, 0.0, 0.0),
                    start: PlaneFit | None = None, max_off_foot_rad: float = np.radians(45.0),
                    independent_looks: float = 1.0, max_iterations: int = 30) -> PlaneFit:
    """Tilted plane (normal, distance) from a maximum-likelihood fit of the range-angle covariance.

    Per range bin r_i (bins a half kernel width apart, from three kernel widths before the leading edge
    to D / cos(``max_off_foot_rad``)) the sample covariance over the cube's ramps, S_i, is fitted by
    :func:`plane_covariance_model` R_i(f, D, P_d, P_s): minimize sum_i [ln det R_i + tr(R_i^-1 S_i)]
    (the complex Wishart / Gaussian-speckle likelihood; fully developed speckle makes each bin's
    snapshot complex Gaussian with covariance R_i) over the foot direction f (two tangent coordinates
    about the start), D, ln P_d and ln P_s by Fisher scoring (derivatives by central differences, step
    halving), from two starts (``start`` and level ground below; the likelier end wins); the noise power
    sigma^2 is measured on the bins well before the edge. Every range bin's ring of directions and the
    element pattern are in the model, so the estimate is not pulled towards boresight as the principal
    direction of the first bins is (``method="foot"`` of :func:`ground_inclination`).

    Measured (10 deg plane, purely diffuse, constant sigma0, 10 dBi elements, 200 MHz sweep): one frozen
    look with a 3 x 3 URA errs 0.23 deg RMS in slope at 100 m (bound 0.22 deg on the normal) but
    0.87 deg at 20 m (bound 0.89 deg: the ground within 45 deg of the foot spans only 8 m of range,
    about 11 range cells, each ring resolved into a few beams); a 6 x 6 URA has a 0.27 deg bound there
    and errs 0.15 deg RMS; a 4 x 2 URA 1.46 deg. More looks (motion over the frame) divide the bound by
    their square root. The fit multiplies many small matrices: limit BLAS to one thread in the caller
    on a loaded machine (threadpoolctl), where more threads only contend for the cores.

    The Cramer-Rao bound at the estimate, F_jk = L sum_i tr(R_i^-1 dR_i/dj R_i^-1 dR_i/dk) over bins a
    kernel width apart (about independent) with L = ``independent_looks`` (independent speckle looks per
    bin, 1 for a frame of frozen speckle), gives ``crb_normal_rad`` = sqrt(CRB_u + CRB_v).

    Parameters
    ----------
    cube : RangeCube
    array : a 2-D array with its element pattern (the transmitter is taken to have the same pattern)
    rotation : (3, 3) float, body to scene
    position_m : (3,) float, the array's scene position, metres (the plane's height offset)
    start : PlaneFit, optional; default the ``"foot"`` estimate
    max_off_foot_rad : float, the fit uses rings up to this angle from the foot
    independent_looks : float, for the bound only
    max_iterations : int, scoring iterations

    Returns
    -------
    PlaneFit with distance_m and crb_normal_rad
    """
    rot = body_to_scene() if rotation is None else np.asarray(rotation, dtype=float)
    if start is None:
        start = ground_inclination(cube, array, rot, position_m, method="foot")
    if not (0 < max_off_foot_rad < np.pi / 2):
        raise ConfigError(f"max_off_foot_rad: must be in (0, pi/2), got {max_off_foot_rad!r}")
    p = cube.element_power()[None]
    r1, _, _ = first_return(p, cube.range_m, None, 20.0, 0.0, cube.kernel_width_m, kernel=cube.kernel)
    if not np.isfinite(r1[0]):
        raise ConfigError("cube: no strong return to fit a plane to")
    d0, kw = float(r1[0]), cube.kernel_width_m
    r_max = min(d0 / np.cos(max_off_foot_rad), float(cube.range_m[-1]) - 3 * kw)
    before = cube.range_m < d0 - 6 * kw
    noise = (float(np.mean(np.abs(cube.spectra[:, :, before]) ** 2)) if np.count_nonzero(before) >= 8
             else float(noise_floor(p)[0, 0]))
    noise = max(noise, 1e-30)
    f0 = rot.T @ (-start.normal)
    e1, e2 = _tangent_basis(f0)
    m = array.n_elements

    def bins(spacing):
        idx = np.nonzero((cube.range_m >= d0 - 3 * kw) & (cube.range_m <= r_max))[0]
        return idx[:: max(1, int(round(spacing / cube.bin_m)))]

    sel = bins(kw / 2)
    if sel.size < 2:  # a return at the cube's far end: no rings beyond it to fit
        raise ConfigError("cube: the strong return leaves no range bins before the cube's end to fit a plane to")
    x = cube.spectra[:, :, sel] / np.sqrt(noise)  # noise power 1
    s_cov = np.einsum("mlw,nlw->wmn", x, x.conj()) / x.shape[1]

    eye_m = np.eye(m)[None]
    parts_cache: dict = {}

    def parts(u, v, dist, r):
        """The unit-power parts at a foot direction and distance (kept for the geometry last asked: the
        power terms and the line search's accepted step ask for the same one again)."""
        key = (float(u), float(v), float(dist), r.size, float(r[0]))
        if key not in parts_cache:
            f = f0 + u * e1 + v * e2
            f = f / np.linalg.norm(f)
            if len(parts_cache) > 8:
                parts_cache.clear()
            parts_cache[key] = (*_plane_components(array, cube.carrier_hz, f, dist, r, cube.kernel, kw, r_max), f)
        return parts_cache[key]

    def model(theta, r):
        u, v, dist, lp_d, lp_s = theta
        diffuse, specular, f = parts(u, v, dist, r)
        return np.exp(lp_d) * diffuse + np.exp(lp_s) * specular + eye_m, f

    r_sel = cube.range_m[sel]
    unit, _ = model((0.0, 0.0, d0, 0.0, -np.inf), r_sel)
    excess = np.mean(np.real(np.trace(s_cov, axis1=1, axis2=2))) - m
    per_unit = np.mean(np.real(np.trace(unit, axis1=1, axis2=2))) - m
    lp0 = float(np.log(max(excess, 1e-6) / max(per_unit, 1e-300)))
    steps = np.array([1e-4, 1e-4, 1e-3 * kw])

    def derivatives(theta, r):
        cov = model(theta, r)[0]
        der = []
        for j in range(3):  # the geometry (u, v, D) by central differences
            tp, tm = theta.copy(), theta.copy()
            tp[j] += steps[j]
            tm[j] -= steps[j]
            der.append((model(tp, r)[0] - model(tm, r)[0]) / (2 * steps[j]))
        diffuse, specular, _ = parts(theta[0], theta[1], theta[2], r)
        der.append(np.exp(theta[3]) * diffuse)  # d R / d ln P_d, exact (R is linear in P_d)
        der.append(np.exp(theta[4]) * specular)
        inv = np.linalg.inv(cov)
        return cov, inv, [inv @ dj for dj in der]

    def fisher(prod):
        return np.array([[np.sum(np.real(np.einsum("imn,inm->i", a, b))) for b in prod] for a in prod])

    # Fisher scoring: theta += F^-1 (-grad), grad_j = sum_i tr(R^-1 dR_j (I - R^-1 S)), with step halving
    eye = np.eye(m)[None]

    def score(theta):
        cost = _wishart_nll(model(theta, r_sel)[0], s_cov)
        for _ in range(max_iterations):
            _, inv, prod = derivatives(theta, r_sel)
            resid = eye - inv @ s_cov
            grad = np.array([np.sum(np.real(np.einsum("imn,inm->i", pj, resid))) for pj in prod])
            fim = fisher(prod)
            scale = np.sqrt(np.maximum(np.diag(fim), 1e-300))
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                a, b = fim / np.outer(scale, scale), grad / scale
            if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
                break  # the model overflowed (a cube of absurd power): keep the last finite estimate
            step = -np.linalg.lstsq(a, b, rcond=1e-9)[0] / scale
            step[:2] = np.clip(step[:2], -0.1, 0.1)
            step[2] = np.clip(step[2], -kw, kw)
            step[3:] = np.clip(step[3:], -3.0, 3.0)
            for _ in range(8):
                trial = theta + step
                trial[4] = max(trial[4], trial[3] - 25.0)  # no specular part: its power stays negligible
                c = _wishart_nll(model(trial, r_sel)[0], s_cov)
                if c <= cost:
                    break
                step = step / 2
            else:
                break
            converged = cost - c < 1e-2 or np.all(np.abs(step[:2]) < 1e-5)
            theta, cost = trial, c
            if converged:
                break
        return theta, cost

    # two starts: the foot estimate and level ground below (the foot estimate is pulled towards
    # boresight and can be tens of degrees off when pitched); the likelier end wins
    level = rot.T @ np.array([0.0, 0.0, -1.0])
    t_level = np.array([level @ e1, level @ e2]) / max(level @ f0, 1e-6)
    ends = [score(np.array([0.0, 0.0, d0, lp0, lp0 - 3.0]))]
    if np.hypot(*t_level) > 0.02:
        ends.append(score(np.array([t_level[0], t_level[1], d0, lp0, lp0 - 3.0])))
    theta = min(ends, key=lambda e: e[1])[0]
    _, f = model(theta, r_sel)
    # Cramer-Rao bound at the estimate, bins a kernel width apart
    fim = independent_looks * fisher(derivatives(theta, cube.range_m[bins(kw)])[2])
    try:
        crb = np.linalg.inv(fim)
        crb_normal = float(np.sqrt(max(crb[0, 0] + crb[1, 1], 0.0)))
    except np.linalg.LinAlgError:
        crb_normal = float("nan")
    n = -(rot @ f)
    n = n / np.linalg.norm(n)
    dist = float(theta[2])
    foot = np.asarray(position_m, dtype=float) + (array.phase_centre_m + dist * f) @ rot.T
    e1s, e2s = _tangent_basis(n)
    pts = foot + np.array([[0, 0], [1, 0], [0, 1], [-1, 0], [0, -1]]) @ np.stack([e1s, e2s])
    fit = fit_plane(pts)
    return PlaneFit(fit.coefficients, fit.normal, fit.slope_rad, fit.aspect_rad, fit.rms_m, dist, crb_normal)


__all__ = ["PlaneFit", "fit_plane", "fit_plane_model", "ground_inclination", "plane_covariance_model"]
