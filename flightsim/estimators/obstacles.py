"""Obstacle warnings and the terrain map: the array's discrete returns of the frame (radar.imaging.discrete_returns),
each placed in the scene and classed ground or obstacle against the ground plane fitted to the frame's returns,
every ``processing.obstacles_every_n_frames`` frames; the obstacle points tracked across those frames, so that a
warning is logged once, on the first frame of each obstacle's track."""

from __future__ import annotations

import math

import numpy as np

from flightsim.estimators.base import Estimator, Measurement, Output, count, flag
from radar.array import azel_from_direction
from radar.imaging import discrete_returns
from radar.imaging.obstacles import OBSTACLE_SIGMAS

#: A track not continued by a point for this many obstacle searches in a row ends (a module constant, not a
#: [processing] setting): with the search on every frame that is 0.3 s at 10 Hz.
TRACK_MAX_MISSES = 3

_NO_OBSTACLE = {"n_obstacles": 0, "obstacle_range_m": math.nan, "obstacle_azimuth_deg": math.nan,
                "obstacle_elevation_deg": math.nan, "obstacle_height_m": math.nan, "obstacle_valid": False}


class ObstacleTracks:
    """Obstacle points associated across the frames that search (the obstacles are still; the points are in the
    scene frame).

    A point within ``sigmas`` combined standard deviations, kappa sqrt(s_i^2 + s_j^2) (s the points' 3-D
    position deviations, :func:`radar.imaging.obstacles.position_sigma_m`), of one of a track's last points
    continues the track (the nearest such point's); the points of one search that continue no track start
    tracks of their own, a point within that distance of an earlier such point joining its track. A track
    keeps the points of the last search that saw it and ends when ``max_misses`` searches in a row have not.
    """

    def __init__(self, max_misses: int = TRACK_MAX_MISSES, sigmas: float = OBSTACLE_SIGMAS):
        self.max_misses, self.sigmas = max_misses, sigmas
        self._points = np.zeros((0, 3))
        self._sigma = np.zeros(0)
        self._track = np.zeros(0, dtype=np.int64)  # track of each kept point
        self._last_seen: dict[int, int] = {}  # track -> the search that last saw it
        self._search = -1
        self._next_id = 0

    def update(self, points_m, sigma_m) -> tuple[np.ndarray, np.ndarray]:
        """One search's obstacle points (P, 3) and their deviations (P,), metres: (P,) the track of each point
        and (P,) whether that track starts here (every search is handed over, one without obstacles too)."""
        self._search += 1
        pts = np.asarray(points_m, dtype=float).reshape(-1, 3)
        sig = np.asarray(sigma_m, dtype=float).reshape(-1)
        track = np.full(pts.shape[0], -1, dtype=np.int64)
        if self._points.shape[0] and pts.shape[0]:
            dist = np.linalg.norm(pts[:, None] - self._points[None], axis=-1)
            near = dist <= self.sigmas * np.hypot(sig[:, None], self._sigma[None])
            best = np.argmin(np.where(near, dist, np.inf), axis=1)
            track = np.where(near.any(axis=1), self._track[best], -1)
        fresh = track < 0
        track[fresh] = self._new_tracks(pts[fresh], sig[fresh])
        self._last_seen.update(dict.fromkeys(np.unique(track).tolist(), self._search))
        self._last_seen = {t: k for t, k in self._last_seen.items() if self._search - k < self.max_misses}
        keep = ~np.isin(self._track, track) & np.isin(self._track, list(self._last_seen))
        self._points = np.concatenate([self._points[keep], pts])
        self._sigma = np.concatenate([self._sigma[keep], sig])
        self._track = np.concatenate([self._track[keep], track])
        return track, fresh

    def _new_tracks(self, pts: np.ndarray, sig: np.ndarray) -> np.ndarray:
        """Track ids for points that continue none: a point within reach of an earlier one joins its track."""
        if not pts.shape[0]:
            return np.zeros(0, dtype=np.int64)
        reach = np.linalg.norm(pts[:, None] - pts[None], axis=-1) <= self.sigmas * np.hypot(sig[:, None], sig[None])
        leader = np.argmax(reach, axis=1)  # the first point within reach, at worst the point itself
        for _ in range(int(np.ceil(np.log2(pts.shape[0]))) + 1):  # pointer jumping to the first of its chain
            leader = leader[leader]
        roots, ids = np.unique(leader, return_inverse=True)
        self._next_id += roots.size
        return self._next_id - roots.size + ids.reshape(-1)

    @property
    def n_tracks(self) -> int:
        """Tracks alive after the last search."""
        return len(self._last_seen)


