"""Synthetic array snapshots for tests, figures and benchmarks: x = A s + n (landing paper eq. 17)."""

from __future__ import annotations

import numpy as np

from radar.array import ULA
from radar.errors import ConfigError


def complex_normal(rng: np.random.Generator, shape, variance: float = 1.0) -> np.ndarray:
    """Circular complex Gaussian samples of the given variance E|z|^2."""
    return (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) * np.sqrt(variance / 2)


def ula_snapshots(array: ULA, theta_rad, n_snapshots: int, element_snr_db, rng: np.random.Generator,
                  coherent: bool = False, relative_phase_rad=None) -> np.ndarray:
    """Snapshots of K sources on a ULA in unit-variance white noise.

    Parameters
    ----------
    array : ULA
    theta_rad : (..., K) float, radians from broadside; leading axes are trials.
    n_snapshots : int
    element_snr_db : float or (K,) float
        Per-source power over the per-element noise variance, dB.
    rng : numpy.random.Generator
    coherent : bool
        All sources carry the same waveform (multipath of one transmitter) with relative phases
        ``relative_phase_rad`` (K,) (default 0); otherwise independent complex Gaussian sources.

    Returns
    -------
    (..., M, N) complex
    """
    if not isinstance(array, ULA):
        raise ConfigError("array: ula_snapshots needs a radar.array.ULA")
    th = np.atleast_1d(np.asarray(theta_rad, dtype=float))
    k = th.shape[-1]
    amp = np.sqrt(10 ** (np.broadcast_to(np.asarray(element_snr_db, dtype=float), (k,)) / 10))
    a = np.swapaxes(array.steering_theta(th), -1, -2)  # (..., M, K)
    batch = th.shape[:-1]
    if coherent:
        ph = np.zeros(k) if relative_phase_rad is None else np.asarray(relative_phase_rad, dtype=float)
        s = complex_normal(rng, (*batch, 1, n_snapshots)) * (amp * np.exp(1j * ph))[:, None]
    else:
        s = complex_normal(rng, (*batch, k, n_snapshots)) * amp[:, None]
    return a @ s + complex_normal(rng, (*batch, array.n_elements, n_snapshots))
