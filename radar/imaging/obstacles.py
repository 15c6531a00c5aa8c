"""Discrete returns (landing paper Fig. 12): the strong peaks of a frame's range profile, each located in range
and direction with the uncertainty of that direction, and classed ground or obstacle against the ground.

:func:`discrete_returns` -> :class:`DiscreteReturns`, P returns strongest first:

1. Peaks: the local maxima of the element-averaged range profile (F,) above ``threshold_db`` over the noise
   floor with no stronger one within :data:`PEAK_SEPARATION_KERNELS` range kernels; the ``max_returns``
   strongest and the ``max_returns`` nearest are kept, so a weak return ahead of the ground's (an obstacle
   below the aircraft) is not crowded out by the ground's strong clutter behind it.
2. Range: the leading edge of each peak's return, where its rising skirt is :data:`EDGE_LEVEL_DB` below the
   peak, moved on by the range kernel's own rise from that level (:func:`_leading_edges`). An extended return
   (a roof, a facade) peaks metres behind its nearest point; the leading edge is that point.
3. Direction: one-source 2-D MUSIC or ESPRIT on the snapshots of the bin where the skirt is
   :data:`DOA_LEVEL_DB` below the peak and its two neighbours, over all ramps, (M, 3 R); with ``near_field``
   polished with the spherical-wave steering of :meth:`radar.array.ArrayGeometry.near_field_steering` at
   that range, so returns inside the far-field distance 2 D^2 / lambda keep their direction.
4. Uncertainty: the deterministic Cramer-Rao bound on (azimuth, elevation) at the return's one-source SNR
   (:func:`direction_crb`).
5. Ground and class: the plane fitted to the frame's ground returns (:func:`fit_ground`), anchored at the
   array altimeter's point below the array, and the test of :func:`obstacle_test` against it: an obstacle
   stands out of that plane by more than its own position uncertainty.

Ranges and heights in metres; directions (P, 3) unit vectors in the array's (radar) frame, the body FRD frame
of docs/conventions.md with the default mount; points (P, 3) metres in that frame (its origin, the
geometry's origin, at ``position_m``) and in the East-North-Up scene; angles in radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from radar.array import ULA, URA, ArrayGeometry, azel_from_direction
from radar.doa.bounds import crb_deterministic_azel
from radar.errors import ConfigError
from radar.frames import body_to_scene
from radar.imaging.altimeter import array_altitude
from radar.imaging.beams import noise_floor
from radar.imaging.cube import RangeCube

#: Class names of :class:`DiscreteReturns` ``target_class``.
RETURN_CLASSES = ("ground", "obstacle")

#: kappa of the obstacle test (:func:`obstacle_test`): a return is an obstacle when it stands out of the ground
#: by more than this many standard deviations of its height (from the direction's Cramer-Rao bound) plus the
#: range resolution. Three: a ground return whose direction errs as the bound says passes it once in 740.
OBSTACLE_SIGMAS = 3.0

#: The ground plane's slope before a frame's returns constrain it: 0 +- this (one standard deviation), degrees
#: (:func:`fit_ground`).
GROUND_SLOPE_SIGMA_DEG = 10.0
#: How far the ground departs from its fitted plane: rho tan(this) (one standard deviation) at the horizontal
#: distance rho from the anchor, degrees (:class:`GroundPlane`): hills curve away from any plane.
GROUND_DEPARTURE_DEG = 7.5

#: Peaks closer than this many kernel widths (the range resolution) to a stronger one are not returns of their
#: own.
PEAK_SEPARATION_KERNELS = 1.5

#: The leading edge's level (:func:`_leading_edges`), dB below the return's peak.
EDGE_LEVEL_DB = 15.0
#: The direction's level on the leading edge, dB below the return's peak.
DOA_LEVEL_DB = 6.0


@dataclass(frozen=True)
class GroundPlane:
    """The ground model of a frame, scene frame (metres): z = z_0 + c + a (x - x_0) + b (y - y_0) through the
    ``anchor_m`` (x_0, y_0, z_0), with ``coefficients`` (c, a, b) and their (3, 3) ``covariance`` (m^2, and
    the slopes' squares dimensionless); the ground departs from the plane by rho ``departure`` (one standard
    deviation) at the horizontal distance rho from the anchor (a plane is a local model of the terrain)."""

    anchor_m: np.ndarray
    coefficients: np.ndarray
    covariance: np.ndarray
    departure: float = 0.0

    def _rows(self, points_m) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(points_m, dtype=float) - self.anchor_m
        return np.stack([np.ones(q.shape[:-1]), q[..., 0], q[..., 1]], axis=-1), q[..., 2]

    def height_m(self, points_m) -> np.ndarray:
        """Height of ``points_m`` (..., 3) above the plane along the vertical, metres."""
        h, dz = self._rows(points_m)
        return dz - h @ self.coefficients

    def variance_m2(self, points_m) -> np.ndarray:
        """Variance of the ground's height under ``points_m`` (..., 3): the plane's and its departure, m^2."""
        h, _ = self._rows(points_m)
        rho2 = h[..., 1] ** 2 + h[..., 2] ** 2
        return np.einsum("...i,ij,...j->...", h, self.covariance, h) + self.departure**2 * rho2

    @property
    def up(self) -> np.ndarray:
        """(3,) the gradient of the height above the plane, (-a, -b, 1)."""
        return np.array([-self.coefficients[1], -self.coefficients[2], 1.0])

    @property
    def slope_rad(self) -> float:
        return float(np.arctan(np.hypot(self.coefficients[1], self.coefficients[2])))


@dataclass(frozen=True)
class DiscreteReturns:
    """Strong discrete returns of one frame, strongest first.

    Attributes
    ----------
    range_m : (P,) float, metres
        Leading edge of each return from the array's phase centre (the nearest point of an extended return).
    power : (P,) float, element-averaged bin power at the return's peak
    direction_body : (P, 3) float, unit vectors (array frame)
    point_body : (P, 3) float, metres (the array geometry's origin at the origin)
    point_scene : (P, 3) float, metres
    height_above_ground_m : (P,) float
        Metres above the ground plane along the vertical (NaN without a ground estimate).
    target_class : (P,) int, index into RETURN_CLASSES
    snr_db : (P,) float
        The one-source SNR per element and snapshot the direction's bound is taken at (:func:`one_source_snr`).
    crb_azel_rad2 : (P, 2, 2) float
        Deterministic Cramer-Rao bound on (azimuth, elevation) at that SNR, rad^2.
    height_sigma_m : (P,) float
        The height's standard deviation from that bound and from the ground plane's own, metres.
    threshold_m : (P,) float
        The height above the ground the return had to exceed to be an obstacle (:func:`obstacle_test`).
    position_sigma_m : (P,) float
        The point's 3-D standard deviation: the bound's spread across the look direction and the range
        resolution along it, metres.
    ground : GroundPlane or None
    """

    range_m: np.ndarray
    power: np.ndarray
    direction_body: np.ndarray
    point_body: np.ndarray
    point_scene: np.ndarray
    height_above_ground_m: np.ndarray
    target_class: np.ndarray
    snr_db: np.ndarray = None
    crb_azel_rad2: np.ndarray = None
    height_sigma_m: np.ndarray = None
    threshold_m: np.ndarray = None
    position_sigma_m: np.ndarray = None
    ground: GroundPlane | None = None

    @property
    def class_names(self) -> list[str]:
        return [RETURN_CLASSES[i] for i in self.target_class]


def _peaks(p: np.ndarray, min_sep: int, threshold: float, max_peaks: int) -> tuple[np.ndarray, np.ndarray]:
    """The candidates, the local maxima of ``p`` above ``threshold`` with no stronger local maximum within
    ``min_sep - 1`` bins (in range order), and of them the ``max_peaks`` strongest and the ``max_peaks``
    nearest, strongest first: (selected, candidates)."""
    from numpy.lib.stride_tricks import sliding_window_view

    is_max = np.r_[False, (p[1:-1] > p[:-2]) & (p[1:-1] >= p[2:]), False] & (p > threshold)
    w = max(min_sep - 1, 0)
    maxima = np.pad(np.where(is_max, p, -np.inf), w, constant_values=-np.inf)
    cand = np.flatnonzero(is_max & (p >= sliding_window_view(maxima, 2 * w + 1).max(axis=1)))
    keep = np.union1d(cand[np.argsort(-p[cand], kind="stable")[:max_peaks]], cand[:max_peaks])
    return keep[np.argsort(-p[keep], kind="stable")], cand


def _kernel_lead_m(cube: RangeCube, level_db: np.ndarray) -> np.ndarray:
    """How far ahead of its peak the range kernel falls to ``level_db`` (dB below the peak, (P,)), metres."""
    off, k = (np.asarray(v, dtype=float) for v in cube.kernel)
    lead = off <= 0
    off, k_db = off[lead][::-1], 10 * np.log10(np.maximum(k[lead][::-1], 1e-30))  # from the peak backwards
    stop = int(np.argmax(np.diff(k_db) > 0)) + 1 if np.any(np.diff(k_db) > 0) else k_db.size  # the first null
    return -np.interp(-np.asarray(level_db, dtype=float), k_db[:stop][::-1], off[:stop][::-1])


def _skirt_crossing(cube: RangeCube, p_db: np.ndarray, peaks: np.ndarray, valley: np.ndarray,
                    level_db: np.ndarray) -> np.ndarray:
    """(P,) where each peak's leading skirt, walking back from the peak towards its valley, first falls
    ``level_db`` (P,) below the peak, interpolated in dB between bins, metres (the valley when it does not)."""
    n = int(np.max(peaks - valley)) + 1 if peaks.size else 1
    rows = np.arange(peaks.size)
    idx = np.maximum(peaks[:, None] - np.arange(n), valley[:, None])  # (P, n) from the peak back to the valley
    drop = p_db[peaks][:, None] - p_db[idx]
    below = drop >= level_db[:, None]
    j = np.where(below.any(axis=1), np.argmax(below, axis=1), n - 1)
    lo = idx[rows, j]
    hi = np.minimum(lo + 1, peaks)
    d_lo, d_hi = drop[rows, j], p_db[peaks] - p_db[hi]
    t = np.where(d_lo > d_hi, (d_lo - level_db) / np.where(d_lo > d_hi, d_lo - d_hi, 1.0), 0.0)
    return cube.range_m[lo] + np.clip(t, 0.0, 1.0) * cube.bin_m


def _valleys(cube: RangeCube, p: np.ndarray, peaks: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """(P,) the lowest bin before each peak within 3 kernel widths and after the candidate peak before it (the
    bumps of its own rising edge, within a separation of it, are no candidates)."""
    n_back = int(np.ceil(3 * cube.kernel_width_m / cube.bin_m))
    prev_i = np.searchsorted(candidates, peaks, side="left") - 1
    prev = np.where(prev_i >= 0, candidates[np.clip(prev_i, 0, None)], -1)
    lo = np.maximum(peaks - n_back, prev + 1)
    idx = np.clip(lo[:, None] + np.arange(n_back + 1), 0, p.size - 1)
    vals = np.where(idx <= peaks[:, None], p[idx], np.inf)
    return idx[np.arange(peaks.size), np.argmin(vals, axis=1)]


def _leading_edges(cube: RangeCube, p: np.ndarray, peaks: np.ndarray, valley: np.ndarray):
    """(P,) leading-edge range of each peak's return and (P,) the bin its direction is taken at.

    The edge: where the return's leading skirt falls :data:`EDGE_LEVEL_DB` below its peak (or, when the skirt
    does not fall that far before its valley, 3 dB less far than it does), moved on by the distance the range
    kernel itself needs to rise from that level to its peak. A point scatterer is then placed at its peak; an
    extended return, whose peak lies behind its nearest point, where its skirt is: on the nearest scatterers,
    weighted by the kernel's steep leading flank. The direction is taken where the skirt is
    :data:`DOA_LEVEL_DB` below the peak (at most as far), where the bin's scatterers are the nearest too."""
    p_db = 10 * np.log10(np.maximum(p, 1e-300))
    depth = p_db[peaks] - p_db[valley]
    reach = np.maximum(depth - 3.0, 0.5 * depth)  # a level the return's own skirt reaches
    edge_db, doa_db = np.minimum(EDGE_LEVEL_DB, reach), np.minimum(DOA_LEVEL_DB, reach)
    edge = _skirt_crossing(cube, p_db, peaks, valley, edge_db) + _kernel_lead_m(cube, edge_db)
    bins = np.rint((_skirt_crossing(cube, p_db, peaks, valley, doa_db) - cube.range_m[0]) / cube.bin_m)
    return np.minimum(edge, _peak_range_m(cube, p_db, peaks)), np.clip(bins.astype(int), 1, p.size - 2)


