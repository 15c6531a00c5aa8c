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


def matmul_rows(v, m) -> np.ndarray:
    """``v @ m`` for rows of three, v (..., 3) and m (3, k), real or complex: (..., k), column by column, without a
    BLAS call.

    A BLAS product on rows of three costs a call per product and, above its size threshold, starts its
    threads, which on a loaded machine made a frame's cost grow faster than its rays (docs/performance.md).
    The sums run in einsum's order, (x m_0k + y m_1k) + z m_2k. The result is the transpose of a (k, ...)
    array (each output column contiguous); with v's columns contiguous (the transpose of a (3, n) array)
    every pass is a flat loop."""
    v, m = np.asarray(v), np.asarray(m)
    dtype = np.result_type(v.dtype, m.dtype, np.float64)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    out = np.empty((m.shape[1], *v.shape[:-1]), dtype=dtype)
    tmp = np.empty(v.shape[:-1], dtype=dtype)
    for k in range(m.shape[1]):
        c = out[k, ...]
        np.multiply(x, m[0, k], out=c)
        np.multiply(y, m[1, k], out=tmp)
        c += tmp
        np.multiply(z, m[2, k], out=tmp)
        c += tmp
    return np.moveaxis(out, 0, -1)


def dot_rows(v, b) -> np.ndarray:
    """``v @ b`` for rows of three v (..., 3) and one 3-vector b: (...,), component by component (no BLAS
    call), in einsum's order."""
    v = np.asarray(v, dtype=float)
    b = np.asarray(b, dtype=float).reshape(3)
    s = v[..., 0] * b[0]
    s += v[..., 1] * b[1]
    s += v[..., 2] * b[2]
    return s
