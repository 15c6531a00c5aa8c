"""What every ray backend shares: the mesh check, :class:`RayHits`, the float64 ray-triangle test and
:class:`Caster`, the base class that holds a scene's triangle tables and the public methods.

A backend (:mod:`terrain.ray_embree`, :mod:`terrain.ray_fcl`) is a subclass that names itself in
``backend`` and implements three hooks: ``_first_hits`` (the first hits of checked rays), ``_blocked`` (the
occlusion of checked segments) and, when it has a faster way, ``_down`` (one ray straight down). The public
methods (``cast``, ``occluded``, ``distance_down``) check their input here, once, so every backend takes
and rejects the same input with the same messages. :mod:`terrain.rays` chooses a backend by name.
"""

from __future__ import annotations

import abc
import math

import numpy as np
import trimesh

from terrain.errors import TerrainError


def check_mesh(mesh: trimesh.Trimesh, name: str) -> trimesh.Trimesh:
    """Validate a mesh: triangles present, vertices finite, face indices in range."""
    if not isinstance(mesh, trimesh.Trimesh):
        raise TerrainError(f"{name}: not a triangle mesh (got {type(mesh).__name__})")
    if len(mesh.faces) == 0 or len(mesh.vertices) == 0:
        raise TerrainError(f"{name}: empty mesh (no triangles)")
    if not np.all(np.isfinite(mesh.vertices)):
        raise TerrainError(f"{name}: non-finite vertex coordinates")
    if mesh.faces.min() < 0 or mesh.faces.max() >= len(mesh.vertices):
        raise TerrainError(f"{name}: face indices out of range")
    return mesh


class RayHits:
    """First hits of n rays.

    Attributes
    ----------
    distance : (n,) float, metres
        Distance along the unit direction; ``inf`` on a miss.
    point : (n, 3) float, metres
        Hit point (NaN on a miss).
    normal : (n, 3) float
        Unit normal of the hit triangle, facing the ray's origin (NaN on a miss).
    triangle : (n,) int
        Index of the hit triangle in the scene mesh; -1 on a miss.
    material : (n,) int
        Material id of the hit triangle; -1 on a miss.
    object : (n,) int
        Scene object of the hit triangle; -1 on a miss.

    ``point``, ``normal``, ``material`` and ``object`` are computed on first access (a caller that only
    needs distances pays for distances only) and then kept; the arrays are read-only.
    """

    __slots__ = ("_cache", "_d", "_dn", "_hit", "_nrm", "_o", "_owner", "_tc", "distance", "triangle")

    def __init__(self, owner, origins, directions, t, tri, normals=None, d_dot_n=None):
        # t and tri come from a backend with inf and -1 on the misses already (fresh arrays, kept)
        hit = tri >= 0
        # origins may be the caller's array: keep a copy, so a later change there cannot move the points
        self._owner, self._o, self._d, self._hit = owner, origins.copy(), directions, hit
        self._tc = np.where(hit, tri, 0)
        self._nrm = normals  # (n, 3) unit normals of the triangles tc when the backend gathered them already
        self._dn = d_dot_n  # (n,) direction . normal with them
        self.distance = _frozen(t)
        self.triangle = _frozen(tri)
        self._cache = {}

    def _get(self, name):
        if name not in self._cache:
            self._cache[name] = _frozen(getattr(self, "_make_" + name)())
        return self._cache[name]

    def _make_point(self):
        return self._o + self._d * np.where(self._hit, self.distance, np.nan)[:, None]

    def _make_normal(self):
        if self._nrm is None:
            nrm = np.take(self._owner.triangle_normal, self._tc, axis=0)
            dn = rowdot(nrm, self._d)
        else:
            nrm, dn = self._nrm, self._dn
        factor = np.where(self._hit, np.where(dn > 0, -1.0, 1.0), np.nan)
        out = np.empty((3, len(factor)))  # columns: the broadcast runs along the rays, not three at a time
        np.multiply(nrm.T, factor, out=out)
        return out.T

    def _make_material(self):
        return np.where(self._hit, np.take(self._owner.triangle_material, self._tc), -1)

    def _make_object(self):
        return np.where(self._hit, np.take(self._owner.triangle_object, self._tc), -1)

    point = property(lambda self: self._get("point"))
    normal = property(lambda self: self._get("normal"))
    material = property(lambda self: self._get("material"))
    object = property(lambda self: self._get("object"))

    def __len__(self) -> int:
        return int(self.distance.shape[0])


