"""The ground's inclination under the array (``processing.inclination``): the plane fitted to the directions of
the leading edge's return (radar.imaging.ground_inclination), beside the slope of the facet straight below; and
the plane the array altimeter carries between the frames it fits it on (:class:`GroundPlane`), to make its
range vertical over sloping ground."""

from __future__ import annotations

import collections
import math

import numpy as np

from flightsim.estimators.base import Estimator, Output
from radar.errors import ConfigError
from radar.imaging import ground_inclination

_DOWN = np.array([[0.0, 0.0, -1.0]])


def fit_ground_plane(cube, array, inputs):
    """The frame's plane under the array (radar.imaging.ground_inclination on the array's ``cube``, with the
    attitude estimate and the antenna's position), or None when the frame has no strong return to fit."""
    try:
        return ground_inclination(cube, array, rotation=inputs.r_radar_est, position_m=inputs.antenna_m)
    except ConfigError:
        return None


class GroundPlane:
    """The plane of the ground below, fitted on some frames and carried between them: the terrain does not move
    and the aircraft moves little between fits, while one fit (:func:`fit_ground_plane`, about 0.25 s) costs
    about two frames of the urban landing.

    When to fit: over sloping ground the array's accepted returns lean towards the foot of the perpendicular, so
    the mean of their one-source directions (the horizontal parts, scene frame, over the last
    :attr:`DIRECTIONS_S` seconds, at least :attr:`MIN_DIRECTIONS` frames) leans off nadir; past
    :attr:`TRIGGER_RAD` the plane is fitted, on every frame until one is carried and then every ``every``
    frames (:attr:`EVERY`; 1 when the inclination estimator fits every frame anyway and takes this fit).
    Measured with the 3 x 3 URA: that mean stays under 5.7 deg over level ground (tilted_ground levelled),
    5.3 deg in the urban landing (whose walls lean single frames 13-20 deg off nadir between 45 and 55 m) and
    7.3 deg over the fractal hills; it lies at 10-17 deg over a 15 deg plane and 8-19 deg over a 30 deg one
    (pulled towards boresight by the element pattern). So the level scenes fit no plane and cost nothing more,
    and slopes under about 8 deg may go uncorrected: 1 - cos 8 deg = 1 % of the height.

    What is carried: a fit is kept when it describes its frame's nadir return (over a plane the nadir beam's
    first return lies between the foot, at the fitted distance D, and the point straight below, D / cos slope,
    within ``gate_m``: most fits among the urban landing's roofs and walls fail it) and its slope is at most
    :attr:`MAX_TILT_RAD` (the foot within the nadir beam's reach). The plane is the mean normal of the kept fits
    within :attr:`MAX_SPREAD_RAD` of their median, among the last :attr:`MAX_FITS` taken within half their
    distance D of the aircraft (horizontally): at least :attr:`MIN_FITS` of them and half the fits there, or
    none (fits that disagree are no plane). One fit scatters by about 4 deg over a 30 deg plane, and the fits of
    one scene err together by up to about 1.5 deg (1.8 % of the height at 30 deg). The plane is used when its
    slope is at least :attr:`MIN_TILT_RAD`: below it the vertical differs from the nadir range by under
    1 - cos 5 deg = 0.4 %, and level ground (single fits there reach 6.5 deg, their mean a degree or two) keeps
    the nadir estimate bit for bit."""

    TRIGGER_RAD = math.radians(8.0)
    DIRECTIONS_S = 3.0
    MIN_DIRECTIONS = 8
    EVERY = 2
    MAX_FITS = 32
    MIN_FITS = 2
    MAX_TILT_RAD = math.radians(45.0)
    MAX_SPREAD_RAD = math.radians(12.0)
    MIN_TILT_RAD = math.radians(5.0)

    def __init__(self, frame_dt_s: float, every: int = EVERY):
        self.every = int(every)
        n = max(self.MIN_DIRECTIONS, round(self.DIRECTIONS_S / frame_dt_s))
        self._directions: collections.deque = collections.deque(maxlen=n)
        self._fits: collections.deque = collections.deque(maxlen=self.MAX_FITS)  # (xy (2,), D, normal (3,))
        self._last_fit: int | None = None

    def note_direction(self, direction_scene) -> None:
        """The frame's accepted return's one-source direction (scene frame; NaN: none)."""
        d = np.asarray(direction_scene, dtype=float)
        if np.all(np.isfinite(d)):
            self._directions.append(d[:2])

    def lean_rad(self) -> float:
        """The angle off nadir of the mean of the noted directions (0 with none)."""
        if not self._directions:
            return 0.0
        return math.asin(min(1.0, float(np.linalg.norm(np.mean(self._directions, axis=0)))))

    def wants_fit(self, index: int, xy) -> bool:
        """Whether frame ``index`` at horizontal position ``xy`` should fit the plane."""
        carried = self.normal(xy) is not None
        if self._last_fit is not None and index - self._last_fit < (self.every if carried else 1):
            return False
        return carried or self.lean_rad() >= self.TRIGGER_RAD

    def add(self, index: int, xy, fit, nadir_range_m: float, gate_m: float) -> bool:
        """Frame ``index``'s fit (a PlaneFit, None: none), checked against its nadir range; True when kept."""
        self._last_fit = index
        if fit is None or not np.isfinite(fit.distance_m) or fit.slope_rad > self.MAX_TILT_RAD:
            return False
        dist = float(fit.distance_m)
        if np.isfinite(nadir_range_m) and not (dist - gate_m <= nadir_range_m <= dist / math.cos(fit.slope_rad)
                                               + gate_m):
            return False
        self._fits.append((np.asarray(xy, dtype=float)[:2].copy(), dist, np.asarray(fit.normal, dtype=float)))
        return True

    def normal(self, xy) -> np.ndarray | None:
        """The carried plane's upward unit normal (scene frame) at horizontal position ``xy``, or None (level
        ground, no plane known here, or fits that disagree)."""
        if len(self._fits) < self.MIN_FITS:
            return None
        where, dist, normals = (np.array(c) for c in zip(*self._fits))
        near = normals[np.hypot(*(where - np.asarray(xy, dtype=float)[:2]).T) <= 0.5 * dist]
        if len(near) < self.MIN_FITS:
            return None
        centre = np.median(near[:, :2], axis=0)
        centre = np.array([*centre, math.sqrt(max(1.0 - float(centre @ centre), 0.0))])
        inliers = near[near @ centre >= math.cos(self.MAX_SPREAD_RAD)]
        if len(inliers) < max(self.MIN_FITS, 0.5 * len(near)):
            return None
        mean = inliers.sum(axis=0)
        mean /= np.linalg.norm(mean)
        return mean if math.acos(min(1.0, float(mean[2]))) >= self.MIN_TILT_RAD else None


