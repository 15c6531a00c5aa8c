"""Ground-fixed cells: the beam footprint's scatterers enumerated on the facets, whatever the rays do.

With ``scatterers_on_facets`` on a scene that gives its triangles (a terrain caster), the scatterers of a
frame are not mapped from the beam rays' hits (:mod:`radar.propagation.scatterers`) but enumerated on the
facets themselves, so two frames a fraction of a wavelength apart see the same scatterers:

- **Density.** The beam rays (:mod:`radar.propagation.beams`) fix how much area one scatterer stands for at
  each angle psi off the boresight: A(psi) = R^2 dOmega(psi) / cos(theta), the patch a ray tube of solid angle
  dOmega(psi) cuts at range R and incidence theta (dOmega interpolated over the rays' psi). The rays
  themselves are never cast: where a ray count halves dOmega, the scatterers are twice as dense.
- **Pieces.** Every facet, and then every piece, is split into the four congruent sub-triangles of its
  midpoint subdivision while its area exceeds A at its point nearest the foot of the perpendicular from the
  transmitter (or at its centroid): a piece's area a lies between A/4 and A, a facet smaller than its patch
  is one piece. Each piece is kept with probability p = min(1, a / A) by a hash of the piece and weighted
  a / p: an unbiased quadrature of the footprint whose choice is fixed on the ground (Russian roulette).
- **Position and phase** of a piece's scatterer come from a hash of (scene seed, facet key, depth, child
  code): a point uniform over the piece and a phase uniform in [0, 2 pi). The piece that holds the foot of
  the perpendicular from the transmitter onto its facet plane is always kept and puts its scatterer there
  (the stationary point of the path: the nearest path is exact, 2h/c over flat ground), as the ray-mapped
  scatterers do; to first order its path changes with the transmitter as a fixed point's there does.
- **Visibility**: a ray from the transmitter towards each scatterer must land on it (shadowed ground has
  no scatterer); these are the only rays of the stage.

Which pieces exist depends on the transmitter only through the smooth A (a roulette's threshold, a split's
level), so a displacement of a wavelength changes almost none of them: the speckle decorrelates as a field
of scatterers fixed on the ground does (tests/radar/test_speckle.py). The facet key is :func:`facet_keys`,
the one input of the hashes that names a facet. Every facet of the scene is bounded once a frame (a few
vector operations each) before the candidates are refined; the incoherent power is within about 0.1 dB of
the ray quadrature's, the roulette's spread at 4 096 rays.
"""

from __future__ import annotations

import math

import numpy as np

from radar.propagation._vec import _dot, _unit
from radar.propagation.scatterers import Scatterers, _canonical_normals, _empty_scatterers, _facet_keys, cell_hash

#: Hash streams: position (0, 1), phase (2, as the ray-mapped scatterers), the roulette.
_S_U, _S_V, _S_PHASE, _S_KEEP = 0, 1, 2, 6
#: Incidence cosines below this count as this in the patch area (grazing facets: sparse, not absent).
_MIN_COS = 0.05
#: Points of the dOmega table over -cos psi.
_TABLE = 8192
#: Deepest midpoint subdivision of a facet (the child codes take two bits a level of an int64).
_MAX_DEPTH = 28


def facet_keys(scene, triangle: np.ndarray) -> np.ndarray:
    """The key (uint64) of each facet ``triangle`` that the hashes take: the triangle index, or in a streamed
    scene its stable key from its tile (the cells the ray-mapped scatterers use, radar.propagation.scatterers)."""
    return np.asarray(_facet_keys(scene, np.asarray(triangle)), dtype=np.int64).view(np.uint64)


def triangles_of(scene):
    """(v0, e1, e2, normal, material, object) arrays over the scene's triangles, or None when the scene does
    not give them (an analytic scene): the scene itself or the one a wrapper (a ray counter) holds."""
    for s in (scene, getattr(scene, "scene", None)):
        try:
            return (np.asarray(s.triangle_v0), np.asarray(s.triangle_e1), np.asarray(s.triangle_e2),
                    np.asarray(s.triangle_normal), np.asarray(s.triangle_material), np.asarray(s.triangle_object))
        except AttributeError:
            continue
    return None