def _peak_range_m(cube: RangeCube, p_db: np.ndarray, peaks: np.ndarray) -> np.ndarray:
    """(P,) the peaks' ranges, interpolated by a parabola through the peak bin and its neighbours in dB."""
    pm, pk, pp = (p_db[np.clip(peaks + o, 0, p_db.size - 1)] for o in (-1, 0, 1))
    den = pm - 2 * pk + pp
    off = np.where(den < 0, 0.5 * (pm - pp) / np.where(den < 0, den, -1.0), 0.0)
    return cube.range_m[peaks] + np.clip(off, -0.5, 0.5) * cube.bin_m


def _snapshots(cube: RangeCube, bins: np.ndarray) -> np.ndarray:
    """(P, M, 3 R) complex: each bin and its two neighbours over all ramps (bins kept one from the ends)."""
    b = np.clip(bins, 1, cube.spectra.shape[2] - 2)
    x = cube.spectra[:, :, b[:, None] + np.arange(-1, 2)]  # (M, R, P, 3)
    return np.moveaxis(x, 2, 0).reshape(b.size, cube.spectra.shape[0], 3 * cube.spectra.shape[1])


def independent_snapshots(cube: RangeCube, n_bins: int = 3) -> float:
    """Independent snapshots among ``n_bins`` adjacent bins over all ramps: the ramps times the range cells
    of one kernel width the bins span (at least one). The zero-padded FFT's neighbouring bins lie within a
    kernel width of each other and carry the same noise, so three oversampled bins count as one."""
    cells = float(np.clip(n_bins * cube.bin_m / cube.kernel_width_m, 1.0, n_bins))
    return cube.spectra.shape[1] * cells


