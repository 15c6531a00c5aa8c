"""Ray casting against a scene: one interface, two backends chosen at run time.

``RayCaster(scene, backend="embree")`` casts first-hit rays with Intel Embree (through trimesh's embreex
wrapper). Embree works in float32; every hit is refined in float64 on the reported triangle
(Moller & Trumbore, "Fast, minimum storage ray-triangle intersection", J. Graphics Tools 2(1), 1997)
before it leaves the backend, so distances over flat ground are exact to float64 rounding.

``backend="fcl"`` is the independent cross-check. python-fcl has no ray primitive, so each ray becomes a
segment (clipped to the scene's bounding box) and the segments are tested against the scene's BVH all at
once: every segment is one edge of a thin sliver triangle, the slivers form one BVH model, and a single
BVH-vs-BVH ``fcl.collide`` call reports every (segment, scene triangle) pair that touches. Each pair is
then intersected exactly in float64 (the same Moller-Trumbore test, with the barycentric check) and the
nearest one per ray is kept. A sliver contains its segment, so no crossing is missed; pairs that only
touch the sliver are rejected by the exact test.

Both return a :class:`RayHits` and satisfy the radar package's ray protocol (``radar.geometry``).
"""

from __future__ import annotations

import math

import numpy as np
import trimesh

from terrain.errors import TerrainError

BACKENDS = ("embree", "fcl")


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
            nrm = np.take(self._owner._normal, self._tc, axis=0)
            dn = _rowdot(nrm, self._d)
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


