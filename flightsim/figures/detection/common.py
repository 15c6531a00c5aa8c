"""What the detection figures of both papers share: the Monte Carlo trials' signals and noise, confidence
intervals and threshold crossings (the plotting import is :func:`flightsim.figures.pyplot`).

Beat signals come from :func:`radar.synthesis.beat_signal` (noise-free, unit amplitude, complex IF). Monte
Carlo trials rotate the path phases (a_k exp(j phi)) and add white Gaussian noise at the stated per-sample
SNR (docs/conventions.md), batched as an array axis.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from radar.constants import SPEED_OF_LIGHT_M_S
from radar.paths import PathSet
from radar.synthesis import beat_signal
from radar.waveform import FMCWParams

C = SPEED_OF_LIGHT_M_S


def unit_iq(params: FMCWParams, ranges_m, *, n_ramps: int = 1, radial_velocity_m_s=0.0) -> np.ndarray:
    """(R, n_ramps, N) complex: noise-free unit-amplitude complex IF of one path per range (elements =
    ranges), from :func:`radar.synthesis.beat_signal`."""
    ranges_m = np.atleast_1d(np.asarray(ranges_m, dtype=float))
    r = ranges_m.size
    iq = dataclasses.replace(params, sampling="iq")
    paths = PathSet(n_elements=r, element=np.arange(r), delay_s=2 * ranges_m / C,
                    delay_rate=np.broadcast_to(-2 * np.asarray(radial_velocity_m_s, dtype=float) / C, (r,)),
                    amplitude=np.ones(r, dtype=complex))
    return beat_signal(iq, paths, n_ramps=n_ramps)


def trials_real(z: np.ndarray, phases: np.ndarray) -> np.ndarray:
    """sqrt(2) Re(z exp(j phi)): real IF of unit power for each trial phase; z (G, N), phases (G, T) ->
    (G, T, N)."""
    c, s = np.cos(phases)[..., None], np.sin(phases)[..., None]
    return math.sqrt(2.0) * (z.real[:, None, :] * c - z.imag[:, None, :] * s)


def add_noise(x: np.ndarray, snr, rng: np.random.Generator) -> np.ndarray:
    """x of unit signal power plus white Gaussian noise of variance 1/SNR (complex: E|n|^2 = 1/SNR)."""
    sd = 1.0 / np.sqrt(np.asarray(snr, dtype=float))
    sd = np.reshape(sd, sd.shape + (1,) * (x.ndim - sd.ndim)) if sd.ndim else sd
    if np.iscomplexobj(x):
        return x + sd * math.sqrt(0.5) * (rng.standard_normal(x.shape) + 1j * rng.standard_normal(x.shape))
    return x + sd * rng.standard_normal(x.shape)


def mean_ci(values: np.ndarray, axis: int = -1):
    """Mean and its 95% confidence interval (normal approximation) along ``axis``."""
    m = values.mean(axis=axis)
    half = 1.96 * values.std(axis=axis, ddof=1) / math.sqrt(values.shape[axis])
    return m, m - half, m + half


def wilson_ci(k, n):
    """95% Wilson score interval of a binomial proportion k/n."""
    k = np.asarray(k, dtype=float)
    z = 1.96
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return np.maximum(centre - half, 0.0), np.minimum(centre + half, 1.0)


def crossing_snr_db(snr_db: np.ndarray, err: np.ndarray, level: float) -> float:
    """Lowest SNR above which ``err`` stays <= level, interpolated in log(err) between grid points."""
    above = np.nonzero(err > level)[0]
    if above.size == 0:
        return float(snr_db[0])
    i = above[-1]
    if i == err.size - 1:
        return float("nan")
    e0, e1 = np.log(max(err[i], 1e-300)), np.log(max(err[i + 1], 1e-300))
    frac = (np.log(level) - e0) / (e1 - e0) if e1 != e0 else 0.0
    return float(snr_db[i] + frac * (snr_db[i + 1] - snr_db[i]))