def one_source_snr(snapshots: np.ndarray, steering: np.ndarray) -> np.ndarray:
    """Deterministic maximum-likelihood SNR of one source of steering ``a`` (P, M), |a_m| = 1, in the snapshots
    (P, M, N): sigma^2 = tr(P_perp R) / (M - 1) and P = a^H R a / M^2 - sigma^2 / M (R the sample
    covariance, P_perp the projector off a), returned as P / sigma^2 (P,), at least 1e-6. sigma^2 is the
    thermal noise and everything else the bin holds: a return spread over directions (a ring of ground) has a
    low one-source SNR however strong it is."""
    x = np.asarray(snapshots)
    m, n = x.shape[-2], x.shape[-1]
    ax = np.einsum("pm,pmn->pn", steering.conj(), x)
    a_r_a = np.sum(np.abs(ax) ** 2, axis=-1) / n
    total = np.sum(np.abs(x) ** 2, axis=(-2, -1)) / n
    sigma2 = np.maximum((total - a_r_a / m) / (m - 1), 1e-300)
    power = a_r_a / m**2 - sigma2 / m
    return np.maximum(power / sigma2, 1e-6)


def _direction_jacobian(az: np.ndarray, el: np.ndarray) -> np.ndarray:
    """(P, 3, 2): d d / d az and d d / d el of direction_from_azel."""
    ce, se, ca, sa = np.cos(el), np.sin(el), np.cos(az), np.sin(az)
    d_az = np.stack([-ce * sa, ce * ca, np.zeros_like(az)], axis=-1)
    d_el = np.stack([-se * ca, -se * sa, ce], axis=-1)
    return np.stack([d_az, d_el], axis=-1)


