"""Digital beams on a range cube (landing paper Fig. 4's sweep): beam range profiles, the noise floor, the
first strong return of a profile, and the 3-D points of a beam sweep.

- :func:`beam_profiles`: a digital beam steered to each of G look directions (G, 3), body frame; per
  direction the range profile of the beam's output power, (G, F), and its *directivity ratio* rho, (G, F):
  beam power over the total power the array receives in that bin, 1 for a lone scatterer on the beam axis,
  about the sidelobe level for a return leaking in from elsewhere. Plane-wave steering without the element
  pattern, with an optional Hann taper across the aperture; the beams of at most four directions are kept
  on their cube, read-only.
- :func:`noise_floor`: a low quantile of each profile's bins, (..., F) -> (..., 1).
- :func:`first_return`: the range (metres) of the first strong return of each profile (strong: above the
  threshold and arriving through the main lobe, rho >= ``min_rho``), from a least-squares fit of the two
  shapes a return can have: a point scatterer, A K(r - r0), K the window's power response, and the edge of a
  surface, A C(r - r0), C the cumulative of K (the expected profile of uniform scatterers starting at r0).
  The point fit must be clearly better (residual under a quarter) to win, because speckle makes a surface's
  edge ragged.
- :func:`look_directions`, :func:`beam_sweep`, :class:`SweepPoints`: look directions on a grid within a cone
  and, per direction, the first return as a 3-D point (G, 3) in the scene frame, metres.

Frames: look directions in the body FRD frame of the array; points in the East-North-Up scene through the
(3, 3) body-to-scene rotation (:func:`radar.frames.body_to_scene`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import windows

from radar.array import ULA, URA, ArrayGeometry
from radar.errors import ConfigError
from radar.frames import body_to_scene
from radar.imaging.cube import RangeCube


def _taper(array: ArrayGeometry, taper: str | None) -> np.ndarray:
    m = array.n_elements
    if taper is None or taper == "none":
        return np.ones(m)
    if taper == "hann":
        if isinstance(array, URA):
            return np.outer(windows.hann(array.nx + 2)[1:-1], windows.hann(array.ny + 2)[1:-1]).ravel()
        if isinstance(array, ULA):
            return windows.hann(m + 2)[1:-1]
        r = np.linalg.norm(array.relative_positions_m, axis=1)
        return 0.5 + 0.5 * np.cos(np.pi * r / (r.max() * 1.5 + 1e-12))
    raise ConfigError(f"taper: must be None or 'hann', got {taper!r}")


#: Beam sets of at most this many directions are kept on their cube (:func:`beam_profiles`).
_BEAM_CACHE_MAX_BEAMS = 4


def beam_profiles(cube: RangeCube, array: ArrayGeometry, directions, taper: str | None = "hann", ramps=None,
                  beamformer=None):
    """Range profiles of beams steered to ``directions``.

    Parameters
    ----------
    cube : RangeCube
    array : ArrayGeometry matching the cube's elements
    directions : (G, 3) float, body frame
    taper : None or "hann"
        Amplitude taper across the aperture (lower sidelobes, wider beam).
    ramps : (R,) bool, optional
        Average over these ramps only (e.g. the up ramps); default all.
    beamformer : radar.imaging.adaptive.AdaptiveBeamformer, optional
        Adaptive (MVDR, LCMV) weights instead of the conventional steered beam: the same response toward
        each look direction, nulls toward the interference of the frame's covariance.

    Returns
    -------
    power : (G, F) float
        Mean over ramps of |w^H x|^2 with |w| = 1, the beam's output power per bin.
    rho : (G, F) float
        power / (mean over ramps of |x|^2): 1 for a lone scatterer on the beam axis (untapered; an adaptive
        beam has the conventional one's response there, so its rho too, the total then taken without the
        interference its covariance found, ``beamformer.project``).
        For at most four directions both are kept on the cube and returned read-only (copy to modify).
    """
    if array.n_elements != cube.n_elements:
        raise ConfigError(f"array: {array.n_elements} elements, the cube has {cube.n_elements}")
    d = np.atleast_2d(np.asarray(directions, dtype=float))
    # a frame asks for the same few beams more than once (the nadir beam: the runner's threshold, the
    # altimeter, the range-time row): those are kept on the cube, read-only, like its total power
    key = None
    if d.shape[0] <= _BEAM_CACHE_MAX_BEAMS:
        key = (id(array), id(beamformer), d.tobytes(), d.shape, taper,
               None if ramps is None else np.asarray(ramps, bool).tobytes())
        cache = cube.__dict__.get("_beam_cache")
        if cache is None:
            cache = {}
            object.__setattr__(cube, "_beam_cache", cache)
        hit = cache.get(key)
        if hit is not None and hit[0] is array and hit[3] is beamformer:
            return hit[1], hit[2]
    if beamformer is None:
        a = array.steering(d, carrier_hz=cube.carrier_hz, include_pattern=False)
        w = a * _taper(array, taper)
        w = w / np.linalg.norm(w, axis=-1, keepdims=True)
    else:
        w = beamformer.weights(array, d, cube.carrier_hz, taper)
    spectra = cube.spectra if ramps is None else cube.spectra[:, np.asarray(ramps, dtype=bool)]
    y = np.einsum("gm,mrf->grf", w.conj(), spectra)
    power = np.mean(np.abs(y) ** 2, axis=1)
    if beamformer is None or not beamformer.interference_basis.shape[1]:
        total = cube.ramp_mean_total_power(ramps)
    else:  # the power the array receives but for the interference the beams null
        total = np.mean(np.sum(np.abs(beamformer.project(spectra)) ** 2, axis=0), axis=0)
    rho = power / np.maximum(total, np.finfo(float).tiny)
    if key is not None:
        power.setflags(write=False)
        rho.setflags(write=False)
        if len(cache) >= 32:
            cache.clear()
        cache[key] = (array, power, rho, beamformer)
    return power, rho


def noise_floor(power: np.ndarray, quantile: float = 0.2) -> np.ndarray:
    """Noise floor estimate per profile: a low quantile of the bins, (..., F) -> (..., 1)."""
    return np.quantile(power, quantile, axis=-1, keepdims=True)


def first_return(power, range_m, rho=None, threshold_db: float = 15.0, min_rho: float = 0.3,
                 kernel_width_m: float = 1.0, floor=None, kernel=None):
    """Range of the first strong return of each profile.

    Parameters
    ----------
    power : (G, F) float
    range_m : (F,) float, metres
    rho : (G, F) float, optional
        Directivity ratio; bins with rho < ``min_rho`` are sidelobe leakage and never start a return.
    threshold_db : float
        Strong: at least this far above the noise floor, dB.
    kernel_width_m : float
        The range kernel's -3 dB width, metres: sets the search and fit windows.
    floor : (G, 1) float, optional
        Noise floor; default :func:`noise_floor`.
    kernel : (offsets_m, power), optional
        The range kernel (:attr:`RangeCube.kernel`). With it the return's range comes from a
        least-squares fit of a point response A K(r - r0) and of a surface edge A C(r - r0) (C the
        cumulative kernel: the expected profile of uniform scatterers starting at r0) to the bins around
        its rising edge, whichever fits better; without it, the interpolated peak.

    Returns
    -------
    range_m : (G,) float, metres (NaN where no strong return)
    discrete : (G,) bool, the point fit won (the return is a discrete scatterer)
    peak_index : (G,) int, bin of the return's peak (-1 where none)
    """
    p = np.atleast_2d(np.asarray(power, dtype=float))
    g, f = p.shape
    fl = noise_floor(p) if floor is None else np.asarray(floor, dtype=float).reshape(-1, 1)
    strong = p > fl * 10 ** (threshold_db / 10)
    if rho is not None:
        strong &= np.atleast_2d(rho) >= min_rho
    out = np.full(g, np.nan)
    discrete = np.zeros(g, dtype=bool)
    peak_index = np.full(g, -1, dtype=np.int64)
    step = range_m[1] - range_m[0]
    has = strong.any(axis=1)
    start = np.argmax(strong, axis=1)
    rows = np.nonzero(has)[0]
    if rows.size == 0:
        return out, discrete, peak_index
    # first local maximum at or after the start (within 6 kernel widths)
    span = int(np.ceil(6 * kernel_width_m / step))
    idx = np.clip(start[rows, None] + np.arange(span)[None, :], 0, f - 1)
    seg = p[rows[:, None], idx]
    rising = np.diff(seg, axis=1) > 0
    stop = np.argmax(~rising, axis=1)
    peak = idx[np.arange(rows.size), stop]
    pk = p[rows, peak]
    pm = p[rows, np.clip(peak - 1, 0, f - 1)]
    pp = p[rows, np.clip(peak + 1, 0, f - 1)]
    l0, l1, l2 = (10 * np.log10(np.maximum(v, 1e-300)) for v in (pm, pk, pp))
    den = l0 - 2 * l1 + l2
    off = np.where(den < 0, 0.5 * (l0 - l2) / np.where(den < 0, den, -1.0), 0.0)
    peak_range = range_m[peak] + np.clip(off, -0.5, 0.5) * step
    if kernel is None:
        out[rows] = peak_range
        discrete[rows] = True
        peak_index[rows] = peak
        return out, discrete, peak_index
    # fit a point (A K(r - r0)) and a surface edge (A C(r - r0)) to the bins from 3 kernel widths before
    # the peak to one after it; the better fit names the kind of return and gives r0
    k_off, k_pow = (np.asarray(v, dtype=float) for v in kernel)
    k_cum = np.cumsum(k_pow)
    k_cum /= k_cum[-1]
    nb_lo = int(np.ceil(3 * kernel_width_m / step))
    nb_hi = int(np.ceil(1 * kernel_width_m / step))
    win = np.clip(peak[:, None] + np.arange(-nb_lo, nb_hi + 1)[None, :], 0, f - 1)  # (P, W)
    # bins before the return's start (minus one kernel width) belong to something else: left out
    first_ok = start[rows] - int(np.ceil(kernel_width_m / step))
    inside = win >= first_ok[:, None]
    y_all = np.where(inside, p[rows[:, None], win], 0.0)
    r_all = range_m[win]
    offsets = np.arange(-2.5 * kernel_width_m, 0.5 * kernel_width_m + 1e-9, step / 8)
    fit_r = {"point": np.empty(rows.size), "edge": np.empty(rows.size)}
    fit_res = {"point": np.empty(rows.size), "edge": np.empty(rows.size)}
    for c0 in range(0, rows.size, 32):  # chunks of profiles bound the (P, H, W) work arrays
        sl = slice(c0, c0 + 32)
        y, r_win = y_all[sl], r_all[sl]
        cand = peak_range[sl, None] + offsets[None, :]
        dr = r_win[:, None, :] - cand[:, :, None]  # (P, H, W)
        for name, table in (("point", k_pow), ("edge", k_cum)):
            mdl = np.interp(dr, k_off, table, left=0.0, right=0.0 if name == "point" else 1.0)
            mdl = mdl * inside[sl, None, :]
            num = np.sum(mdl * y[:, None, :], axis=-1)
            amp = num / np.maximum(np.sum(mdl * mdl, axis=-1), 1e-300)
            res = np.sum(y[:, None, :] ** 2, axis=-1) - amp * num
            j = np.argmin(res, axis=1)
            ar = np.arange(y.shape[0])
            fit_r[name][sl] = cand[ar, j]
            fit_res[name][sl] = res[ar, j]
    best = {k: (fit_r[k], fit_res[k]) for k in fit_r}
    # speckle makes a surface's edge ragged: call a return a point only when it fits clearly better
    is_point = best["point"][1] <= 0.25 * best["edge"][1]
    out[rows] = np.where(is_point, best["point"][0], best["edge"][0])
    discrete[rows] = is_point
    peak_index[rows] = peak
    return out, discrete, peak_index


@dataclass(frozen=True)
class SweepPoints:
    """3-D points of a digital beam sweep: per look direction (G,) the first-return ``range_m``,
    ``direction_body`` (G, 3), ``point_scene`` (G, 3) metres (NaN where nothing strong) and ``discrete``."""

    range_m: np.ndarray
    direction_body: np.ndarray
    point_scene: np.ndarray
    discrete: np.ndarray


def look_directions(max_off_axis_rad: float, step_rad: float, axis=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Look directions on a square grid of tangent-plane offsets (step ``step_rad``) within a cone of
    half-angle ``max_off_axis_rad`` about ``axis``, symmetric about it: (G, 3) float."""
    ax = np.asarray(axis, dtype=float)
    ax = ax / np.linalg.norm(ax)
    e1 = np.cross(ax, [1.0, 0.0, 0.0] if abs(ax[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(ax, e1)
    t = np.tan(max_off_axis_rad)
    n = int(np.floor(t / np.tan(step_rad)))
    g = np.arange(-n, n + 1) * np.tan(step_rad)
    u, v = np.meshgrid(g, g, indexing="ij")
    keep = u**2 + v**2 <= t**2
    d = ax + u[keep, None] * e1 + v[keep, None] * e2
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def beam_sweep(cube: RangeCube, array: ArrayGeometry, directions_body, rotation=None,
               position_m=(0.0, 0.0, 0.0), taper: str | None = "hann", threshold_db: float = 20.0,
               min_rho: float = 0.3) -> SweepPoints:
    """Digital beam sweep (Fig. 4): for each look direction the first strong return gives a 3-D point,
    turned into the scene frame with the attitude ``rotation`` (body to scene) and ``position_m``."""
    rot = body_to_scene() if rotation is None else np.asarray(rotation, dtype=float)
    d = np.atleast_2d(np.asarray(directions_body, dtype=float))
    power, rho = beam_profiles(cube, array, d, taper)
    rng, disc, _ = first_return(power, cube.range_m, rho, threshold_db, min_rho, cube.kernel_width_m,
                                 kernel=cube.kernel)
    pts = np.asarray(position_m, dtype=float) + (array.phase_centre_m + rng[:, None] * d) @ rot.T
    return SweepPoints(rng, d, pts, disc)


__all__ = ["SweepPoints", "beam_profiles", "beam_sweep", "first_return", "look_directions", "noise_floor"]
