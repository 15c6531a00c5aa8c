"""Model order (number of sources) by information criteria (Wax and Kailath 1985).

With the sample covariance eigenvalues l_1 >= ... >= l_M and, for a candidate order k, a(k) and g(k) the
arithmetic and geometric means of the M - k smallest,

    AIC(k) = 2 N (M - k) ln(a/g) + 2 k (2M - k),
    MDL(k) = N (M - k) ln(a/g) + k (2M - k) ln(N) / 2,

and the estimate is the k in 0..M-1 that minimizes each. MDL is consistent; AIC over-counts with a
probability that does not vanish as N grows (the landing paper cites AIC, ref. [16]).
"""

from __future__ import annotations

import numpy as np

from radar.doa.covariance import as_snapshots, forward_backward, sample_covariance


def information_criteria(snapshots, fb: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """AIC(k) and MDL(k) for k = 0..M-1.

    Parameters
    ----------
    snapshots : (..., M, N) complex
    fb : bool
        Use the forward-backward averaged covariance (centro-symmetric arrays; the penalty is then only
        approximate).

    Returns
    -------
    aic, mdl : (..., M) float each
    """
    x = as_snapshots(snapshots)
    m, n = x.shape[-2:]
    r = sample_covariance(x)
    if fb:
        r = forward_backward(r)
    lam = np.linalg.eigvalsh(r)[..., ::-1]  # descending
    lam = np.maximum(lam, np.finfo(float).tiny)
    k = np.arange(m)
    # means of the M-k smallest eigenvalues: suffix sums over the descending list
    log_lam = np.log(lam)
    suffix_sum = np.cumsum(lam[..., ::-1], axis=-1)[..., ::-1]
    suffix_log = np.cumsum(log_lam[..., ::-1], axis=-1)[..., ::-1]
    count = m - k
    log_a = np.log(suffix_sum / count)
    log_g = suffix_log / count
    fit = n * count * (log_a - log_g)
    aic_k = 2 * fit + 2 * k * (2 * m - k)
    mdl_k = fit + 0.5 * k * (2 * m - k) * np.log(n)
    return aic_k, mdl_k


def aic(snapshots, fb: bool = False):
    """Number of sources by AIC: int, or (...,) int for batched snapshots (..., M, N)."""
    a, _ = information_criteria(snapshots, fb)
    out = np.argmin(a, axis=-1)
    return int(out) if out.ndim == 0 else out


def mdl(snapshots, fb: bool = False):
    """Number of sources by MDL: int, or (...,) int for batched snapshots (..., M, N)."""
    _, b = information_criteria(snapshots, fb)
    out = np.argmin(b, axis=-1)
    return int(out) if out.ndim == 0 else out