class _Density:
    """A(x): the area one scatterer stands for at scene points x (module docstring), inf outside the beam."""

    def __init__(self, tx, axis_world, ray_psi, ray_omega):
        self.tx, self.axis = tx, axis_world
        order = np.argsort(ray_psi)
        psi, omega = ray_psi[order], ray_omega[order]
        step = psi[-1] - psi[-2] if len(psi) > 1 else 0.0
        self.cos_min = math.cos(min(psi[-1] + 0.5 * step, math.pi))
        # dOmega tabulated on a uniform grid of -cos psi (a lookup instead of a search per point)
        self.x0, x1 = -1.0, -self.cos_min
        self.dx = (x1 - self.x0) / (_TABLE - 1)
        self.table = np.interp(self.x0 + self.dx * np.arange(_TABLE), -np.cos(psi), omega)
        self.omega_min = float(np.min(omega))

    def __call__(self, x, normal):
        d = x - self.tx[None, :]
        return self.of(d, _dot(d, d), normal)

    def of(self, d, r2, normal):
        """A at the offsets d (m, 3) from the transmitter, r2 = |d|^2, on planes of ``normal``."""
        r = np.sqrt(r2)
        cos_psi = (d @ self.axis) / np.where(r > 0, r, 1.0)
        cos_i = np.maximum(np.abs(_dot(d, normal)) / np.where(r > 0, r, 1.0), _MIN_COS)
        t = np.clip((-cos_psi - self.x0) / self.dx, 0.0, _TABLE - 1.000001)
        i = t.astype(np.int64)
        t -= i
        omega = self.table[i] * (1.0 - t) + self.table[i + 1] * t
        area = r2 * omega / cos_i
        return np.where(cos_psi >= self.cos_min, area, np.inf)


class _Facets:
    """What the frames reuse of a scene's triangles: areas, longest edges, centroids, unit normals, keys, and
    each facet's hash of its roulette under one scene seed."""

    def __init__(self, scene, tri, seed):
        v0, te1, te2, _, mats, objs = tri
        self.v0, self.e1, self.e2, self.material, self.object = v0, te1, te2, mats, objs
        cross = np.cross(te1, te2)
        norm = np.linalg.norm(cross, axis=1)
        self.area = 0.5 * norm
        self.normal = cross / np.where(norm > 0, norm, 1.0)[:, None]
        self.edge2 = np.max(np.stack([_dot(te1, te1), _dot(te2, te2), _dot(te1 - te2, te1 - te2)]), axis=0)
        self.centroid = v0 + (te1 + te2) / 3.0
        self.keys = facet_keys(scene, np.arange(len(v0))).view(np.int64)
        zero = np.zeros(len(v0), dtype=np.int64)
        self.u_keep = cell_hash(seed, self.keys, zero, zero, zero, _S_KEEP)  # a facet kept whole (depth 0)


_FACET_CACHE: dict = {}


def _facets_of(scene, tri, seed) -> _Facets:
    """:class:`_Facets` of the scene's triangle arrays, memoised while those arrays live (a pure function of
    them and the seed: the cache changes no number)."""
    key = (id(tri[0]), id(tri[1]), id(tri[2]), len(tri[0]), int(seed))
    hit = _FACET_CACHE.get(key)
    if hit is not None and all(a is b for a, b in zip(hit[0], tri[:3], strict=True)):
        return hit[1]
    if len(_FACET_CACHE) > 8:
        _FACET_CACHE.clear()
    facets = _Facets(scene, tri, seed)
    _FACET_CACHE[key] = (tri[:3], facets)
    return facets