class Inclination(Estimator):
    """``ground_slope_deg`` (NaN without an array, or when the frame has no strong return to fit) and its truth
    ``ground_slope_true_deg``, the slope of the surface the vertical through the antenna meets first. A frame
    the array altimeter fitted the plane on (its product ``ground_plane_fit``) takes that fit: the same call."""

    name = "inclination"
    flag = "inclination"
    outputs = (
        Output("ground_slope_deg", "deg", "ground inclination under the array (estimate)"),
        Output("ground_slope_true_deg", "deg", "inclination of the surface straight below"),
    )

    def measure(self, inputs) -> dict:
        s = self.setup
        hit = s.caster.cast(inputs.antenna_m[None], _DOWN)
        n_true = np.asarray(hit.normal, float)[0]
        row = {"ground_slope_true_deg": math.degrees(math.acos(min(1.0, abs(float(n_true[2])))))
               if np.isfinite(hit.distance[0]) else math.nan, "ground_slope_deg": math.nan}
        if s.array is not None:
            products = inputs.earlier["array"].products
            fit = (products["ground_plane_fit"] if "ground_plane_fit" in products
                   else fit_ground_plane(products["array_cube"], s.array, inputs))
            if fit is not None:  # None: no strong return to take the inclination from, no estimate this frame
                row["ground_slope_deg"] = math.degrees(fit.slope_rad)
        return row
