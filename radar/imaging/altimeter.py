"""The array altimeter (landing paper Sec. IV, Fig. 12): the leading edge of the beam steered along true
nadir, and what one antenna of the array measures on its own.

- :func:`array_altitude` -> :class:`AltitudeEstimate`: the first strong return of the beam steered along
  true nadir (pitch and roll from the attitude given from outside, a (3, 3) body-to-scene rotation), or, over
  a sloping plane of known normal, along the foot of the perpendicular with the range made vertical, each
  candidate return checked by its direction (one-source 2-D MUSIC on its peak bin) or, in track mode, by a
  gate about the predicted altitude; measured on up and down ramps separately so that Doppler cancels (and
  gives the radial velocity, m/s, > 0 closing). A surface's edge is refined by a maximum-likelihood fit
  (exponential speckle statistics) of the profile a level plane gives in that beam
  (:func:`flat_surface_profile`, (D,) relative power per unit range), which holds on a single look; a
  point-like return shows as the likelihood gain of a point and surface mixture over the surface alone.
- :func:`single_antenna_range`: the strongest peak or the power centroid of one element's spectrum,
  metres, with no correction for attitude (the uncorrected single antenna the array is compared with).

Ranges and altitudes in metres, one-way; directions in the body FRD frame. The altitude truth and the
Doppler signs: docs/conventions.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from radar.array import ULA, ArrayGeometry
from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError
from radar.frames import body_to_scene, true_nadir_body
from radar.imaging.beams import _taper, beam_profiles, first_return, noise_floor
from radar.imaging.cube import RangeCube


@dataclass(frozen=True)
class AltitudeEstimate:
    """The array altimeter's output: ``altitude_m`` the vertical distance to the ground below (NaN when
    nothing strong was seen), ``range_m`` the steered beam's first-return range, ``discrete`` whether that
    return was point-like, ``nadir_body`` (3,) the steering direction (true nadir, or the foot of the
    perpendicular onto ``ground_normal``), and from a triangle's up and down ramps ``radial_velocity_m_s`` of
    that return along the steering direction (> 0 closing; NaN with ramps of one direction only).
    ``direction_body`` (3,) is the accepted return's one-source direction (NaN where it was not estimated:
    a ULA, or no return); ``ground_normal`` the scene's upward unit normal the range was made vertical with
    (None along nadir, where ``altitude_m`` is ``range_m``)."""

    altitude_m: float
    range_m: float
    discrete: bool
    nadir_body: np.ndarray
    radial_velocity_m_s: float = float("nan")
    direction_body: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    ground_normal: np.ndarray | None = None


def array_altitude(cube: RangeCube, array: ArrayGeometry, rotation=None, taper: str | None = "hann",
                   threshold_db: float = 20.0, min_rho: float = 0.3, nadir_tolerance_rad: float | None = None,
                   max_candidates: int = 10, edge_fit: str = "flat", track_m: float | None = None,
                   track_gate_m: float | None = None, track_tolerance_rad: float | None = None,
                   ground_normal=None, beamformer=None) -> AltitudeEstimate:
    """Leading edge of the first strong return along true nadir (beam steered for pitch and roll), or along the
    foot of the perpendicular onto a sloping ground plane, made vertical.

    The range along the vertical is the altitude above the first surface directly below (the truth
    ``agl_true_m`` of docs/conventions.md). A small array's beam is wide (a 3 x 3 URA's main lobe reaches
    25 deg off nadir), so a strong near obstacle off to the side can be the nadir beam's first return; each
    candidate return is therefore checked: it must arrive through the main lobe (rho >= ``min_rho``) and, for a
    2-D array, its direction (one-source MUSIC on its peak bin) must lie within ``nadir_tolerance_rad``
    of nadir (default half the array's -3 dB beamwidth, at least 3 deg). A rejected return is
    blanked and the search goes on to the next.

    Doppler: an up ramp beats at f_b - f_d and a down ramp at f_b + f_d (docs/conventions.md), so a closing return
    sits f_d / (2 S / c) metres short on up ramps and as much long on down ramps. When the cube holds
    both, the accepted return is measured on each set separately and the two ranges are averaged (the
    Doppler cancels); half their difference gives the radial velocity v_r = c f_d / (2 f_c).

    Surface returns (``edge_fit="flat"``, default): a surface's leading edge is then refined by a
    maximum-likelihood fit of the profile a level plane gives in this beam (:func:`flat_surface_profile`:
    the beam's two-way gain over the ring where the range sphere cuts the plane, weighted 1 / r^3,
    convolved with the window's power kernel) plus the noise floor, under the exponential statistics of
    fully developed speckle: min over (r0, A) of sum_i [ln m_i + y_i / m_i], m_i = A u_i(r0) + N. With
    one look a least-squares step fit is pulled long by the speckle of the first cells (its errors reach
    1.7 m at 100 m, pitched 20 deg, 3 x 3 URA); this fit uses the whole rise of the edge through the
    window's 80 dB skirt, with the right weights for multiplicative noise, and errs 0.24 m RMS on one
    look. ``edge_fit="step"`` keeps the least-squares step of :func:`first_return`. Point returns keep
    the point fit.

    Track gate (``track_m``, the altitude this frame is predicted at from the last ones): next to a wall,
    the wall's returns at 20-40 deg share the ground's leading-edge bin and pull that bin's one-source
    direction past the nadir tolerance although the ground return is in it. A candidate whose range lies
    within ``track_gate_m`` (default two kernel widths) of the track and whose direction lies within
    ``track_tolerance_rad`` (default twice the nadir tolerance) is then accepted: the search of an
    altimeter in track mode. Without a track (the first frame, or after a lost one) only the nadir
    tolerance decides.

    Sloping ground (``ground_normal``, the scene's upward normal n of the plane below, e.g. carried from
    :func:`radar.imaging.fit_plane_model`): the first return of a plane comes from the foot of the
    perpendicular from the antenna a, p = a - D n, at range D, wherever the beam points as long as the foot
    is inside it; along true nadir the range is the point straight below, at D / |n_z|. The vertical distance
    from a to the plane through p with normal n is n . (a - p) / |n_z| = D / |n_z|, so over a plane of slope
    theta (|n_z| = cos theta) the nadir beam's leading edge follows h cos theta while the truth is h. With
    ``ground_normal`` the beam is steered at the foot, f = -n in the body frame, the candidates are checked
    against f as they are against nadir otherwise, ``range_m`` is D and ``altitude_m`` is D / |n_z|;
    ``track_m`` is still an altitude (the gate compares the range with track_m |n_z|), the radial velocity
    is along f, and the flat-surface edge fit, whose plane is perpendicular to the beam's axis, fits the
    sloping plane itself. Why steer at the foot rather than divide the nadir beam's range: over a 30 deg plane the foot
    lies at the edge of a 3 x 3 URA's nadir beam, where speckle makes that beam's leading edge start late in
    some frames (tilted_ground at 30 deg, the true normal given: the nadir range over cos theta errs +1.8 %
    on average, median -0.4 %, 9 % RMS; steered at the foot +0.4 %, 2.8 % RMS). Nor the return's own
    direction, h = R / cos alpha with alpha its one-source direction off nadir: the leading-edge bin holds a
    disc of directions about the foot (angular radius sqrt(2 w / R) for a kernel width w, 15 deg at 35 m),
    weighted towards boresight by the element pattern: over a 30 deg plane alpha scatters by 10 deg about a
    mean 4-5 deg short of the foot's, so h = R / cos alpha errs 11 % RMS per frame on the leading-edge bin
    (mean -0.3 % on that run, by the cancelling of large errors) and -7 % on average on the peak bin.
    Only n's inclination enters the conversion: d(1/cos theta)/d theta = tan theta / cos theta, 0.67 per
    radian at 30 deg, so a 1 deg error in the slope there is a 1.2 % error in the altitude. Without it the
    altitude is the nadir range, bit for bit.

    Interference (``beamformer``, a :class:`radar.imaging.adaptive.AdaptiveBeamformer` of the frame): every
    beam of the search is the adaptive one (MVDR or LCMV: the conventional beam's response toward the beam's
    axis, nulls toward the interferers of the frame's covariance), and the snapshots of a candidate's peak bin
    are projected off the interference subspace before its direction is checked (the interferer would
    otherwise be the bin's one source). The flat-surface edge fit keeps the conventional beam's model
    profile: near its axis, where the leading edge lies, the adaptive beam's response is the conventional
    one's (LCMV holds its slope there too).
    """
    from radar.doa import music_2d

    if edge_fit not in ("flat", "step"):
        raise ConfigError(f"edge_fit: must be 'flat' or 'step', got {edge_fit!r}")

    rot = body_to_scene() if rotation is None else np.asarray(rotation, dtype=float)
    normal = None
    if ground_normal is None:
        nadir = true_nadir_body(rot)
    else:
        normal = np.asarray(ground_normal, dtype=float)
        normal = normal / np.linalg.norm(normal) * (1.0 if normal[2] >= 0 else -1.0)
        if normal[2] < 1e-3:
            raise ConfigError(f"ground_normal: a ground plane's normal must point up, got {ground_normal!r}")
        nadir = rot.T @ -normal  # the foot of the perpendicular, body frame: the beam's axis from here on
        if track_m is not None:
            track_m = track_m * normal[2]  # the foot's range where the track predicts the altitude
    power, rho = beam_profiles(cube, array, nadir[None], taper, beamformer=beamformer)
    floor = noise_floor(power)
    check_doa = not isinstance(array, ULA) and array.n_elements >= 3
    if nadir_tolerance_rad is None:
        try:
            bw = array.beamwidth_cut_rad(-3.0, steer_direction=nadir)
        except ConfigError:
            bw = np.radians(60.0)
        nadir_tolerance_rad = max(bw / 2, np.radians(3.0))
    tracking = track_m is not None and np.isfinite(track_m)
    if tracking:
        gate = 2.0 * cube.kernel_width_m if track_gate_m is None else float(track_gate_m)
        track_tol = 2.0 * nadir_tolerance_rad if track_tolerance_rad is None else float(track_tolerance_rad)
    p = power.copy()
    half = int(np.ceil(2 * cube.kernel_width_m / cube.bin_m))
    for _ in range(max_candidates):
        rng, disc, peak = first_return(p, cube.range_m, rho, threshold_db, min_rho, cube.kernel_width_m, floor,
                                       cube.kernel)
        if peak[0] < 0:
            break
        accept = True
        d = np.full(3, np.nan)
        if check_doa:
            snaps = cube.snapshots(int(peak[0]))
            if beamformer is not None:
                snaps = beamformer.project(snaps)
            d = music_2d(snaps, array, 1, return_directions=True)[0]
            off = float(np.arccos(np.clip(d @ nadir, -1, 1)))
            accept = off <= nadir_tolerance_rad or (tracking and abs(rng[0] - track_m) <= gate and off <= track_tol)
        if accept:
            est = _doppler_split(cube, array, nadir, taper, threshold_db, min_rho, floor, rng[0], disc[0],
                                 int(peak[0]), p[0] > 0, edge_fit == "flat", beamformer)
            if normal is None:
                return replace(est, direction_body=d)
            return replace(est, altitude_m=est.range_m / normal[2], direction_body=d, ground_normal=normal)
        lo, hi = max(0, peak[0] - half), peak[0] + half + 1
        p[0, lo:hi] = 0.0
    return AltitudeEstimate(float("nan"), float("nan"), False, nadir, ground_normal=normal)


def _doppler_split(cube, array, nadir, taper, threshold_db, min_rho, floor, rng, disc, peak,
                   not_rejected, flat_fit: bool = False, beamformer=None) -> AltitudeEstimate:
    """Re-measure the accepted return on up and on down ramps and average (see :func:`array_altitude`);
    only bins near it that no rejected return blanked take part. A surface edge is refined by the
    flat-surface likelihood fit when ``flat_fit``."""
    sign = cube.ramp_sign
    split = sign is not None and np.any(sign > 0) and np.any(sign < 0)
    kw = int(np.ceil(cube.kernel_width_m / cube.bin_m))
    lo, hi = max(0, peak - 4 * kw), peak + 2 * kw + 1
    shape = None
    kinds = []
    if flat_fit:
        def shape(r0, delta):
            return flat_surface_profile(array, cube.carrier_hz, nadir, r0, delta, taper)

    def refine(pw, r, point_fit):
        # a point-like component (a discrete scatterer, or a smooth surface's specular spike) shows as a
        # log-likelihood gain of the mixture far above what speckle alone gives (under 25 in 48 one-look
        # frames at 100 m; 80-100 with a specular spike of |Gamma| = 1): the LS point fit is then the
        # more precise range, or the mixture's if the LS fit saw a surface; otherwise the flat surface's.
        if shape is None or not np.isfinite(r):
            return r
        r_flat, r_mix, gain = _flat_edge_fit(pw, cube, r, float(np.ravel(floor)[0]), shape, not_rejected)
        if not np.isfinite(gain):
            return r
        point = gain > _POINT_LIKELIHOOD_GAIN
        kinds.append(point)
        if point:
            return r if point_fit else r_mix
        return r_flat

    if not split:
        r = rng
        if shape is not None:
            r = refine(beam_profiles(cube, array, nadir[None], taper, beamformer=beamformer)[0][0], rng, disc)
        return AltitudeEstimate(float(r), float(r), bool(kinds[0]) if kinds else bool(disc), nadir)
    ranges = []
    for ramps in (sign > 0, sign < 0):
        pw, rh = beam_profiles(cube, array, nadir[None], taper, ramps=ramps, beamformer=beamformer)
        mask = np.zeros_like(pw)
        mask[:, lo:hi] = 1.0
        mask[:, ~not_rejected] = 0.0
        r, dsc, pk = first_return(pw * mask, cube.range_m, rh, threshold_db, min_rho, cube.kernel_width_m, floor,
                                  cube.kernel)
        ranges.append(refine(pw[0], r[0], dsc[0]) if pk[0] >= 0 else np.nan)
    r_up, r_down = ranges
    if not (np.isfinite(r_up) and np.isfinite(r_down)):
        kinds.clear()
        if shape is not None:
            rng = refine(beam_profiles(cube, array, nadir[None], taper, beamformer=beamformer)[0][0], rng, disc)
        return AltitudeEstimate(float(rng), float(rng), bool(kinds[0]) if kinds else bool(disc), nadir)
    mean = 0.5 * (r_up + r_down)
    f_d = 0.5 * (r_down - r_up) * cube.beat_hz_per_m
    v_r = f_d * SPEED_OF_LIGHT_M_S / (2 * cube.carrier_hz)
    is_point = bool(all(kinds)) if kinds else bool(disc)
    return AltitudeEstimate(float(mean), float(mean), is_point, nadir, float(v_r))


#: Log-likelihood gain of a point component over a flat diffuse surface above which an altitude return is
#: taken as point-like (see :func:`_doppler_split`).
_POINT_LIKELIHOOD_GAIN = 40.0


def flat_surface_profile(array: ArrayGeometry, carrier_hz: float, axis_body, r0_m: float, delta_m,
                         taper: str | None = "hann", n_azimuth: int = 48) -> np.ndarray:
    """Expected power profile of a uniform (constant sigma0) plane perpendicular to ``axis_body`` at
    distance ``r0_m``, seen by the beam steered along ``axis_body``, before the range kernel.

    The range sphere r = r0 + delta cuts the plane in a ring at psi = arccos(r0 / r) about the axis;
    its area per unit range is 2 pi r (plane: rho d rho = r dr) and each scatterer returns
    G_tx G_rx sigma0 dA / r^4 (radar equation), so the profile is
    s(delta) = r^-3 mean_phi [G(d)^2 |w^H a(d)|^2], d on the ring, w the beam's weights (|w| = 1,
    ``taper``), a(d) the plane-wave steering without pattern and G the array's element pattern (the
    transmitter has the elements' pattern, as in :func:`radar.scenes.plane_scatterer_paths`).

    Parameters
    ----------
    array : ArrayGeometry
    carrier_hz : float, Hz (the cube's ``carrier_hz``)
    axis_body : (3,) float, the plane's foot direction (and the beam's), body frame
    r0_m : float, metres, distance to the plane
    delta_m : (D,) float, metres, ranges beyond r0 (>= 0)
    taper : None or "hann"
    n_azimuth : int, samples around the ring

    Returns
    -------
    (D,) float, relative power per unit range
    """
    ax = np.asarray(axis_body, dtype=float)
    ax = ax / np.linalg.norm(ax)
    e1 = np.cross(ax, [1.0, 0.0, 0.0] if abs(ax[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(ax, e1)
    r = r0_m + np.asarray(delta_m, dtype=float)
    psi = np.arccos(np.clip(r0_m / r, -1.0, 1.0))
    phi = 2 * np.pi * np.arange(n_azimuth) / n_azimuth
    ring = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2  # (A, 3)
    d = np.cos(psi)[:, None, None] * ax + np.sin(psi)[:, None, None] * ring[None]  # (D, A, 3)
    w = array.steering(ax, carrier_hz=carrier_hz, include_pattern=False) * _taper(array, taper)
    w = w / np.linalg.norm(w)
    a = array.steering(d, carrier_hz=carrier_hz, include_pattern=False)
    g = array.element_pattern.gain_direction(d)
    return np.mean(np.abs(a @ w.conj()) ** 2 * g**2, axis=1) / r**3


def _flat_edge_fit(power, cube: RangeCube, r_guess: float, floor: float, shape, valid=None,
                   before_kernels: float = 4.0, after_m: float = 6.0, span_m: float = 2.0):
    """Maximum-likelihood leading edge of a return (see :func:`array_altitude`): bins from
    ``before_kernels`` kernel widths before the guess to ``after_m`` after it, candidates r0 within
    ``span_m`` of the guess (step bin / 4, then a parabola), amplitude on a log grid about its
    least-squares value; exponential (speckle) likelihood with the noise floor added. The model is
    A [(1 - beta) (K * s)(r - r0) + beta K(r - r0)] (each shape of unit peak, beta on a grid in [0, 1]):
    a flat diffuse surface, a point, or a smooth surface's specular spike on its diffuse return.
    Returns (r0 of the flat surface alone, r0 of the best mixture, the log-likelihood gain of the
    mixture over the flat surface), the gain NaN when too few bins."""
    p = np.asarray(power, dtype=float)
    rm = cube.range_m
    sel = (rm >= r_guess - before_kernels * cube.kernel_width_m - span_m) & (rm <= r_guess + after_m)
    if valid is not None:
        sel &= np.asarray(valid, dtype=bool).ravel()
    if np.count_nonzero(sel) < 8:
        return float(r_guess), float(r_guess), float("nan")
    y, r = p[sel], rm[sel]
    dd = cube.bin_m / 2
    delta = np.arange(0.0, after_m + span_m + 8 * cube.kernel_width_m, dd)
    s = shape(r_guess, delta)
    cand = r_guess + np.arange(-span_m, span_m + 1e-9, cube.bin_m / 4)
    k_off, k_pow = cube.kernel
    u_flat = np.interp(r[None, :, None] - cand[:, None, None] - delta[None, None, :], k_off, k_pow,
                       left=0.0, right=0.0) @ s * dd  # (H, W)
    u_point = np.interp(r[None, :] - cand[:, None], k_off, k_pow, left=0.0, right=0.0)
    fac = np.exp(np.linspace(np.log(0.2), np.log(5.0), 61))
    # u = (1 - beta) flat + beta point, each of unit peak: beta = 1 a point, 0 a diffuse surface, between
    # a smooth surface's specular spike on its diffuse return (both start at the foot)
    u_flat = u_flat / np.maximum(u_flat.max(axis=1, keepdims=True), 1e-300)
    beta = np.linspace(0.0, 1.0, 11)
    u = (1 - beta)[None, :, None] * u_flat[:, None, :] + beta[None, :, None] * u_point[:, None, :]  # (H, B, W)
    a_ls = np.sum(u * (y - floor), axis=-1) / np.maximum(np.sum(u * u, axis=-1), 1e-300)  # (H, B)
    m = (np.maximum(a_ls, 1e-300)[..., None, None] * fac[None, None, :, None] * u[:, :, None, :]
         + max(floor, 1e-300))  # (H, B, A, W)
    nll = np.sum(np.log(m) + y / m, axis=-1).min(axis=2)  # (H, B)
    out = []
    for cost in (nll[:, 0], nll.min(axis=1)):  # the flat surface alone, the best mixture
        i = int(np.argmin(cost))
        r0 = cand[i]
        if 0 < i < cand.size - 1:
            l0, l1, l2 = cost[i - 1:i + 2]
            den = l0 - 2 * l1 + l2
            r0 += (np.clip(0.5 * (l0 - l2) / den, -1.0, 1.0) if den > 0 else 0.0) * (cand[1] - cand[0])
        out.append(float(r0))
    return out[0], out[1], float(nll[:, 0].min() - nll.min())


def single_antenna_range(cube: RangeCube, element: int = 0, method: str = "peak") -> float:
    """What one antenna of the array measures on its own: the range of the strongest return of its
    spectrum ("peak", the FFT altimeter) or its power-weighted centroid over the bins within 10 dB of
    the peak ("centroid"), metres. No correction for attitude (the 'uncorrected single antenna')."""
    p = np.mean(np.abs(cube.spectra[element]) ** 2, axis=0)
    i = int(np.argmax(p))
    if method == "peak":
        if 0 < i < p.size - 1:
            l0, l1, l2 = 10 * np.log10(p[i - 1:i + 2])
            den = l0 - 2 * l1 + l2
            off = 0.5 * (l0 - l2) / den if den < 0 else 0.0
            return float(cube.range_m[i] + np.clip(off, -0.5, 0.5) * cube.bin_m)
        return float(cube.range_m[i])
    if method == "centroid":
        sel = p >= p[i] / 10
        return float(np.sum(p[sel] * cube.range_m[sel]) / np.sum(p[sel]))
    raise ConfigError(f"method: must be 'peak' or 'centroid', got {method!r}")


__all__ = ["AltitudeEstimate", "array_altitude", "flat_surface_profile", "single_antenna_range"]