def direction_crb(cube: RangeCube, array: ArrayGeometry, bins: np.ndarray, directions: np.ndarray):
    """The one-source SNR (P,) and the deterministic CRB on (azimuth, elevation) (P, 2, 2) rad^2 of returns in
    ``directions`` (P, 3) at range ``bins`` (P,), from their snapshots (:func:`one_source_snr`,
    :func:`independent_snapshots`); elevations are kept short of 90 deg, where azimuth is undefined."""
    az, el = azel_from_direction(directions)
    el = np.minimum(el, np.pi / 2 - 1e-4)
    a = array.steering(directions, cube.carrier_hz, include_pattern=False)
    snr = one_source_snr(_snapshots(cube, bins), a)
    crb = crb_deterministic_azel(array, az[:, None], el[:, None], snr[:, None, None], 1.0,
                                 independent_snapshots(cube))
    return snr, crb


def height_sigma_m(range_m, directions, crb_azel_rad2, rotation, up) -> np.ndarray:
    """(P,) standard deviation of a return's height (the scene-frame gradient ``up`` (3,) of the height) from
    its direction's bound: sqrt(g^T C g), g = r [up . R dd/daz, up . R dd/del], metres."""
    az, el = azel_from_direction(directions)
    jac = _direction_jacobian(az, np.minimum(el, np.pi / 2 - 1e-4))  # (P, 3, 2), array frame
    g = np.asarray(range_m, dtype=float)[:, None] * np.einsum("k,pkj->pj", np.asarray(rotation).T @ up, jac)
    return np.sqrt(np.maximum(np.einsum("pi,pij,pj->p", g, crb_azel_rad2, g), 0.0))


