"""Timing of single DOA estimates (the benchmark's goal: MUSIC within 1 ms for 8 elements and 1024
snapshots): one estimate = sample covariance, eigendecomposition and the search, on one snapshot block."""

from __future__ import annotations

import time

import numpy as np

from radar.array import ULA
from radar.errors import ConfigError


def benchmark_music(n_elements: int = 8, n_snapshots: int = 1024, repeats: int = 200,
                    rng: np.random.Generator | None = None) -> dict:
    """Seconds per MUSIC (grid + Newton), root-MUSIC and ESPRIT estimate of one source.

    Returns
    -------
    dict with ``music_s``, ``root_music_s``, ``esprit_s`` (median over ``repeats``, seconds per
    estimate), ``n_elements``, ``n_snapshots``, ``repeats``.
    """
    from radar.doa.rotational import esprit
    from radar.doa.subspace import music, root_music

    if not (isinstance(repeats, int) and repeats >= 1):
        raise ConfigError(f"repeats: must be a positive integer, got {repeats!r}")
    rng = np.random.default_rng(0) if rng is None else rng
    ula = ULA(n_elements)
    a = ula.steering_theta(np.radians(17.3))
    s = (rng.standard_normal(n_snapshots) + 1j * rng.standard_normal(n_snapshots)) / np.sqrt(2)
    noise = (rng.standard_normal((n_elements, n_snapshots)) + 1j * rng.standard_normal((n_elements, n_snapshots)))
    x = np.outer(a, s) * np.sqrt(10) + noise / np.sqrt(2)
    out = {"n_elements": n_elements, "n_snapshots": n_snapshots, "repeats": repeats}
    for key, fn in (("music_s", music), ("root_music_s", root_music), ("esprit_s", esprit)):
        fn(x, ula, 1)
        times = np.empty(repeats)
        for i in range(repeats):
            t0 = time.perf_counter()
            fn(x, ula, 1)
            times[i] = time.perf_counter() - t0
        out[key] = float(np.median(times))
    return out
