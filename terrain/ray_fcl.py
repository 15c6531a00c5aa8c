"""The FCL backend: first hits from python-fcl's BVH collision, exact in float64; the independent
cross-check of the Embree backend.

python-fcl has no ray primitive, so each ray becomes a segment (clipped to the scene's bounding box) and the
segments are tested against the scene's BVH all at once: every segment is one edge of a thin sliver
triangle, the slivers form one BVH model, and a single BVH-vs-BVH ``fcl.collide`` call reports every
(segment, scene triangle) pair that touches. Each pair is then intersected exactly in float64
(Moller-Trumbore, with the barycentric check) and the nearest one per ray is kept. A sliver contains its
segment, so no crossing is missed; pairs that only touch the sliver are rejected by the exact test.
Occlusion is the same search on the segment itself.
"""

from __future__ import annotations

import fcl
import numpy as np

from terrain.ray_base import Caster, RayHits, mt_columns


def bvh_object(vertices, faces, transform: fcl.Transform | None = None) -> fcl.CollisionObject:
    """An FCL collision object of a triangle mesh: vertices (m, 3) metres, faces (n, 3) indices, placed by
    ``transform`` (the identity when None). Contacts with it name its triangles (``b1``/``b2``)."""
    model = fcl.BVHModel()
    model.beginModel(len(vertices), len(faces))
    model.addSubModel(np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64))
    model.endModel()
    return fcl.CollisionObject(model, fcl.Transform() if transform is None else transform)


class FCLCaster(Caster):
    """A :class:`terrain.ray_base.Caster` on python-fcl: ``FCLCaster(scene)``, a terrain Scene or a
    trimesh.Trimesh; every (segment, triangle) pair the BVHs report is intersected exactly in float64."""

    backend = "fcl"

    def __init__(self, scene) -> None:
        super().__init__(scene)
        # the nine float64 columns v0, e1, e2 of every triangle, contiguous, for the refinement gathers
        self._cols = tuple(np.ascontiguousarray(a[:, k]) for a in (self.triangle_v0, self.triangle_e1,
                                                                    self.triangle_e2) for k in range(3))
        self._fcl_scene = bvh_object(self.mesh.vertices, self.mesh.faces)

    # -------------------------------------------------------------------------------- the backend's part
    def _first_hits(self, o, d, tmin):
        t, tri = self._cast_fcl(o, d, tmin, np.full(len(o), np.inf))
        return RayHits(self, o, d, t, tri)

    def _blocked(self, o, d, length):
        eps = self.epsilon_m
        t, _ = self._cast_fcl(o, d, np.full(len(o), eps), length - eps)
        return t < length - eps

    # ---------------------------------------------------------------------------------------- internals
    def _refine(self, o, d, tri):
        """Exact float64 distance of rays (n, 3) on their triangles tri (n,) >= 0: (t, u, v)."""
        cols = [np.take(c, tri) for c in self._cols]
        oc, dc = np.ascontiguousarray(o.T), np.ascontiguousarray(d.T)
        return mt_columns(oc, dc, cols)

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
        """Nearest hit of each ray with tmin <= t <= tmax: t (n,) metres (inf on a miss), tri (n,) (-1)."""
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
        n = len(o)
        a = o + d * t0[:, None]
        b = o + d * t1[:, None]
        ref = np.where(np.abs(d[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        perp = np.cross(d, ref)
        perp /= np.linalg.norm(perp, axis=1)[:, None]
        width = 1e-5 * self.scale
        verts = np.concatenate([a, b, b + width * perp])
        faces = np.column_stack([np.arange(n), np.arange(n) + n, np.arange(n) + 2 * n])
        segments = bvh_object(verts, faces)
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