def position_sigma_m(range_m, directions, crb_azel_rad2, range_resolution_m: float) -> np.ndarray:
    """(P,) a return's 3-D position standard deviation: sqrt(r^2 tr(J C J^T) + delta_r^2), J = [dd/daz, dd/del],
    the bound's spread across the look direction and the range resolution along it, metres."""
    az, el = azel_from_direction(directions)
    jac = _direction_jacobian(az, np.minimum(el, np.pi / 2 - 1e-4))
    spread = np.einsum("pki,pij,pkj->p", jac, crb_azel_rad2, jac)
    return np.sqrt(np.asarray(range_m, dtype=float) ** 2 * np.maximum(spread, 0.0) + range_resolution_m**2)


def fit_ground(points_m, range_m, directions, crb_azel_rad2, rotation, anchor_m, range_resolution_m: float,
               sigmas: float = OBSTACLE_SIGMAS, iterations: int = 3) -> GroundPlane:
    """The plane fitted to the frame's ground returns, anchored at the array altimeter's point below the array.

    Weighted least squares of z = z_0 + c + a (x - x_0) + b (y - y_0) over the returns that lie on the current
    plane within their own noise, ``|height_i| <= kappa s_i + delta_r`` (:func:`obstacle_test`'s band on both
    sides), each weighted by 1 / s_i^2, where

        s_i^2 = sigma_i^2 + delta_r^2 / 12 + rho_i^2 tan^2 psi:

    sigma_i the height's deviation from the direction's bound (:func:`height_sigma_m`), delta_r^2 / 12 the
    variance of a range known to within one resolution cell, and rho_i tan psi the ground's departure from a
    plane at the return's horizontal distance rho_i from the anchor (psi = :data:`GROUND_DEPARTURE_DEG`). The
    band leaves the plane's own uncertainty out: a far return with a loose direction (a roof 35 m off, 20 m
    up) could be ground on a steep enough slope, but it must not tilt the plane on its own. The anchor
    ``anchor_m`` (3,) enters as c = 0 +- delta_r / sqrt(12) and the slopes a, b as
    0 +- tan(:data:`GROUND_SLOPE_SIGMA_DEG`), so a frame whose returns do not constrain the slope keeps a
    level plane, and the plane's covariance says how little it knows away from the anchor. Starts level and
    repeats ``iterations`` times (a return enters or leaves as the plane tilts).

    Parameters
    ----------
    points_m : (P, 3) float, the returns' scene points
    range_m, directions, crb_azel_rad2 : (P,), (P, 3), (P, 2, 2): as :class:`DiscreteReturns`
    rotation : (3, 3) float, array frame to scene
    """
    pts = np.asarray(points_m, dtype=float).reshape(-1, 3)
    tau2 = np.tan(np.radians(GROUND_SLOPE_SIGMA_DEG)) ** 2
    range_var = range_resolution_m**2 / 12.0  # a range known to within one resolution cell
    prior = np.diag([1.0 / range_var, 1.0 / tau2, 1.0 / tau2])
    departure = float(np.tan(np.radians(GROUND_DEPARTURE_DEG)))
    plane = GroundPlane(np.asarray(anchor_m, dtype=float), np.zeros(3), np.linalg.inv(prior), departure)
    rho2 = np.sum((pts[:, :2] - plane.anchor_m[:2]) ** 2, axis=1)
    for _ in range(iterations):
        s2 = height_sigma_m(range_m, directions, crb_azel_rad2, rotation, plane.up) ** 2 + range_var \
            + departure**2 * rho2
        ground = np.abs(plane.height_m(pts)) <= sigmas * np.sqrt(s2) + range_resolution_m
        h, dz = plane._rows(pts[ground])
        w = 1.0 / s2[ground]
        cov = np.linalg.inv(prior + np.einsum("p,pi,pj->ij", w, h, h))
        plane = GroundPlane(plane.anchor_m, cov @ (h.T @ (w * dz)), cov, departure)
    return plane