def ground_scatterers(scene, tx_world: np.ndarray, axis_world: np.ndarray, ray_psi: np.ndarray,
                      ray_omega: np.ndarray, seed: int, base_cell_m: float = 1.0) -> Scatterers:
    """The frame's ground-fixed scatterers (module docstring).

    scene : a ray scene that gives its triangles (:func:`triangles_of`); tx_world (3,) the transmitter, scene
    frame; axis_world (3,) the beam's axis, scene frame; ray_psi, ray_omega (n,) each beam ray's angle off the
    axis, rad, and solid angle, sr; seed the scene seed; base_cell_m the side of lattice level 0.
    """
    fc = _facets_of(scene, triangles_of(scene), seed)
    tx = np.asarray(tx_world, dtype=float)
    dens = _Density(tx, np.asarray(axis_world, float) / np.linalg.norm(axis_world), np.asarray(ray_psi, float),
                    np.asarray(ray_omega, float))
    # a bound over every facet first: the facets the roulette may keep or that are split, and those that may hold
    # the foot of the perpendicular from the transmitter (they face it within their size). A over a facet small
    # against its range stays above half its value at the centroid (R, psi and theta change by less than the
    # facet's size over R; A doubles over no less than 0.2 rad of psi); otherwise (R - edge)^2 min dOmega
    d = fc.centroid - tx[None, :]
    r2 = _dot(d, d)
    dn = _dot(d, fc.normal)
    maybe_foot = r2 - dn * dn <= 4.0 * fc.edge2
    loose = np.maximum(np.sqrt(r2) - np.sqrt(fc.edge2), 0.0) ** 2 * dens.omega_min
    c = np.flatnonzero(((fc.u_keep * loose < fc.area) | maybe_foot) & (fc.area > 0))
    d, r2, maybe_foot, loose = d[c], r2[c], maybe_foot[c], loose[c]
    a_c = dens.of(d, r2, fc.normal[c])
    small = 400.0 * fc.edge2[c] < r2
    a_lb = np.where(small, 0.5 * a_c, loose)
    live = c[((fc.u_keep[c] * a_lb < fc.area[c]) | maybe_foot) & (np.isfinite(a_c) | ~small)]
    leaves = _subdivide(live, fc, dens, tx)
    t, pos, weight, level, code, foot, cell_m = _pieces(seed, leaves, fc, dens, tx, base_cell_m)
    if len(t) == 0:
        return _empty_scatterers()
    # visible from the transmitter: the ray towards the scatterer lands on it
    u, r = _unit(pos - tx[None, :])
    hits = scene.cast(np.ascontiguousarray(np.broadcast_to(tx, u.shape)), u)
    seen = np.abs(np.asarray(hits.distance, dtype=float) - r) <= 1e-7 * r + 1e-7
    t, pos, weight, level, code, foot, cell_m = (a[seen] for a in (t, pos, weight, level, code, foot, cell_m))
    n_c = _canonical_normals(fc.normal[t])
    facing = np.where((_dot(n_c, tx[None, :] - pos) < 0)[:, None], -n_c, n_c)
    phase = 2.0 * math.pi * cell_hash(seed, fc.keys[t], level, code, np.zeros_like(code), _S_PHASE)
    return Scatterers(pos, facing, weight, phase, fc.material[t].astype(np.int64), fc.object[t].astype(np.int64),
                      t, foot, n_c, _dot(n_c, fc.v0[t]), cell_m)


def _foot(tx, v0, n):
    """The foot of the perpendicular from tx onto the planes (v0, n): (m, 3)."""
    return tx[None, :] - _dot(n, tx[None, :] - v0)[:, None] * n


def _barycentric(p, v0, e1, e2):
    w = p - v0
    d00, d01, d11 = _dot(e1, e1), _dot(e1, e2), _dot(e2, e2)
    d20, d21 = _dot(w, e1), _dot(w, e2)
    den = d00 * d11 - d01 * d01
    den = np.where(den > 0, den, 1.0)
    return (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den


#: Sub-triangle corners of the midpoint subdivision, as weights of the parent's (v0, v0 + e1, v0 + e2): child k
#: of a triangle (a, b, c) with midpoints ab, bc, ca is (a, ab, ca), (ab, b, bc), (ca, bc, c), (bc, ca, ab).
_CHILD_ORIGIN = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5], [0.5, 0.5]])
_CHILD_E1 = np.array([[0.5, 0.0], [0.5, 0.0], [0.5, 0.0], [-0.5, 0.0]])
_CHILD_E2 = np.array([[0.0, 0.5], [0.0, 0.5], [0.0, 0.5], [0.0, -0.5]])


class _Leaves:
    """Sub-triangles of the midpoint subdivision: facet (m,), depth (m,), code (m,) (two bits a level, the
    child taken), corner (m, 3) and edges e1, e2 (m, 3), area (m,)."""

    def __init__(self, facet, depth, code, corner, e1, e2, area):
        self.facet, self.depth, self.code, self.corner, self.e1, self.e2, self.area = (
            facet, depth, code, corner, e1, e2, area)


