"""Scatterers: the beam's hits mapped to scatterers that belong to the terrain.

Every facet (triangle) plane carries a lattice of square cells anchored in scene coordinates (axes fixed by
the facet's normal), one lattice per level, cell side 2^level metres. The ray picks the cell containing its
hit at the level whose side is closest to sqrt(dA_i) (:mod:`radar.propagation.beams`: the ray tube's
patch). A cell's scatterer has a position (a jitter inside the cell) and a phase drawn from a hash of
(scene seed, triangle, level, cell): the same scene seed and geometry give the same scatterers, bit for
bit, so speckle is frozen while the aircraft hovers and decorrelates only as the geometry changes (levels
and cells change). Rays falling in the same cell add their areas to that scatterer. The cell holding the
foot of the perpendicular from the transmitter onto its facet plane puts its scatterer on that foot point,
the stationary point of the path length, so the nearest path is exact (2h/c over flat ground). By default a
jittered position that is not visible from the transmitter (off the facet, or hidden) falls back to the
cell's first ray hit, which moves with the aircraft; and which cells exist depends on which the rays hit (with
about one ray per cell, a displacement of the aircraft changes that set). Both decorrelate the speckle faster
than scatterers fixed on the ground: ``scatterers_on_facets`` enumerates the cells on the facets instead,
whatever the rays do (:mod:`radar.propagation.ground_cells`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from radar.propagation._vec import _dot, _rows, _unit


def _mix64(x: np.ndarray) -> np.ndarray:
    """SplitMix64 finaliser (Steele, Lea & Flood 2014) on uint64 arrays: a bijective avalanche hash."""
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


def cell_hash(seed: int, triangle: np.ndarray, level: np.ndarray, ia: np.ndarray, ib: np.ndarray, stream: int
              ) -> np.ndarray:
    """Uniform [0, 1) numbers fixed by (scene seed, triangle, level, cell (ia, ib), stream): (n,) float."""
    with np.errstate(over="ignore"):
        h = _mix64(np.full(np.shape(triangle), np.uint64(seed & 0xFFFFFFFFFFFFFFFF)) + np.uint64(0x9E3779B97F4A7C15))
        for part in (triangle, level, ia, ib, np.full(np.shape(triangle), stream)):
            h = _mix64(h ^ np.asarray(part).astype(np.int64).view(np.uint64))
    return (h >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)


def _unique_rows(*columns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique rows of int64 columns through a 64-bit hash (SplitMix64 chain; a collision among 10^5 rows has
    probability ~1e-10): (index of the first row of each group, group of every row), groups in hash order."""
    with np.errstate(over="ignore"):
        h = np.full(len(columns[0]), np.uint64(0x243F6A8885A308D3))
        for col in columns:
            h = _mix64(h ^ np.asarray(col, dtype=np.int64).view(np.uint64))
    _, first, inverse = np.unique(h, return_index=True, return_inverse=True)
    return first, inverse.reshape(-1)


def _canonical_normals(normal: np.ndarray) -> np.ndarray:
    """Flip normals so the first non-zero of (z, y, x) is positive: a sign fixed by the facet, not the viewer."""
    key = np.where(np.abs(normal[:, 2]) > 1e-12, normal[:, 2], np.where(np.abs(normal[:, 1]) > 1e-12,
                                                                         normal[:, 1], normal[:, 0]))
    return np.where((key < 0)[:, None], -normal, normal)