def obstacle_test(points_m, range_m, directions, crb_azel_rad2, rotation, ground: GroundPlane,
                  range_resolution_m: float, sigmas: float = OBSTACLE_SIGMAS):
    """Which returns stand out of the ground by more than their own position uncertainty.

    Return i at range r_i in direction d_i = d(az_i, el_i) (array frame), its scene point x_i, is an obstacle
    when its height above the ground plane z = z_0 + c + a (x - x_0) + b (y - y_0) (:func:`fit_ground`)

        h_i = z_i - z_0 - c - a (x_i - x_0) - b (y_i - y_0)

    exceeds kappa standard deviations plus the range resolution:

        h_i > kappa sqrt(sigma_i^2 + v_i) + delta_r,
        sigma_i = sqrt(g_i^T C_i g_i),   g_i = r_i [u . R dd/daz, u . R dd/del],   u = (-a, -b, 1),

    C_i the deterministic Cramer-Rao bound on (az_i, el_i) (Stoica and Nehorai 1989, 1990;
    :func:`radar.doa.bounds.crb_deterministic_azel`) at the return's one-source SNR (:func:`one_source_snr`)
    and independent snapshot count (:func:`independent_snapshots`), R the array-to-scene rotation, v_i the
    variance of the ground under x_i (the fitted plane's and its departure from a plane,
    :meth:`GroundPlane.variance_m2`), delta_r the range resolution (the range kernel's -3 dB width,
    RangeCube.kernel_width_m: c / 2B widened by the window; a range error moves the point along d_i, its
    height by at most that much) and kappa = ``sigmas`` (:data:`OBSTACLE_SIGMAS`).

    Returns
    -------
    obstacle : (P,) bool
    height_m, sigma_m, threshold_m : (P,) float, metres (sigma_m = sqrt(sigma_i^2 + v_i))
    """
    pts = np.asarray(points_m, dtype=float).reshape(-1, 3)
    sigma = np.sqrt(height_sigma_m(range_m, directions, crb_azel_rad2, rotation, ground.up) ** 2
                    + ground.variance_m2(pts))
    height = ground.height_m(pts)
    threshold = sigmas * sigma + range_resolution_m
    return height > threshold, height, sigma, threshold