def _subdivide(f, fc, dens, tx) -> _Leaves:
    """Split every facet ``f``, then every sub-triangle, into its four midpoint children while its area exceeds
    the patch A at its point nearest the transmitter's foot point or at its centroid: leaves of area between A/4
    and A (one loop pass a level, each vectorized over the sub-triangles)."""
    node = _Leaves(f, np.zeros(len(f), np.int64), np.zeros(len(f), np.int64), fc.v0[f], fc.e1[f], fc.e2[f],
                   fc.area[f])
    done = []
    for _ in range(_MAX_DEPTH + 1):
        n_f = fc.normal[node.facet]
        ft = _foot(tx, node.corner, n_f)
        b, g = _barycentric(ft, node.corner, node.e1, node.e2)
        b, g = np.clip(b, 0.0, 1.0), np.clip(g, 0.0, 1.0)
        over = np.maximum(b + g, 1.0)
        near = node.corner + (b / over)[:, None] * node.e1 + (g / over)[:, None] * node.e2
        centre = node.corner + (node.e1 + node.e2) / 3.0
        a_near = np.minimum(dens(near, n_f), dens(centre, n_f))
        split = (node.area > a_near) & (node.depth < _MAX_DEPTH)
        done.append(_take(node, ~split))
        if not np.any(split):
            break
        node = _children(_take(node, split))
    return _Leaves(*(np.concatenate([getattr(d, k) for d in done]) for k in
                     ("facet", "depth", "code", "corner", "e1", "e2", "area")))


def _take(node: _Leaves, mask) -> _Leaves:
    return _Leaves(node.facet[mask], node.depth[mask], node.code[mask], node.corner[mask], node.e1[mask],
                   node.e2[mask], node.area[mask])


def _children(node: _Leaves) -> _Leaves:
    m = len(node.area)
    k = np.tile(np.arange(4), m)
    rep = np.repeat(np.arange(m), 4)
    e1, e2 = node.e1[rep], node.e2[rep]
    corner = node.corner[rep] + _CHILD_ORIGIN[k, :1] * e1 + _CHILD_ORIGIN[k, 1:] * e2
    c_e1 = _CHILD_E1[k, :1] * e1 + _CHILD_E1[k, 1:] * e2
    c_e2 = _CHILD_E2[k, :1] * e1 + _CHILD_E2[k, 1:] * e2
    return _Leaves(node.facet[rep], node.depth[rep] + 1, node.code[rep] * 4 + k, corner, c_e1, c_e2,
                   node.area[rep] / 4.0)


def _pieces(seed, lv: _Leaves, fc, dens, tx, base):
    """Each leaf's scatterer: Russian roulette p = min(1, area / A at its point), weight area / p, a point
    uniform in the leaf; the leaf holding its facet's foot point always kept, its scatterer there.
    Returns (facet, position, weight, depth, code, on foot, cell side)."""
    k_f = fc.keys[lv.facet]
    zero = np.zeros(len(k_f), dtype=np.int64)
    s = np.sqrt(cell_hash(seed, k_f, lv.depth, lv.code, zero, _S_U))
    v = cell_hash(seed, k_f, lv.depth, lv.code, zero, _S_V)
    pos = lv.corner + (s * (1 - v))[:, None] * lv.e1 + (s * v)[:, None] * lv.e2
    n_f = fc.normal[lv.facet]
    ft = _foot(tx, lv.corner, n_f)
    b, g = _barycentric(ft, lv.corner, lv.e1, lv.e2)
    on_foot = (b >= 0) & (g >= 0) & (b + g <= 1)
    pos = np.where(on_foot[:, None], ft, pos)
    p = np.where(on_foot, 1.0, np.minimum(1.0, lv.area / dens(pos, n_f)))
    keep = np.flatnonzero(cell_hash(seed, k_f, lv.depth, lv.code, zero, _S_KEEP) < p)
    cell = base * np.exp2(np.rint(0.5 * np.log2(np.maximum(lv.area[keep], 1e-300) / base**2)))
    return (lv.facet[keep], pos[keep], lv.area[keep] / p[keep], lv.depth[keep], lv.code[keep], on_foot[keep], cell)