def _plane_axes(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ref = np.where((np.abs(n[:, 0]) < 0.9)[:, None], [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = np.cross(ref, n)
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    return e1, np.cross(n, e1)


@dataclass(frozen=True)
class Scatterers:
    """The scatterers a frame evaluates (flat arrays over scatterers, scene frame).

    position (m, 3) metres; normal (m, 3) unit, facing the transmitter; area_m2 (m,); phase_rad (m,);
    material (m,) int; object (m,) int; triangle (m,) int: the facet's key in the hashes (its triangle index, or
    the scene's ``triangle_key`` of it); foot (m,) bool: on the foot point of its plane;
    plane_normal (m, 3), plane_offset (m,): the facet plane n . x = offset (canonical sign); cell_m (m,) metres.
    """

    position: np.ndarray
    normal: np.ndarray
    area_m2: np.ndarray
    phase_rad: np.ndarray
    material: np.ndarray
    object: np.ndarray
    triangle: np.ndarray
    foot: np.ndarray
    plane_normal: np.ndarray
    plane_offset: np.ndarray
    cell_m: np.ndarray


def _hits_object(hits, n):
    obj = getattr(hits, "object", None)
    return np.full(n, -1, dtype=np.int64) if obj is None else np.asarray(obj, dtype=np.int64)


def select_scatterers(scene, tx_world: np.ndarray, dirs_world: np.ndarray, solid_angle: np.ndarray, seed: int,
                      base_cell_m: float = 1.0) -> tuple[Scatterers, object]:
    """Cast the beam rays (:mod:`radar.propagation.beams`) and map them to the terrain's scatterers:
    :func:`cast_beam`, then :func:`scatterers_of_hits`.

    Returns the scatterers and the beam-ray hits.
    """
    hits = cast_beam(scene, tx_world, dirs_world)
    return scatterers_of_hits(scene, hits, tx_world, dirs_world, solid_angle, seed, base_cell_m), hits


def cast_beam(scene, tx_world: np.ndarray, dirs_world: np.ndarray):
    """The beam rays from the transmitter along ``dirs_world`` (n, 3), scene frame: their first hits."""
    n = len(dirs_world)
    origins = np.broadcast_to(tx_world, (n, 3))
    return scene.cast(np.ascontiguousarray(origins), dirs_world)


def scatterers_of_hits(scene, hits, tx_world: np.ndarray, dirs_world: np.ndarray, solid_angle: np.ndarray,
                       seed: int, base_cell_m: float = 1.0) -> Scatterers:
    """The scatterers the beam rays' ``hits`` select (the module docstring); ``scene`` casts the rays to the
    foot points and the visibility checks, ``solid_angle`` (n,) sr is each beam ray's."""
    n = len(dirs_world)
    dist = np.asarray(hits.distance, dtype=float)
    ok = np.isfinite(dist) & (np.asarray(hits.triangle) >= 0)
    if not np.any(ok):
        return _empty_scatterers()
    idx = np.flatnonzero(ok)
    point = np.asarray(hits.point, dtype=float)[idx]
    normal_view = np.asarray(hits.normal, dtype=float)[idx]
    tri = np.asarray(hits.triangle, dtype=np.int64)[idx]
    mat = np.asarray(hits.material, dtype=np.int64)[idx]
    obj = _hits_object(hits, n)[idx]
    cos_i = np.abs(_dot(normal_view, dirs_world[idx]))
    keep = cos_i > 1e-9
    idx, point, normal_view, tri, mat, obj, cos_i = (
        _rows(a, keep) for a in (idx, point, normal_view, tri, mat, obj, cos_i))
    area = dist[idx] ** 2 * solid_angle[idx] / cos_i
    omega = solid_angle[idx].copy()

    nc = _canonical_normals(normal_view)
    offset = _dot(nc, point)
    # foot rays: the foot of the perpendicular from the transmitter onto each facet plane the beam hit is
    # the stationary point of the path length; a ray to it shares the area of the nearest beam ray there
    scale = float(np.max(dist[idx])) + 1.0
    g_first, g_inv = _plane_groups(nc, offset, scale)
    gn, gd = nc[g_first], offset[g_first]
    foot = tx_world[None, :] - (_dot(gn, tx_world[None, :]) - gd)[:, None] * gn
    fdir, fr = _unit(foot - tx_world[None, :])
    dots = _dot(dirs_world[idx], fdir[g_inv])
    order = np.lexsort((-dots, g_inv))
    head = np.ones(len(order), dtype=bool)
    head[1:] = g_inv[order][1:] != g_inv[order][:-1]
    nearest = order[head]  # per group (groups are sorted 0..G-1), the beam hit closest in angle to the foot
    near_enough = (1.0 - dots[nearest] <= solid_angle[idx][nearest]) & (fr > 0)
    if np.any(near_enough):
        gi = np.flatnonzero(near_enough)
        fh = scene.cast(np.ascontiguousarray(np.broadcast_to(tx_world, (len(gi), 3))), fdir[gi])
        fd = np.asarray(fh.distance, dtype=float)
        landed = np.isfinite(fd) & (np.abs(fd - fr[gi]) <= 1e-9 * fr[gi] + 1e-9)
        gi, sel = gi[landed], np.flatnonzero(landed)
        if len(gi):
            src = nearest[gi]
            share = 0.5 * area[src]
            area[src] = share
            omega[src] *= 0.5
            omega = np.concatenate([omega, omega[src]])
            f_norm = np.asarray(fh.normal, dtype=float)[sel]
            point = np.concatenate([point, foot[gi]])
            normal_view = np.concatenate([normal_view, f_norm])
            tri = np.concatenate([tri, np.asarray(fh.triangle, dtype=np.int64)[sel]])
            mat = np.concatenate([mat, np.asarray(fh.material, dtype=np.int64)[sel]])
            obj = np.concatenate([obj, _hits_object(fh, len(fd))[sel]])
            area = np.concatenate([area, share])
            nc_f = _canonical_normals(f_norm)
            nc = np.concatenate([nc, nc_f])
            offset = np.concatenate([offset, _dot(nc_f, foot[gi])])
    e1, e2 = _plane_axes(nc)
    # cell side from the ray tube's cross-section R sqrt(dOmega), not from the (elongated) inclined patch:
    # a cell never reaches far from the hits that select it
    tube = np.linalg.norm(point - tx_world[None, :], axis=1) * np.sqrt(omega)
    level = np.clip(np.rint(np.log2(np.maximum(tube, 1e-9) / base_cell_m)), -30, 40).astype(np.int64)
    cell = base_cell_m * np.exp2(level.astype(float))
    a, b = _dot(e1, point), _dot(e2, point)
    ia, ib = np.floor(a / cell).astype(np.int64), np.floor(b / cell).astype(np.int64)

    key = _facet_keys(scene, tri)  # the facet in the hashes: its triangle, or the scene's stable key of it
    first, inverse = _unique_rows(key, level, ia, ib)
    m = len(first)
    area_s = np.bincount(inverse, weights=area, minlength=m)
    t_s, l_s, ia_s, ib_s = key[first], level[first], ia[first], ib[first]
    cell_s = cell[first]
    phase = 2.0 * math.pi * cell_hash(seed, t_s, l_s, ia_s, ib_s, 2)
    n_s, e1_s, e2_s, d_s = nc[first], e1[first], e2[first], offset[first]
    ju, jv = cell_hash(seed, t_s, l_s, ia_s, ib_s, 0), cell_hash(seed, t_s, l_s, ia_s, ib_s, 1)
    pos = d_s[:, None] * n_s + ((ia_s + ju) * cell_s)[:, None] * e1_s + ((ib_s + jv) * cell_s)[:, None] * e2_s
    # the cell holding the foot of the perpendicular from the transmitter carries its scatterer there
    foot = tx_world[None, :] - (_dot(n_s, tx_world[None, :]) - d_s)[:, None] * n_s
    on_foot = (np.floor(_dot(e1_s, foot) / cell_s).astype(np.int64) == ia_s) & (
        np.floor(_dot(e2_s, foot) / cell_s).astype(np.int64) == ib_s)
    cand = np.where(on_foot[:, None], foot, pos)
    # visible from the transmitter, on a surface: a ray towards it must land on it
    u, r = _unit(cand - tx_world[None, :])
    check = scene.cast(np.ascontiguousarray(np.broadcast_to(tx_world, u.shape)), u)
    good = np.abs(np.asarray(check.distance) - r) <= 1e-9 * r + 1e-9
    pos = np.where(good[:, None], cand, point[first])
    on_foot &= good
    normal_s = normal_view[first]
    return Scatterers(pos, normal_s, area_s, phase, mat[first], obj[first], t_s, on_foot, n_s, d_s, cell_s)


def _facet_keys(scene, triangle: np.ndarray) -> np.ndarray:
    """The hash key of each of the scene's triangles ``triangle``: the scene's ``triangle_key`` where it gives one
    (a scene of streamed tiles, whose triangle indices change as tiles come and go), else the index itself."""
    for s in (scene, getattr(scene, "scene", None)):  # the scene itself, or the one a ray counter wraps
        key = getattr(s, "triangle_key", None)
        if key is not None:
            return np.asarray(key, dtype=np.int64)[triangle]
    return triangle


def _plane_groups(normal: np.ndarray, offset: np.ndarray, scale_m: float):
    """Group coplanar facets: (first index, inverse) over planes quantized to 1e-9 in normal and
    1e-9 * scale in offset."""
    qn = np.rint(normal * 1e9).astype(np.int64)
    qd = np.rint(offset / (1e-9 * scale_m + 1e-12)).astype(np.int64)
    return _unique_rows(qn[:, 0], qn[:, 1], qn[:, 2], qd)


def _empty_scatterers() -> Scatterers:
    z3, z = np.zeros((0, 3)), np.zeros(0)
    zi = np.zeros(0, dtype=np.int64)
    return Scatterers(z3, z3, z, z, zi, zi, zi, np.zeros(0, dtype=bool), z3, z, z)
