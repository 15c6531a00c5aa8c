"""Collision and clearance of the aircraft against the scene, with python-fcl.

The scene is one FCL BVH model (so every contact names its triangle, hence its object and material). The
aircraft is an airframe (a box or a mesh, body frame) and landing-gear points (small spheres of radius
``gear_radius_m`` at body-frame positions). At a pose (position in the scene frame, body-to-scene
rotation) :meth:`CollisionWorld.contact` says whether and what it touches (touchdown when only gear
touches, crash when the airframe does) and :meth:`CollisionWorld.clearance` gives the minimum distance of
every part to the scene with the nearest scene point.

Body frame is JSBSim's FRD (x forward, y right, z down); the scene frame is East-North-Up.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import fcl
import numpy as np
import trimesh

from terrain.errors import TerrainError
from terrain.ray_fcl import bvh_object
from terrain.rays import RayCaster
from terrain.scene import clean_mesh

#: Distance at or below which a part counts as touching (FCL reports touching spheres as ~1e-300).
CONTACT_TOLERANCE_M = 1e-9


@dataclass(frozen=True)
class Airframe:
    """The aircraft's collision geometry in the body frame (FRD, metres, origin at the reference point).

    Attributes
    ----------
    box_m : (3,) float or None
        Airframe box lengths (x, y, z), centred on ``box_center_m``; ignored when ``mesh`` is given.
    gear_points_m : (n, 3) float
        Landing-gear contact points.
    mesh : trimesh.Trimesh or None
        Airframe mesh instead of a box.
    """

    box_m: tuple[float, float, float] | None = (1.0, 1.0, 0.3)
    gear_points_m: np.ndarray = None
    box_center_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mesh: trimesh.Trimesh | None = None
    gear_radius_m: float = 0.01

    def __post_init__(self) -> None:
        gear = np.zeros((0, 3)) if self.gear_points_m is None else np.atleast_2d(
            np.asarray(self.gear_points_m, dtype=float))
        if gear.ndim != 2 or gear.shape[1] != 3 or not np.all(np.isfinite(gear)):
            raise TerrainError("airframe.gear_points_m: need finite (n, 3) body-frame points")
        object.__setattr__(self, "gear_points_m", gear)
        if self.mesh is None:
            if self.box_m is None or len(self.box_m) != 3 or min(self.box_m) <= 0:
                raise TerrainError("airframe.box_m: need three positive lengths (or a mesh)")
        elif len(self.mesh.faces) == 0:
            raise TerrainError("airframe.mesh: empty mesh")
        else:  # FCL crashes on degenerate faces
            object.__setattr__(self, "mesh", clean_mesh(self.mesh, "airframe.mesh"))
        if not self.gear_radius_m > 0:
            raise TerrainError("airframe.gear_radius_m: must be positive")


@dataclass(frozen=True)
class Contact:
    """What the aircraft touches at a pose.

    Attributes
    ----------
    kind : str
        ``"none"``, ``"touchdown"`` (only gear touches) or ``"crash"`` (the airframe touches).
    gear : (n_gear,) bool
        Gear points touching or below a surface.
    airframe : bool
        The airframe intersects the scene.
    objects : tuple of str
        Names of the scene objects touched (gear and airframe).
    """

    kind: str
    gear: np.ndarray
    airframe: bool
    objects: tuple[str, ...]


@dataclass(frozen=True)
class Clearance:
    """Minimum distances at a pose.

    Attributes
    ----------
    gear_m : (n_gear,) float, metres
        Signed clearance of each gear sphere: > 0 free, <= 0 touching (negative: depth below the surface,
        measured vertically).
    gear_nearest : (n_gear, 3) float, metres
        Nearest scene point to each gear point.
    gear_object : tuple of str
        Scene object nearest to each gear point.
    airframe_m : float, metres
        Minimum distance of the airframe to the scene (0 when intersecting).
    airframe_nearest : (3,) float, metres
        Nearest scene point to the airframe.
    airframe_object : str
    """

    gear_m: np.ndarray
    gear_nearest: np.ndarray
    gear_object: tuple[str, ...]
    airframe_m: float
    airframe_nearest: np.ndarray
    airframe_object: str


class CollisionWorld:
    """FCL objects for a scene (a terrain Scene, or a plain trimesh.Trimesh named "mesh").

    The vertical depth of a point under a surface is cast with the scene's own ray caster
    (``scene.caster``, of its ``ray_backend``); a plain mesh gets an Embree caster of its own. FCL sees no
    degenerate face: a Scene's meshes are cleaned as they are added, a plain mesh here
    (terrain.scene.clean_mesh).
    """

    def __init__(self, scene) -> None:
        self._source = scene
        if isinstance(scene, trimesh.Trimesh):
            scene = clean_mesh(scene, "mesh")
            mesh, names, tri_obj = scene, ("mesh",), np.zeros(len(scene.faces), dtype=np.int64)
        else:
            mesh, names, tri_obj = scene.mesh, tuple(o.name for o in scene.objects), scene.triangle_object
        self._names = names
        self._tri_object = np.asarray(tri_obj)
        self._rays = RayCaster(scene)
        self._mesh = mesh

    def refresh(self) -> None:
        """Follow the scene's current objects (after terrain.scene.Scene.follow changed them)."""
        self.__dict__.pop("_scene", None)
        self.__init__(self._source)

    @cached_property
    def _scene(self):
        """The scene's FCL BVH, built on the first query (seconds for a million triangles)."""
        return bvh_object(self._mesh.vertices, self._mesh.faces)

    def _object_name(self, triangle: int) -> str:
        if not 0 <= triangle < len(self._tri_object):
            return ""
        if getattr(self._source, "streams", None):  # a streamed rock or building by its tile and index
            return self._source.triangle_name(triangle)
        return self._names[int(self._tri_object[triangle])]

    @staticmethod
    def _pose(position, rotation):
        p = np.asarray(position, dtype=float).reshape(3)
        r = np.asarray(rotation, dtype=float).reshape(3, 3)
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(r))):
            raise TerrainError("pose: position and rotation must be finite")
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise TerrainError("pose.rotation: not a proper rotation matrix")
        return p, r

    def _airframe_object(self, airframe: Airframe, p, r):
        if airframe.mesh is not None:
            return bvh_object(airframe.mesh.vertices, airframe.mesh.faces, fcl.Transform(r, p))
        center = p + r @ np.asarray(airframe.box_center_m, dtype=float)
        return fcl.CollisionObject(fcl.Box(*airframe.box_m), fcl.Transform(r, center))

    def _gear_world(self, airframe: Airframe, p, r) -> np.ndarray:
        return p + airframe.gear_points_m @ r.T

    def _depth_below_surface(self, points: np.ndarray) -> np.ndarray:
        """(n,) vertical depth of points under an upward-facing surface above them (0 when above all)."""
        if len(points) == 0:
            return np.zeros(0)
        up = np.broadcast_to([0.0, 0.0, 1.0], points.shape)
        hits = self._rays.cast(points, up)
        hit = np.isfinite(hits.distance)
        raw_up = np.zeros(len(points), dtype=bool)
        raw_up[hit] = self._rays.triangle_normal[hits.triangle[hit], 2] > 0
        return np.where(hit & raw_up, hits.distance, 0.0)

    def clearance(self, airframe: Airframe, position, rotation) -> Clearance:
        """Minimum distances of the gear points and the airframe to the scene at a pose."""
        p, r = self._pose(position, rotation)
        gear = self._gear_world(airframe, p, r)
        depth = self._depth_below_surface(gear)
        n = len(gear)
        gear_m = np.zeros(n)
        nearest = np.zeros((n, 3))
        names = []
        for k in range(n):  # a handful of gear points, not a hot loop
            obj = fcl.CollisionObject(fcl.Sphere(airframe.gear_radius_m), fcl.Transform(gear[k]))
            d, pts, tri = self._distance(obj)
            gear_m[k] = -depth[k] if depth[k] > 0 else d
            nearest[k] = pts
            names.append(self._object_name(tri))
        d, pts, tri = self._distance(self._airframe_object(airframe, p, r))
        return Clearance(gear_m, nearest, tuple(names), max(d, 0.0), pts, self._object_name(tri))

    def _distance(self, obj):
        request = fcl.DistanceRequest(enable_nearest_points=True, enable_signed_distance=True)
        result = fcl.DistanceResult()
        # scene first: python-fcl then reports the scene's triangle in b1 and its point first
        d = fcl.distance(self._scene, obj, request, result)
        return float(d), np.asarray(result.nearest_points[0], dtype=float), int(result.b1)

    def contact(self, airframe: Airframe, position, rotation) -> Contact:
        """Whether the aircraft touches the scene at a pose, and what it touches."""
        p, r = self._pose(position, rotation)
        clear = self.clearance(airframe, p, r)
        gear = clear.gear_m <= CONTACT_TOLERANCE_M
        objects = {clear.gear_object[k] for k in np.flatnonzero(gear)}
        request = fcl.CollisionRequest(num_max_contacts=64, enable_contact=True)
        result = fcl.CollisionResult()
        hit = fcl.collide(self._scene, self._airframe_object(airframe, p, r), request, result) > 0
        center = p + r @ np.asarray(airframe.box_center_m if airframe.mesh is None else (0, 0, 0), dtype=float)
        buried = self._depth_below_surface(center[None, :])[0] > 0
        if hit:
            objects.update(self._object_name(c.b1) for c in result.contacts)
        elif buried:
            objects.add(clear.airframe_object)
        airframe_hit = bool(hit or buried)
        kind = "crash" if airframe_hit else ("touchdown" if np.any(gear) else "none")
        return Contact(kind, gear, airframe_hit, tuple(sorted(o for o in objects if o)))
