"""Row operations of the propagation stage on (n, 3) arrays of 3-vectors: dot products, row gathers, unit
vectors. numpy's general loops are slow for rows of three (docs/performance.md); these give numpy's values
(the dot products within a rounding of einsum's)."""

from __future__ import annotations

import numpy as np


def _dot(a, b):
    """Dot products of 3-vectors along the last axis (broadcast), component by component: faster than
    ``np.einsum("...i,...i->...")`` for rows of three, whose inner loop is a general sum of products per row
    (and than ``(a * b).sum(-1)``, whose loops run three elements at a time); within a rounding of it."""
    s = a[..., 0] * b[..., 0]
    s += a[..., 1] * b[..., 1]
    s += a[..., 2] * b[..., 2]
    return s


def _rows(a: np.ndarray, index: np.ndarray) -> np.ndarray:
    """a[index] along the first axis for an integer index array or a boolean mask: np.take / np.compress,
    several times faster than fancy indexing for rows of three (same values)."""
    index = np.asarray(index)
    return np.compress(index, a, axis=0) if index.dtype == bool else np.take(a, index, axis=0)


def _unit(v):
    """Unit vectors and norms of v (..., 3), normalised in place: pass a temporary (every caller here does;
    a fresh large temporary costs its page faults, about as much as the arithmetic). Each component times
    the reciprocal norm: a (..., 3) by (..., 1) broadcast runs its loops three elements at a time, slower
    for these rows."""
    norm = np.sqrt(_dot(v, v))
    inv = 1.0 / np.where(norm > 0, norm, 1.0)
    for k in range(3):
        v[..., k] *= inv
    return v, norm