class Obstacles(Estimator):
    """``n_obstacles``: the returns the array classes as obstacles (0 without an array, with
    ``processing.obstacles`` off, or between the frames it runs on), and the nearest of them: its range,
    direction (azimuth and elevation in the body frame, docs/conventions.md) and height above the ground
    plane (NaN when there is none, ``obstacle_valid`` False). Each new obstacle track is a WARN event with
    those numbers. Their scene points and the ground's go to the recording (``obstacles``, ``terrain_map``)."""

    name = "obstacles"
    outputs = (
        count("n_obstacles", "obstacles the array reports"),
        Output("obstacle_range_m", "m", "range from the array to the nearest obstacle, its leading edge (null when "
               "none)"),
        Output("obstacle_azimuth_deg", "deg", "the nearest obstacle's azimuth, body frame, from +x towards +y"),
        Output("obstacle_elevation_deg", "deg", "the nearest obstacle's elevation, body frame, towards +z (+90 deg "
               "is body +z, nadir in level flight)"),
        Output("obstacle_height_m", "m", "the nearest obstacle's height above the ground plane fitted to the "
               "frame's returns"),
        flag("obstacle_valid", description="the frame's search found an obstacle"),
    )

    def __init__(self, setup):
        super().__init__(setup)
        self.tracks = ObstacleTracks()

    def measure(self, inputs):
        s, p = self.setup, self.setup.processing
        if s.array is None or not p.obstacles or inputs.index % p.obstacles_every_n_frames:
            return dict(_NO_OBSTACLE)
        array = inputs.earlier["array"].products
        est = array["array_estimate"]
        ok = inputs.earlier["array"].row["agl_array_valid"]
        # the array geometry is placed from the centre of gravity (its element positions include the mount's)
        dr = discrete_returns(array["array_cube"], s.array, rotation=inputs.r_radar_est,
                              altitude_m=est.altitude_m if ok else None,
                              position_m=np.asarray(inputs.state.position_enu_m, float),
                              max_returns=p.max_obstacles, near_field=p.obstacles_near_field)
        obst = np.flatnonzero(dr.target_class == 1)
        products = {"obstacles": dr.point_scene[obst], "terrain_map": dr.point_scene[dr.target_class != 1]}
        if not obst.size:
            self.tracks.update(np.zeros((0, 3)), np.zeros(0))
            return Measurement(dict(_NO_OBSTACLE), products)
        track, started = self.tracks.update(dr.point_scene[obst], dr.position_sigma_m[obst])
        az, el = (np.degrees(a) for a in azel_from_direction(dr.direction_body[obst] @ s.r_mount.T))
        rng, height = dr.range_m[obst], dr.height_above_ground_m[obst]
        i = int(np.argmin(rng))
        row = {"n_obstacles": int(obst.size), "obstacle_range_m": float(rng[i]), "obstacle_azimuth_deg": float(az[i]),
               "obstacle_elevation_deg": float(el[i]), "obstacle_height_m": float(height[i]), "obstacle_valid": True}
        events = []
        for t in np.unique(track[started]).tolist():  # the nearest point of each new track
            j = np.flatnonzero(track == t)[np.argmin(rng[track == t])]
            events.append(("WARN", f"obstacle at {rng[j]:.1f} m, azimuth {az[j]:.0f} deg, elevation {el[j]:.0f} deg "
                                   f"(body), {height[j]:.1f} m above ground"))
        return Measurement(row, products, tuple(events))
