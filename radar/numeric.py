"""Small numerical kernels shared by the radar modules."""

from __future__ import annotations

import math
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


def tones(omega, n: int) -> np.ndarray:
    """(m, n) complex: exp(j omega_i k) for k = 0 .. n-1, as the product of exp(j omega_i b h) and
    exp(j omega_i l) with k = b h + l, b = ceil(sqrt(n)): 2 sqrt(n) cosines and sines a row instead of n
    (several times faster: numpy's cosine is slow for the large arguments omega k reaches). As accurate as
    ``cis(omega k)``: both err by the rounding of the argument, about |omega k| 1e-16 rad (1e-12 for 1 600
    samples), the product adds 1e-16."""
    omega = np.asarray(omega, dtype=float).reshape(-1)
    b = max(1, math.isqrt(max(n - 1, 0)) + 1)
    hi = cis(omega[:, None] * (b * np.arange(-(-n // b), dtype=float)))
    lo = cis(omega[:, None] * np.arange(b, dtype=float))
    return (hi[:, :, None] * lo[:, None, :]).reshape(len(omega), -1)[:, :n]


def available_cores() -> int:
    """The CPU cores this process may run on (its affinity mask where the system has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1
