"""Reflector planes for the specular multipath: the facet planes the beam lit (coplanar facets grouped, the
``max_reflectors`` strongest kept), each with the beam-lit box where its reflection points are searched,
and the check that a ray lands on one."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from radar.propagation._vec import _dot, _rows
from radar.propagation.direct import DirectPaths
from radar.propagation.materials import _check_materials
from radar.propagation.scatterers import Scatterers, _unique_rows
from radar.propagation.settings import PropagationSettings


@dataclass(frozen=True)
class _Reflectors:
    """A frame's reflector planes (p of them): the plane n . x = offset, its material and object, and the box
    where its reflection points are searched."""

    normal: np.ndarray  # (p, 3) canonical
    offset: np.ndarray  # (p,)
    material: np.ndarray
    object: np.ndarray
    lo: np.ndarray  # (p, 3) bounding box of the beam hits on the plane, with a margin
    hi: np.ndarray


def reflector_planes(materials, sc: Scatterers, direct: DirectPaths, settings: PropagationSettings) -> _Reflectors:
    """The frame's reflector planes, ranked by the direct power their scatterers return (G_t sigma0 dA / R_t^4
    per scatterer), every plane's material checked against ``materials``."""
    refl = _reflectors(sc, settings.max_reflectors, float(np.max(direct.rt, initial=1.0)),
                       direct.g_t * direct.sig * sc.area_m2 / direct.rt**4)
    if len(refl.offset):
        _check_materials(materials, refl.material)
    return refl


def _reflectors(sc: Scatterers, max_reflectors: int, scale_m: float, weight: np.ndarray) -> _Reflectors:
    """Reflector planes: coplanar scatterer facets grouped, ranked by the direct power they return
    (``weight`` per scatterer), the ``max_reflectors`` strongest kept."""
    if len(sc.area_m2) == 0 or max_reflectors == 0:
        z = np.zeros((0, 3))
        return _Reflectors(z, np.zeros(0), np.zeros(0, np.int64), np.zeros(0, np.int64), z, z)
    qn = np.rint(sc.plane_normal * 1e9).astype(np.int64)
    qd = np.rint(sc.plane_offset / (1e-9 * scale_m + 1e-9)).astype(np.int64)
    first, inverse = _unique_rows(qn[:, 0], qn[:, 1], qn[:, 2], qd, sc.material)
    n_groups = len(first)
    total = np.bincount(inverse, weights=weight)
    order = np.argsort(-total, kind="stable")[:max_reflectors]
    # box of the kept groups' scatterers: their members sorted by rank, then one reduceat per quantity
    rank = np.full(n_groups, -1)
    rank[order] = np.arange(len(order))
    r = rank[inverse]
    members = np.flatnonzero(r >= 0)
    members = members[np.argsort(r[members], kind="stable")]
    starts = np.flatnonzero(np.diff(r[members], prepend=-1))
    pos = np.take(sc.position, members, axis=0)
    lo = np.minimum.reduceat(pos, starts, axis=0)
    hi = np.maximum.reduceat(pos, starts, axis=0)
    # reflection points are searched within the beam-lit part of the plane, grown by two of its largest cells
    largest = np.maximum.reduceat(sc.cell_m[members], starts)
    margin = 2.0 * largest + 1e-9 * scale_m
    f = first[order]
    return _Reflectors(sc.plane_normal[f], sc.plane_offset[f], sc.material[f], sc.object[f],
                       lo - margin[:, None], hi + margin[:, None])


def _on_plane(hits, refl: _Reflectors, j: np.ndarray, expected: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Whether the hits land at the expected distance on reflector plane j."""
    d = np.asarray(hits.distance, dtype=float)
    ok = np.isfinite(d) & (np.abs(d - expected) <= 1e-7 * scale + 1e-7)
    at = np.flatnonzero(ok)  # the normal test only where the distance matched
    nh = _rows(np.asarray(hits.normal, dtype=float), at)
    ok[at] = np.abs(np.abs(_dot(nh, _rows(refl.normal, j[at]))) - 1.0) < 1e-9
    return ok
