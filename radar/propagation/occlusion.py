"""Which receive elements see each scatterer: the direct paths' occlusion rays.

``per_element`` (the default) casts one occlusion ray per scatterer and element on the scatterer's front side.

``array_hull`` casts them for the elements at the corners of the array (the vertices of the elements' convex
hull: a ULA's two ends, a URA's four corners) and infers the others where the corners agree. The rays from a
scatterer s to the elements fill the pyramid from s over the hull. An occluder blocks the ray to element e
when e lies in the occluder's shadow cast from s onto the array; where that shadow is convex (a face) or the
complement of a convex region (an edge, a roof line, a ridge: locally a half-plane at the array's scale), the
corners all inside it put every element inside it, and the corners all outside a half-plane put every element
outside. So the inference is exact for occluders whose features are larger than the array's parallax (the
array's extent, tens of centimetres near the aircraft and less towards the scatterer); it can miss an occluder
smaller than that whose shadow falls between the corners (a pole, a wire), or a gap narrower than the array.
A scatterer whose corners disagree, or one some element sees from behind its facet, has every element's ray
cast. The frame's rays fall from n_e to the corners' count per scatterer (4 of 10 for a 3 x 3 URA beside the
single antenna).
"""

from __future__ import annotations

import numpy as np

from radar.numeric import matmul_rows
from radar.propagation._vec import _rows

#: The occlusion modes of :class:`radar.propagation.PropagationSettings`.
OCCLUSION_MODES = ("per_element", "array_hull")


def hull_elements(positions_m: np.ndarray, tol_m: float = 1e-9) -> np.ndarray:
    """Indices of the elements at the vertices of the elements' convex hull (sorted): all of one to three
    elements, a line's two ends, a plane's polygon, a volume's polyhedron; one index for co-located ones."""
    pos = np.asarray(positions_m, dtype=float)
    n = len(pos)
    if n <= 3:
        return np.unique(np.arange(n)[_first_of_each_position(pos, tol_m)])
    c = pos - pos.mean(axis=0)
    _, s, vt = np.linalg.svd(c, full_matrices=False)
    rank = int(np.sum(s > tol_m))
    if rank == 0:
        return np.array([0])
    proj = matmul_rows(c, vt[:rank].T)  # (n, rank)
    if rank == 1:
        return np.unique([int(np.argmin(proj[:, 0])), int(np.argmax(proj[:, 0]))])
    from scipy.spatial import ConvexHull

    return np.sort(ConvexHull(proj).vertices)


def _first_of_each_position(pos: np.ndarray, tol_m: float) -> np.ndarray:
    keep = np.ones(len(pos), dtype=bool)
    for i in range(1, len(pos)):
        keep[i] = not np.any(np.all(np.abs(pos[:i] - pos[i]) <= tol_m, axis=1))
    return keep


def visible_pairs(scene, scatterer_m: np.ndarray, rx: np.ndarray, front: np.ndarray, mode: str,
                  hull: np.ndarray | None = None) -> np.ndarray:
    """(m, n_e) bool: element e sees scatterer s (on its front side, not occluded), by ``mode`` (the module
    docstring). ``front`` (m, n_e) bool: the element is on the scatterer's front side; ``rx`` (n_e, 3) the
    elements in the scene frame; ``hull`` the corner elements (:func:`hull_elements` of the body positions,
    the same in any pose)."""
    m, n_e = front.shape
    vis = np.zeros((m, n_e), dtype=bool)
    if hull is None or mode == "per_element" or len(hull) >= n_e:
        _cast(scene, scatterer_m, rx, front, vis)
        return vis
    inner = np.setdiff1d(np.arange(n_e), hull)
    corners = np.zeros((m, n_e), dtype=bool)
    corners[:, hull] = front[:, hull]
    _cast(scene, scatterer_m, rx, corners, vis)
    seen = vis[:, hull].sum(axis=1)
    agree = front.all(axis=1) & ((seen == 0) | (seen == len(hull)))
    vis[:, inner] = agree[:, None] & (seen == len(hull))[:, None]
    rest = np.zeros((m, n_e), dtype=bool)
    rest[:, inner] = front[:, inner] & ~agree[:, None]
    _cast(scene, scatterer_m, rx, rest, vis)
    return vis


def _cast(scene, scatterer_m: np.ndarray, rx: np.ndarray, which: np.ndarray, vis: np.ndarray) -> None:
    """One occlusion ray per (scatterer, element) pair of ``which`` (m, n_e), its visibility into ``vis``."""
    flat = np.flatnonzero(which)
    if len(flat):
        s, e = np.divmod(flat, which.shape[1])
        vis.reshape(-1)[flat] = ~np.asarray(scene.occluded(_rows(scatterer_m, s), _rows(rx, e)))