def _nearfield_polish(array: ArrayGeometry, en: np.ndarray, d0: np.ndarray, r: float, carrier_hz: float,
                      iters: int = 40) -> np.ndarray:
    """Minimize ||E_n^H a_nf(r d)||^2 over the direction d near d0, a_nf the spherical-wave steering at
    range r from the phase centre (local quadratic fit in two tangent coordinates, shrinking step)."""
    e1 = np.cross(d0, [1.0, 0.0, 0.0] if abs(d0[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d0, e1)
    c = array.phase_centre_m

    def cost(u, v):
        d = d0 + u * e1 + v * e2
        d = d / np.linalg.norm(d)
        a = np.exp(1j * array.exact_phases(c + r * d, carrier_hz))
        a = a / np.linalg.norm(a)
        return float(np.sum(np.abs(en.conj().T @ a) ** 2))

    u = v = 0.0
    h = 0.02
    for _ in range(iters):
        f0 = cost(u, v)
        fu = (cost(u + h, v) - cost(u - h, v)) / (2 * h)
        fv = (cost(u, v + h) - cost(u, v - h)) / (2 * h)
        huu = (cost(u + h, v) - 2 * f0 + cost(u - h, v)) / h**2
        hvv = (cost(u, v + h) - 2 * f0 + cost(u, v - h)) / h**2
        huv = (cost(u + h, v + h) - cost(u + h, v - h) - cost(u - h, v + h) + cost(u - h, v - h)) / (4 * h**2)
        det = huu * hvv - huv**2
        if det > 0 and huu > 0:
            du = -(hvv * fu - huv * fv) / det
            dv = -(huu * fv - huv * fu) / det
        else:
            du, dv = -np.sign(fu) * h, -np.sign(fv) * h
        du, dv = float(np.clip(du, -h, h)), float(np.clip(dv, -h, h))
        if cost(u + du, v + dv) < f0:
            u, v = u + du, v + dv
        else:
            h /= 3
        if h < 1e-8:
            break
    d = d0 + u * e1 + v * e2
    return d / np.linalg.norm(d)


def discrete_returns(cube: RangeCube, array: ArrayGeometry, rotation=None, altitude_m: float | None = None,
                     position_m=(0.0, 0.0, 0.0), method: str = "music", threshold_db: float = 20.0,
                     max_returns: int = 8, near_field: bool = True, hemisphere: str = "lower",
                     ground: GroundPlane | None = None, sigmas: float = OBSTACLE_SIGMAS) -> DiscreteReturns:
    """Strong discrete returns: their leading-edge ranges, directions (MUSIC or ESPRIT), uncertainties and class.

    Parameters
    ----------
    cube : RangeCube
    array : a 2-D array (URA or any planar/3-D geometry); a ULA gives theta only and is refused
    rotation : (3, 3) float, array frame to scene (default level flight heading North, body_to_scene())
    altitude_m : float, optional
        Height of the array's phase centre above the ground below it (default the array altimeter's,
        :func:`radar.imaging.array_altitude`): the anchor of the ground plane fitted to the frame's returns
        (:func:`fit_ground`) unless ``ground`` is given; NaN: no ground, no obstacle.
    position_m : (3,) float, the scene position of the array geometry's origin
    method : {"music", "esprit"}
    threshold_db, max_returns : the peaks (module docstring)
    ground : GroundPlane, optional
        The ground model to class the returns against (:func:`obstacle_test`).
    sigmas : float, kappa of :func:`obstacle_test`
    """
    from radar.doa import esprit_2d, music_2d
    from radar.doa._base import noise_subspace
    from radar.doa.covariance import sample_covariance

    if isinstance(array, ULA):
        raise ConfigError("array: a linear array cannot tell nadir from the rest of the plane across its axis; "
                          "use a 2-D array (URA)")
    if method not in ("music", "esprit"):
        raise ConfigError(f"method: must be 'music' or 'esprit', got {method!r}")
    if method == "esprit" and not isinstance(array, URA):
        raise ConfigError("method: ESPRIT needs a URA")
    rot = body_to_scene() if rotation is None else np.asarray(rotation, dtype=float)
    p = cube.element_power()
    floor = float(noise_floor(p[None])[0, 0])
    min_sep = max(1, int(round(PEAK_SEPARATION_KERNELS * cube.kernel_width_m / cube.bin_m)))
    peaks, candidates = _peaks(p, min_sep, floor * 10 ** (threshold_db / 10), max_returns)
    rng, bins = _leading_edges(cube, p, peaks, _valleys(cube, p, peaks, candidates))
    snaps = _snapshots(cube, bins)
    estimator = music_2d if method == "music" else esprit_2d
    dirs = estimator(snaps, array, 1, hemisphere=hemisphere, return_directions=True)[:, 0] if peaks.size \
        else np.zeros((0, 3))
    if near_field:
        for i in range(peaks.size):  # a handful of returns per frame
            en = noise_subspace(sample_covariance(snaps[i]), 1)
            dirs[i] = _nearfield_polish(array, en, dirs[i], float(rng[i]), cube.carrier_hz)
    point_body = array.phase_centre_m + rng[:, None] * dirs
    point_scene = np.asarray(position_m, dtype=float) + point_body @ rot.T
    snr, crb = direction_crb(cube, array, bins, dirs) if peaks.size else (np.zeros(0), np.zeros((0, 2, 2)))
    res = cube.kernel_width_m
    if ground is None:
        if altitude_m is None:
            altitude_m = array_altitude(cube, array, rot).altitude_m
        if np.isfinite(altitude_m):
            centre = np.asarray(position_m, dtype=float) + rot @ array.phase_centre_m
            ground = fit_ground(point_scene, rng, dirs, crb, rot, centre - [0.0, 0.0, altitude_m], res, sigmas)
    if ground is None:
        nan = np.full(peaks.size, np.nan)
        obst, height, sigma, thr = np.zeros(peaks.size, bool), nan, nan, nan
    else:
        obst, height, sigma, thr = obstacle_test(point_scene, rng, dirs, crb, rot, ground, res, sigmas)
    return DiscreteReturns(rng, p[peaks], dirs, point_body, point_scene, height, obst.astype(np.int64),
                           10 * np.log10(snr), crb, sigma, thr, position_sigma_m(rng, dirs, crb, res), ground)


#: The names radar.imaging re-exports; the obstacle test's parts (fit_ground, obstacle_test, direction_crb, ...)
#: are imported from this module.
__all__ = ["RETURN_CLASSES", "DiscreteReturns", "discrete_returns"]
