"""Small numerical kernels shared by the radar modules."""

from __future__ import annotations

import numpy as np


def cis(theta) -> np.ndarray:
    """exp(j theta) of real ``theta`` as cos + j sin into one complex array (numpy's complex exp of a
    purely imaginary argument is about twice as slow)."""
    theta = np.asarray(theta, dtype=float)
    out = np.empty(theta.shape, dtype=np.complex128)
    np.cos(theta, out=out.real)
    np.sin(theta, out=out.imag)
    return out
