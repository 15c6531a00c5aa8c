"""Discrete returns (landing paper Fig. 12): the strong peaks of a frame's range profile, each located in
direction and classified ground or obstacle.

:func:`discrete_returns` -> :class:`DiscreteReturns`, P returns strongest first: the peaks of the
element-averaged range profile (F,) above a threshold over the noise floor, at least two kernel widths
apart; each located in direction by one-source 2-D MUSIC or ESPRIT on its range bin's snapshots (the bin
and its two neighbours over all ramps, (M, 3 R)), then classified by its height above the ground the array
altimeter measured (:data:`RETURN_CLASSES`). Ranges and heights in metres; directions (P, 3) unit vectors
in the body FRD frame; points (P, 3) metres in the body frame (array phase centre at the origin) and in the
East-North-Up scene.

Near-field geometry: the steering vectors of the beams and of the DOA search are plane waves. For a
discrete return at range r (known from its bin) the direction is then polished with the spherical-wave
steering of :meth:`radar.array.ArrayGeometry.near_field_steering` at that range, so returns inside the
far-field distance 2 D^2 / lambda keep their direction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from radar.array import ULA, URA, ArrayGeometry
from radar.errors import ConfigError
from radar.frames import body_to_scene
from radar.imaging.altimeter import array_altitude
from radar.imaging.beams import noise_floor
from radar.imaging.cube import RangeCube

#: Class names of :class:`DiscreteReturns` ``target_class``.
RETURN_CLASSES = ("ground", "obstacle")


@dataclass(frozen=True)
class DiscreteReturns:
    """Strong discrete returns of one frame, strongest first.

    Attributes
    ----------
    range_m : (P,) float, metres
    power : (P,) float, element-averaged bin power
    direction_body : (P, 3) float, unit vectors
    point_body : (P, 3) float, metres (array phase centre at the origin)
    point_scene : (P, 3) float, metres
    height_above_ground_m : (P,) float, metres
    target_class : (P,) int, index into RETURN_CLASSES
    """

    range_m: np.ndarray
    power: np.ndarray
    direction_body: np.ndarray
    point_body: np.ndarray
    point_scene: np.ndarray
    height_above_ground_m: np.ndarray
    target_class: np.ndarray

    @property
    def class_names(self) -> list[str]:
        return [RETURN_CLASSES[i] for i in self.target_class]


def _peaks(p: np.ndarray, min_sep: int, threshold: float, max_peaks: int) -> np.ndarray:
    is_pk = np.r_[False, (p[1:-1] > p[:-2]) & (p[1:-1] >= p[2:]), False] & (p > threshold)
    cand = np.nonzero(is_pk)[0]
    cand = cand[np.argsort(-p[cand])]
    chosen: list[int] = []
    for c in cand:  # a handful of peaks: greedy non-maximum suppression
        if all(abs(c - q) >= min_sep for q in chosen):
            chosen.append(int(c))
        if len(chosen) == max_peaks:
            break
    return np.array(chosen, dtype=int)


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
                     max_returns: int = 8, near_field: bool = True, obstacle_margin_m: float = 1.0,
                     hemisphere: str = "lower") -> DiscreteReturns:
    """Strong discrete returns, their directions (MUSIC or ESPRIT) and their class.

    Peaks of the element-averaged range profile above ``threshold_db`` over the noise floor, at least
    two kernel widths apart; each peak's bin and its two neighbours over all ramps are the snapshots of a
    one-source 2-D DOA estimate; with ``near_field`` the direction is then polished with the
    spherical-wave steering at the peak's range. A return whose point lies more than
    ``obstacle_margin_m`` above the ground (altitude ``altitude_m`` below the array, default the array
    altimeter's) is an obstacle, otherwise ground.

    Parameters
    ----------
    cube : RangeCube
    array : a 2-D array (URA or any planar/3-D geometry); a ULA gives theta only and is refused
    rotation : (3, 3) float, body to scene (default level flight heading North, body_to_scene())
    method : {"music", "esprit"}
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
    if altitude_m is None:
        altitude_m = array_altitude(cube, array, rot).altitude_m
    p = cube.element_power()
    floor = float(noise_floor(p[None])[0, 0])
    min_sep = max(1, int(round(2 * cube.kernel_width_m / cube.bin_m)))
    peaks = _peaks(p, min_sep, floor * 10 ** (threshold_db / 10), max_returns)
    dirs = np.zeros((peaks.size, 3))
    snaps = [cube.snapshots(int(b)) for b in peaks]
    estimator = music_2d if method == "music" else esprit_2d
    # the peaks' snapshots (M, 3 R each: peaks are interior bins) as one batch, each estimated as if alone
    for n_cols in sorted({x.shape[1] for x in snaps}):
        sel = [i for i, x in enumerate(snaps) if x.shape[1] == n_cols]
        batch = np.stack([snaps[i] for i in sel])
        dirs[sel] = estimator(batch, array, 1, hemisphere=hemisphere, return_directions=True)[:, 0]
    if near_field:
        for i, b in enumerate(peaks):  # a handful of returns per frame
            en = noise_subspace(sample_covariance(snaps[i]), 1)
            dirs[i] = _nearfield_polish(array, en, dirs[i], float(cube.range_m[b]), cube.carrier_hz)
    rng = cube.range_m[peaks]
    # interpolated peak ranges
    if peaks.size:
        pm, pk, pp = (10 * np.log10(np.maximum(p[np.clip(peaks + o, 0, p.size - 1)], 1e-300)) for o in (-1, 0, 1))
        den = pm - 2 * pk + pp
        off = np.where(den < 0, 0.5 * (pm - pp) / np.where(den < 0, den, -1.0), 0.0)
        rng = rng + np.clip(off, -0.5, 0.5) * cube.bin_m
    point_body = array.phase_centre_m + rng[:, None] * dirs
    point_scene = np.asarray(position_m, dtype=float) + point_body @ rot.T
    depth = -(point_body @ rot.T)[:, 2]  # below the array, metres
    height = (altitude_m - depth) if np.isfinite(altitude_m) else np.full(peaks.size, np.nan)
    cls = np.where(height > obstacle_margin_m, 1, 0)
    return DiscreteReturns(rng, p[peaks], dirs, point_body, point_scene, height, cls.astype(np.int64))


__all__ = ["RETURN_CLASSES", "DiscreteReturns", "discrete_returns"]
