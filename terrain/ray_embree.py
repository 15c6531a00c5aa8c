"""The Embree backend: first hits with Intel Embree (through trimesh's embreex wrapper), refined in float64.

Embree works in float32 and picks the triangle; every hit's distance is then recomputed in float64 on that
triangle (the plane of the triangle, which is Moller-Trumbore's distance, see ``_refine_t``) before it
leaves the backend, so distances over flat ground are exact to float64 rounding. Occlusion asks Embree's
any-hit query on the shortened segment and confirms the candidates with the refined first hit.

The caster may be shared by threads (a scene's one caster serves the truth queries and a pipelined ray
stage): Embree's queries on a committed scene are thread-safe (embreex's ``run`` holds the GIL throughout,
the first one committing the scene), and the caster's own scratch arrays are either per thread or only ever
replaced by longer copies of the same values.
"""

from __future__ import annotations

import math
import threading

import numpy as np
from trimesh.ray.ray_pyembree import RayMeshIntersector

from terrain.ray_base import Caster, RayHits, rowdot


class EmbreeCaster(Caster):
    """A :class:`terrain.ray_base.Caster` on Embree: ``EmbreeCaster(scene)``, a terrain Scene or a
    trimesh.Trimesh; the float32 query picks the triangle, the float64 plane of that triangle gives the
    distance."""

    backend = "embree"

    def __init__(self, scene) -> None:
        super().__init__(scene)
        # per triangle, one row: unit normal and plane offset n . v0 (the float64 refinement of an Embree hit
        # gathers one row per ray, and the hit normals come from the same rows)
        offset = np.einsum("ij,ij->i", self.triangle_normal, self.triangle_v0)
        self._plane = np.ascontiguousarray(np.column_stack([self.triangle_normal, offset]))
        #: trimesh's wrapper of the Embree scene (its frame: ``origin``, ``scale``; the scene: ``scene.run``)
        self._embree = RayMeshIntersector(self.mesh, scale_to_box=True)._scene
        self._origin_tile = np.zeros(0)
        self._scratch = threading.local()  # distance_down's one-ray float32 start, one per thread
        # Embree's frame (origin, scale) as floats, for distance_down's scalar start point
        self._frame_origin = tuple(float(v) for v in self._embree.origin)
        self._frame_scale = float(self._embree.scale)
        self._down_dir = np.array([[0.0, 0.0, -1.0]], dtype=np.float32)

    # -------------------------------------------------------------------------------- the backend's part
    def _first_hits(self, o, d, tmin):
        t, tri, nrm, dn = self._cast_embree(o, d, tmin)
        return RayHits(self, o, d, t, tri, nrm, dn)

    def _blocked(self, o, d, length):
        # fast any-hit query in float32 on the segment shortened by eps at both ends, then confirm the
        # candidates with the float64-refined first hit
        eps = self.epsilon_m
        blocked = np.zeros(len(o), dtype=bool)
        tfar = ((length - 2.0 * eps) * self._embree.scale).astype(np.float32)
        res = self._run(o + d * eps, d, dists=tfar, query="OCCLUDED")
        maybe = np.flatnonzero(np.asarray(res) != -1)
        if len(maybe) == 0:  # the usual case: nothing in the way of any segment
            return blocked
        t = self._cast_embree(np.take(o, maybe, axis=0), np.take(d, maybe, axis=0), np.full(len(maybe), eps))[0]
        blocked[maybe] = t < length[maybe] - eps
        return blocked

    def _down(self, x_m, y_m, z_m):
        (ox, oy, oz), k = self._frame_origin, self._frame_scale
        start = getattr(self._scratch, "start", None)
        if start is None:
            start = self._scratch.start = np.zeros((1, 3), dtype=np.float32)
        start[0, 0], start[0, 1], start[0, 2] = (x_m - ox) * k, (y_m - oy) * k, (z_m - oz) * k
        tri = int(self._embree.scene.run(start, self._down_dir)[0])
        if tri < 0:
            return math.inf
        nx, ny, nz, off = self._plane[tri]
        if nz != 0.0:
            t = (off - (nx * x_m + ny * y_m + nz * z_m)) / -nz
            if t >= 0.0:
                return float(t)
        # a float32 hit behind the start or a vertical triangle: the general cast
        return super()._down(x_m, y_m, z_m)

    # ---------------------------------------------------------------------------------------- internals
    def _refine_t(self, o, d, tri):
        """Exact float64 distance of rays (n, 3) on their triangles tri (n,) >= 0: t (n,) metres (non-finite
        when parallel), the triangles' unit normals (n, 3) and d . n (n,). Moller-Trumbore's
        t = ((o - v0) x e1) . e2 / ((d x e2) . e1) equals (v0 - o) . N / (d . N) with N = e1 x e2 (scalar
        triple product); any positive multiple of N will do, so with the unit normal n and the plane offset
        n . v0, both fixed per scene, t = (n . v0 - n . o) / (n . d): one row gather and two dot products."""
        r = np.take(self._plane, tri, axis=0)
        nrm = r[:, :3]
        num = r[:, 3] - rowdot(o, nrm)
        den = rowdot(d, nrm)
        with np.errstate(divide="ignore", invalid="ignore"):
            num /= den
        return num, nrm, den

    def _run(self, o, d, **kwargs):
        """Embree's own call on float64 rays: origins into its scaled float32 frame, (o - origin) * scale
        rounded to float32 as trimesh does. The origin is subtracted as a flat array against a tiled copy
        kept per scene (a (n, 3) - (3,) broadcast runs an inner loop of three); the copy is only ever
        replaced by a longer one, and each call slices the one it checked."""
        wrap = self._embree
        n = len(o)
        tile = self._origin_tile
        if len(tile) < 3 * n:
            reps = max(n, 2 * len(tile) // 3)
            tile = self._origin_tile = np.tile(np.asarray(wrap.origin, dtype=np.float64), reps)
        start = np.subtract(np.ascontiguousarray(o).reshape(-1), tile[: 3 * n])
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
