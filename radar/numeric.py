"""Small numerical kernels shared by the radar modules."""

from __future__ import annotations

import os

import numpy as np


def cis(theta) -> np.ndarray:
    """exp(j theta) of real ``theta`` as cos + j sin into one complex array (numpy's complex exp of a
    purely imaginary argument is about twice as slow)."""
    theta = np.asarray(theta, dtype=float)
    out = np.empty(theta.shape, dtype=np.complex128)
    np.cos(theta, out=out.real)
    np.sin(theta, out=out.imag)
    return out


def available_cores() -> int:
    """The CPU cores this process may run on (its affinity mask where the system has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1