def rowdot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n,) dot products of the rows of (n, 3) arrays, column by column: faster than
    ``np.einsum("ij,ij->i")``, whose inner loop is a general sum of products a row, for rows of three, strided
    rows (a plane table's first three columns) included."""
    s = a[:, 0] * b[:, 0]
    s += a[:, 1] * b[:, 1]
    s += a[:, 2] * b[:, 2]
    return s


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def moller_trumbore(origins, directions, v0, e1, e2):
    """Ray-triangle intersection in float64 (Moller & Trumbore, "Fast, minimum storage ray-triangle
    intersection", J. Graphics Tools 2(1), 1997).

    origins, directions : (n, 3) float (metres; unit directions); v0 : (n, 3) first vertex of each ray's
    triangle; e1, e2 : (n, 3) edges v1 - v0, v2 - v0. Returns t (n,) metres along the ray, u, v (n,)
    barycentric coordinates; rays parallel to the plane get t = inf.
    """
    v0, e1, e2 = (np.asarray(a, dtype=float) for a in (v0, e1, e2))
    return mt_columns(np.asarray(origins, float).T, np.asarray(directions, float).T, (*v0.T, *e1.T, *e2.T))


def mt_columns(o, d, cols):
    """Moller-Trumbore on columns: o, d (3, n); cols the nine (n,) arrays v0x..v0z, e1x..e1z, e2x..e2z."""
    v0x, v0y, v0z, ax, ay, az, bx, by, bz = cols
    dx, dy, dz = d
    px = dy * bz - dz * by
    py = dz * bx - dx * bz
    pz = dx * by - dy * bx
    det = ax * px + ay * py + az * pz
    sx, sy, sz = o[0] - v0x, o[1] - v0y, o[2] - v0z
    qx = sy * az - sz * ay
    qy = sz * ax - sx * az
    qz = sx * ay - sy * ax
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        u = (sx * px + sy * py + sz * pz) * inv
        v = (dx * qx + dy * qy + dz * qz) * inv
        t = (bx * qx + by * qy + bz * qz) * inv
    t[~np.isfinite(t)] = np.inf
    return t, u, v


class Caster(abc.ABC):
    """First-hit ray casting and segment occlusion on a scene: the interface of every backend.

    Parameters
    ----------
    scene : terrain.scene.Scene or trimesh.Trimesh
        A plain mesh gets material and object id 0 on every triangle.

    Attributes
    ----------
    backend : str
        The backend's name (``"embree"``, ``"fcl"``).
    mesh : trimesh.Trimesh
        The scene's triangles; triangle i is ``mesh.faces[i]``.
    triangle_material, triangle_object : (n_tri,) int
        Material and object id of each triangle.
    triangle_key : (n_tri,) int or None
        The scene's key of each triangle that does not change as streamed tiles come and go
        (terrain.scene.Scene.triangle_key); None where the triangle indices are stable.
    triangle_v0, triangle_e1, triangle_e2 : (n_tri, 3) float, metres
        First vertex and the edges v1 - v0, v2 - v0 of each triangle, float64.
    triangle_normal : (n_tri, 3) float
        Unit normal e1 x e2 / |e1 x e2| of each triangle (zero for a degenerate one).
    bounds : (2, 3) float, metres
        The mesh's bounding box; ``scale`` its diagonal (1 for a point).
    epsilon_m : float, metres
        What the open segments of :meth:`occluded` leave out at each end (1e-6 of ``scale``).
    """

    backend: str = ""

    def __init__(self, scene) -> None:
        if isinstance(scene, trimesh.Trimesh):
            mesh = check_mesh(scene, "mesh")
            self.triangle_material = np.zeros(len(mesh.faces), dtype=np.int64)
            self.triangle_object = np.zeros(len(mesh.faces), dtype=np.int64)
            self.triangle_key = None
        elif hasattr(scene, "mesh") and hasattr(scene, "triangle_material"):
            mesh = scene.mesh
            self.triangle_material = np.asarray(scene.triangle_material, dtype=np.int64)
            self.triangle_object = np.asarray(scene.triangle_object, dtype=np.int64)
            self.triangle_key = getattr(scene, "triangle_key", None)
        else:
            raise TerrainError(f"scene: expected a terrain Scene or a trimesh.Trimesh, got {type(scene).__name__}")
        self.mesh = mesh
        tri = np.asarray(mesh.triangles, dtype=np.float64)
        self.triangle_v0 = np.ascontiguousarray(tri[:, 0])
        self.triangle_e1 = np.ascontiguousarray(tri[:, 1] - tri[:, 0])
        self.triangle_e2 = np.ascontiguousarray(tri[:, 2] - tri[:, 0])
        n = np.cross(self.triangle_e1, self.triangle_e2)
        norm = np.linalg.norm(n, axis=1)
        self.triangle_normal = n / np.where(norm > 0, norm, 1.0)[:, None]
        self.bounds = np.asarray(mesh.bounds, dtype=np.float64)
        self.scale = float(np.linalg.norm(self.bounds[1] - self.bounds[0])) or 1.0
        self.epsilon_m = 1e-6 * self.scale

    def __repr__(self) -> str:
        return f"{type(self).__name__}({len(self.mesh.faces)} triangles)"

    # --------------------------------------------------------------------------------------- public API
    def cast(self, origins: np.ndarray, directions: np.ndarray, tmin: float | np.ndarray = 0.0) -> RayHits:
        """First hit of each ray at a distance >= ``tmin``.

        Parameters
        ----------
        origins : (n, 3) float, metres
        directions : (n, 3) float, normalised here
        tmin : float or (n,) float, metres
            Hits nearer than this are skipped (use a small value when starting on a surface).

        Returns
        -------
        RayHits with n entries.
        """
        o, d = self._check_rays(origins, directions)
        return self._first_hits(o, d, np.broadcast_to(np.asarray(tmin, dtype=np.float64), (len(o),)))

    def distance_down(self, x_m: float, y_m: float, z_m: float) -> float:
        """Distance straight down (-z) from one point to the first surface, metres; inf on a miss.

        The same hit as ``cast`` of that one ray, without the array set-up where the backend can skip it
        (the FDM asks it at every step for the terrain under the aircraft).
        """
        if not (math.isfinite(x_m) and math.isfinite(y_m) and math.isfinite(z_m)):
            raise TerrainError(f"origin: non-finite point ({x_m!r}, {y_m!r}, {z_m!r})")
        return self._down(x_m, y_m, z_m)

    def occluded(self, origins: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """(n,) bool: True where the open segment origin -> target crosses a surface.

        ``epsilon_m`` (1e-6 of the scene's size) is left out at each end, so a segment that starts or ends
        on a surface is not blocked by that surface itself.
        """
        o = self._check_points(origins, "origins")
        q = self._check_points(targets, "targets")
        if o.shape != q.shape:
            raise TerrainError(f"targets: shape {q.shape} differs from origins {o.shape}")
        v = q - o
        length = np.sqrt(rowdot(v, v))
        d = v / np.where(length > 0, length, 1.0)[:, None]
        live = length > 2 * self.epsilon_m
        out = np.zeros(len(o), dtype=bool)
        if not np.any(live):
            return out
        if np.all(live):
            out[live] = self._blocked(o, d, length)
        else:
            out[live] = self._blocked(np.compress(live, o, axis=0), np.compress(live, d, axis=0), length[live])
        return out

    # -------------------------------------------------------------------------------- the backend's part
    @abc.abstractmethod
    def _first_hits(self, o: np.ndarray, d: np.ndarray, tmin: np.ndarray) -> RayHits:
        """:meth:`cast` on checked rays: o (n, 3) metres, d (n, 3) unit, tmin (n,) metres."""

    @abc.abstractmethod
    def _blocked(self, o: np.ndarray, d: np.ndarray, length: np.ndarray) -> np.ndarray:
        """:meth:`occluded` on checked segments longer than 2 ``epsilon_m``: from o (n, 3) along the unit
        d (n, 3) for length (n,) metres; (n,) bool, True where a surface lies strictly between
        ``epsilon_m`` and ``length - epsilon_m``."""

    def _down(self, x_m: float, y_m: float, z_m: float) -> float:
        """:meth:`distance_down` of a finite point: here the general one-ray cast."""
        return float(self.cast(np.array([[x_m, y_m, z_m]]), np.array([[0.0, 0.0, -1.0]])).distance[0])

    # ---------------------------------------------------------------------------------------- internals
    def _check_points(self, a, name):
        a = np.asarray(a, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != 3:
            raise TerrainError(f"{name}: shape {a.shape}, expected (n, 3)")
        if not np.all(np.isfinite(a)):
            raise TerrainError(f"{name}: non-finite values")
        return a

    def _check_rays(self, origins, directions):
        o = self._check_points(origins, "origins")
        d = self._check_points(directions, "directions")
        if o.shape != d.shape:
            raise TerrainError(f"directions: shape {d.shape} differs from origins {o.shape}")
        sq = rowdot(d, d)
        if np.any(sq == 0):
            raise TerrainError("directions: zero-length direction")
        if np.all(np.abs(sq - 1.0) <= 1e-15):
            # unit to rounding already (the radar's rays are): dividing would only move the last bit; a copy
            # keeps the hits independent of the caller's array
            return o, d.copy()
        return o, d / np.sqrt(sq)[:, None]