def _rowdot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n,) dot products of the rows of (n, 3) arrays, column by column: 1.5 to 3 times faster than
    ``np.einsum("ij,ij->i")`` for rows of three, strided rows (a plane table's first three columns)
    included."""
    s = a[:, 0] * b[:, 0]
    s += a[:, 1] * b[:, 1]
    s += a[:, 2] * b[:, 2]
    return s


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def moller_trumbore(origins, directions, v0, e1, e2):
    """Ray-triangle intersection in float64 (Moller & Trumbore 1997).

    origins, directions : (n, 3) float (metres; unit directions); v0 : (n, 3) first vertex of each ray's
    triangle; e1, e2 : (n, 3) edges v1 - v0, v2 - v0. Returns t (n,) metres along the ray, u, v (n,)
    barycentric coordinates; rays parallel to the plane get t = inf.
    """
    v0, e1, e2 = (np.asarray(a, dtype=float) for a in (v0, e1, e2))
    return _mt_columns(np.asarray(origins, float).T, np.asarray(directions, float).T, (*v0.T, *e1.T, *e2.T))


def _mt_columns(o, d, cols):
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


class RayCaster:
    """First-hit ray casting and segment occlusion on a scene.

    Parameters
    ----------
    scene : terrain.scene.Scene or trimesh.Trimesh
        A plain mesh gets material and object id 0 on every triangle.
    backend : {"embree", "fcl"}
    """

    def __init__(self, scene, backend: str = "embree") -> None:
        if backend not in BACKENDS:
            raise TerrainError(f"backend: must be one of {BACKENDS}, got {backend!r}")
        if isinstance(scene, trimesh.Trimesh):
            from terrain.scene import check_mesh

            mesh = check_mesh(scene, "mesh")
            self.triangle_material = np.zeros(len(mesh.faces), dtype=np.int64)
            self.triangle_object = np.zeros(len(mesh.faces), dtype=np.int64)
        elif hasattr(scene, "mesh") and hasattr(scene, "triangle_material"):
            mesh = scene.mesh
            self.triangle_material = np.asarray(scene.triangle_material, dtype=np.int64)
            self.triangle_object = np.asarray(scene.triangle_object, dtype=np.int64)
        else:
            raise TerrainError(f"scene: expected a terrain Scene or a trimesh.Trimesh, got {type(scene).__name__}")
        self.backend = backend
        self.mesh = mesh
        tri = np.asarray(mesh.triangles, dtype=np.float64)
        self._v0 = np.ascontiguousarray(tri[:, 0])
        self._e1 = np.ascontiguousarray(tri[:, 1] - tri[:, 0])
        self._e2 = np.ascontiguousarray(tri[:, 2] - tri[:, 0])
        # the nine float64 columns v0, e1, e2 of every triangle, contiguous, for the refinement gathers
        self._cols = tuple(np.ascontiguousarray(a[:, k]) for a in (self._v0, self._e1, self._e2) for k in range(3))
        n = np.cross(self._e1, self._e2)
        norm = np.linalg.norm(n, axis=1)
        self._normal = n / np.where(norm > 0, norm, 1.0)[:, None]
        # per triangle, one row: unit normal and plane offset n . v0 (the float64 refinement of an Embree hit
        # gathers one row per ray, and the hit normals come from the same rows)
        offset = np.einsum("ij,ij->i", self._normal, self._v0)
        self._plane = np.ascontiguousarray(np.column_stack([self._normal, offset]))
        self.bounds = np.asarray(mesh.bounds, dtype=np.float64)
        self.scale = float(np.linalg.norm(self.bounds[1] - self.bounds[0])) or 1.0
        #: distance the open segments of :meth:`occluded` leave out at each end (float32 self-hits)
        self.epsilon_m = 1e-6 * self.scale
        if backend == "embree":
            from trimesh.ray.ray_pyembree import RayMeshIntersector

            self._embree = RayMeshIntersector(mesh, scale_to_box=True)._scene
            self._origin_tile = np.zeros(0)
            self._down_start = np.zeros((1, 3), dtype=np.float32)
            # Embree's frame (origin, scale) as floats, for distance_down's scalar start point
            self._frame_origin = tuple(float(v) for v in self._embree.origin)
            self._frame_scale = float(self._embree.scale)
            self._down_dir = np.array([[0.0, 0.0, -1.0]], dtype=np.float32)
        else:
            import fcl

            self._fcl = fcl
            model = fcl.BVHModel()
            model.beginModel(len(mesh.vertices), len(mesh.faces))
            model.addSubModel(np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64))
            model.endModel()
            self._fcl_scene = fcl.CollisionObject(model)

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
        tmin = np.broadcast_to(np.asarray(tmin, dtype=np.float64), (len(o),))
        if self.backend == "embree":
            t, tri, nrm, dn = self._cast_embree(o, d, tmin)
            return RayHits(self, o, d, t, tri, nrm, dn)
        t, tri = self._cast_fcl(o, d, tmin, np.full(len(o), np.inf))
        return self._hits(o, d, t, tri)

    def distance_down(self, x_m: float, y_m: float, z_m: float) -> float:
        """Distance straight down (-z) from one point to the first surface, metres; inf on a miss.

        The same hit as ``cast`` of that one ray, without the array set-up that costs a one-ray ``cast``
        ten times Embree's own call: the FDM asks it at every step for the terrain under the aircraft.
        """
        if not (math.isfinite(x_m) and math.isfinite(y_m) and math.isfinite(z_m)):
            raise TerrainError(f"origin: non-finite point ({x_m!r}, {y_m!r}, {z_m!r})")
        if self.backend == "embree":
            (ox, oy, oz), k = self._frame_origin, self._frame_scale
            start = self._down_start
            start[0, 0], start[0, 1], start[0, 2] = (x_m - ox) * k, (y_m - oy) * k, (z_m - oz) * k
            tri = int(self._embree.scene.run(start, self._down_dir)[0])
            if tri < 0:
                return math.inf
            nx, ny, nz, off = self._plane[tri]
            if nz != 0.0:
                t = (off - (nx * x_m + ny * y_m + nz * z_m)) / -nz
                if t >= 0.0:
                    return float(t)
        # a float32 hit behind the start, a vertical triangle or the FCL backend: the general cast
        return float(self.cast(np.array([[x_m, y_m, z_m]]), np.array([[0.0, 0.0, -1.0]])).distance[0])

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
        length = np.sqrt(_rowdot(v, v))
        d = v / np.where(length > 0, length, 1.0)[:, None]
        eps = self.epsilon_m
        live = length > 2 * eps
        out = np.zeros(len(o), dtype=bool)
        if not np.any(live):
            return out
        if np.all(live):
            ol, dl, ll = o, d, length
        else:
            ol, dl, ll = np.compress(live, o, axis=0), np.compress(live, d, axis=0), length[live]
        if self.backend == "embree":
            # fast any-hit query in float32 on the segment shortened by eps at both ends, then confirm the
            # candidates with the float64-refined first hit
            tfar = ((ll - 2.0 * eps) * self._embree.scale).astype(np.float32)
            res = self._run(ol + dl * eps, dl, dists=tfar, query="OCCLUDED")
            maybe = np.flatnonzero(np.asarray(res) != -1)
            if len(maybe) == 0:  # the usual case: nothing in the way of any segment
                return out
            blocked = np.zeros(len(ol), dtype=bool)
            t = self._cast_embree(np.take(ol, maybe, axis=0), np.take(dl, maybe, axis=0), np.full(len(maybe), eps))[0]
            blocked[maybe] = t < ll[maybe] - eps
        else:
            t, _ = self._cast_fcl(ol, dl, np.full(len(ol), eps), ll - eps)
            blocked = t < ll - eps
        out[live] = blocked
        return out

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
        sq = _rowdot(d, d)
        if np.any(sq == 0):
            raise TerrainError("directions: zero-length direction")
        if np.all(np.abs(sq - 1.0) <= 1e-15):
            # unit to rounding already (the radar's rays are): dividing would only move the last bit; a copy
            # keeps the hits independent of the caller's array
            return o, d.copy()
        return o, d / np.sqrt(sq)[:, None]

    def _refine(self, o, d, tri):
        """Exact float64 distance of rays (n, 3) on their triangles tri (n,) >= 0: (t, u, v)."""
        cols = [np.take(c, tri) for c in self._cols]
        oc, dc = np.ascontiguousarray(o.T), np.ascontiguousarray(d.T)
        return _mt_columns(oc, dc, cols)

    def _refine_t(self, o, d, tri):
        """Exact float64 distance of rays (n, 3) on their triangles tri (n,) >= 0: t (n,) metres (non-finite
        when parallel), the triangles' unit normals (n, 3) and d . n (n,). Moller-Trumbore's
        t = ((o - v0) x e1) . e2 / ((d x e2) . e1) equals (v0 - o) . N / (d . N) with N = e1 x e2 (scalar
        triple product); any positive multiple of N will do, so with the unit normal n and the plane offset
        n . v0, both fixed per scene, t = (n . v0 - n . o) / (n . d): one row gather and two dot products."""
        r = np.take(self._plane, tri, axis=0)
        nrm = r[:, :3]
        num = r[:, 3] - _rowdot(o, nrm)
        den = _rowdot(d, nrm)
        with np.errstate(divide="ignore", invalid="ignore"):
            num /= den
        return num, nrm, den

    def _run(self, o, d, **kwargs):
        """Embree's own call on float64 rays: origins into its scaled float32 frame, (o - origin) * scale
        rounded to float32 as trimesh does. The origin is subtracted as a flat array against a tiled copy
        kept per scene (a (n, 3) - (3,) broadcast runs an inner loop of three)."""
        wrap = self._embree
        n = len(o)
        if len(self._origin_tile) < 3 * n:
            reps = max(n, 2 * len(self._origin_tile) // 3)
            self._origin_tile = np.tile(np.asarray(wrap.origin, dtype=np.float64), reps)
        start = np.subtract(np.ascontiguousarray(o).reshape(-1), self._origin_tile[: 3 * n])
        start *= wrap.scale
        return wrap.scene.run(start.astype(np.float32).reshape(n, 3), np.ascontiguousarray(d, dtype=np.float32),
                              **kwargs)

    def _cast_embree(self, o, d, tmin):
        """First hits at t >= tmin: Embree (float32) picks the triangle, Moller-Trumbore (float64) the distance.
        Returns t (n,), tri (n,) and the unit normals (n, 3) of the triangles (None after a re-cast)."""
        zero = not np.any(tmin)
        start = o if zero else o + d * tmin[:, None]
        tri = np.asarray(self._run(start, d), dtype=np.int64)  # -1 on a miss
        hit = tri >= 0
        t, nrm, dn = self._refine_t(o, d, np.where(hit, tri, 0))
        t = np.where(hit & np.isfinite(t), t, np.inf)
        bad = np.flatnonzero(hit & (t < tmin))
        if len(bad) == 0:
            return t, tri, nrm, dn
        # a float32 hit behind tmin (the start surface itself): step past it and cast again (few rays)
        t_out = t.copy()
        tri_out = np.where(hit, tri, -1)
        t_out[bad], tri_out[bad] = np.inf, -1
        todo = bad
        shift = np.maximum(tmin[todo], np.maximum(t[todo], 0.0)) + self.epsilon_m
        for _ in range(6):
            tri = np.asarray(self._run(o[todo] + d[todo] * shift[:, None], d[todo]), dtype=np.int64)
            hit = tri >= 0
            idx, sh = todo[hit], shift[hit]
            tt = self._refine_t(o[idx], d[idx], tri[hit])[0]
            tt = np.where(np.isfinite(tt), tt, np.inf)
            good = tt >= tmin[idx]
            t_out[idx[good]] = tt[good]
            tri_out[idx[good]] = tri[hit][good]
            todo = idx[~good]
            if len(todo) == 0:
                break
            shift = np.maximum(sh[~good] * 2.0, np.maximum(tt[~good], 0.0) + self.epsilon_m)
        return t_out, tri_out, None, None

    def _segment_box(self, o, d, tmax):
        """Clip rays to the scene's bounding box (slab method): returns t_enter, t_exit (n,)."""
        lo, hi = self.bounds[0] - 1e-9 * self.scale, self.bounds[1] + 1e-9 * self.scale
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / d
            t1 = (lo - o) * inv
            t2 = (hi - o) * inv
        t1 = np.where(np.isnan(t1), -np.inf, t1)
        t2 = np.where(np.isnan(t2), np.inf, t2)
        t_enter = np.max(np.minimum(t1, t2), axis=1)
        t_exit = np.min(np.maximum(t1, t2), axis=1)
        return t_enter, np.minimum(t_exit, tmax)

    def _cast_fcl(self, o, d, tmin, tmax, chunk: int = 50_000):
        n = len(o)
        t_out = np.full(n, np.inf)
        tri_out = np.full(n, -1, dtype=np.int64)
        t_enter, t_exit = self._segment_box(o, d, tmax)
        t0 = np.maximum(tmin, np.maximum(t_enter, 0.0))
        live = np.flatnonzero(t_exit > t0)
        for start in range(0, len(live), chunk):
            idx = live[start:start + chunk]
            ray, tri = self._fcl_pairs(o[idx], d[idx], t0[idx], t_exit[idx])
            if len(ray) == 0:
                continue
            gi = idx[ray]
            t, u, v = self._refine(o[gi], d[gi], tri)
            tol = 1e-9
            ok = (u >= -tol) & (v >= -tol) & (u + v <= 1 + tol) & (t >= tmin[gi]) & (t <= tmax[gi])
            gi, t, tri = gi[ok], t[ok], tri[ok]
            # nearest per ray: sort by (ray, t) and keep the first of each ray
            order = np.lexsort((tri, t, gi))
            gi, t, tri = gi[order], t[order], tri[order]
            first = np.ones(len(gi), dtype=bool)
            first[1:] = gi[1:] != gi[:-1]
            t_out[gi[first]] = t[first]
            tri_out[gi[first]] = tri[first]
        return t_out, tri_out

    def _fcl_pairs(self, o, d, t0, t1):
        """All (ray, triangle) pairs whose segment sliver touches a scene triangle, in one collide call."""
        fcl = self._fcl
        n = len(o)
        a = o + d * t0[:, None]
        b = o + d * t1[:, None]
        ref = np.where(np.abs(d[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        perp = np.cross(d, ref)
        perp /= np.linalg.norm(perp, axis=1)[:, None]
        width = 1e-5 * self.scale
        verts = np.concatenate([a, b, b + width * perp])
        faces = np.column_stack([np.arange(n), np.arange(n) + n, np.arange(n) + 2 * n])
        model = fcl.BVHModel()
        model.beginModel(len(verts), len(faces))
        model.addSubModel(verts, faces)
        model.endModel()
        segments = fcl.CollisionObject(model)
        max_contacts = 16 * n + 1024
        while True:
            request = fcl.CollisionRequest(num_max_contacts=max_contacts, enable_contact=False)
            result = fcl.CollisionResult()
            count = fcl.collide(segments, self._fcl_scene, request, result)
            if count < max_contacts:
                break
            max_contacts *= 4
        if count == 0:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        pairs = np.fromiter((x for c in result.contacts for x in (c.b1, c.b2)), dtype=np.int64, count=2 * count)
        pairs = pairs.reshape(-1, 2)
        return pairs[:, 0], pairs[:, 1]

    def _hits(self, o, d, t, tri):
        return RayHits(self, o, d, t, tri)
