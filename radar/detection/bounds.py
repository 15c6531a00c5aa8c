"""What a beat estimator can reach: the Cramer-Rao bound on a real tone's frequency, and the closed-form
probability that the FFT peak is a false estimate, more than one bin from the tone (Mars paper Fig. 9)."""

from __future__ import annotations

import numpy as np
from scipy import special as _special


def crb_real_tone_hz2(snr, n_samples: int, sample_rate_hz: float):
    """Cramer-Rao bound on the variance of a real tone's frequency, Hz^2.

    CRB_real = 12 f_s^2 / ((2 pi)^2 SNR N (N^2 - 1)), SNR = A^2 / (2 sigma^2) linear (docs/conventions.md,
    the Rife-Boorstyn bound for a tone away from DC and Nyquist).

    Parameters
    ----------
    snr : float or array, linear (not dB)
    n_samples : int
    sample_rate_hz : float
    """
    snr = np.asarray(snr, dtype=float)
    n = float(n_samples)
    return 12.0 * sample_rate_hz**2 / ((2 * np.pi) ** 2 * snr * n * (n * n - 1.0))


def false_beat_probability(
    snr,
    n_samples: int,
    beat_hz: float,
    sample_rate_hz: float,
    *,
    n_phases: int = 4,
    n_grid: int = 1500,
) -> np.ndarray:
    """Probability that the FFT peak of a real tone in white Gaussian noise lies more than one bin from
    the tone (boxcar window, no zero padding): the outlier probability of Mars paper Fig. 9.

    Derivation. x_n = A cos(2 pi f0 n / f_s + phi) + w_n, w_n ~ N(0, sigma^2), SNR = A^2/(2 sigma^2). The
    rfft bins X_k = s_k(phi) + W_k are independent (the boxcar DFT of white noise is white): W_k is
    circular complex Gaussian with E|W_k|^2 = N sigma^2 for 0 < k < N/2, real with variance N sigma^2 at
    DC and Nyquist. s_k(phi) is the tone's DFT: the scalloped main lobe at the two bins around f0, the
    boxcar's sidelobe leakage into every other bin, and the negative-frequency image. So |X_k|^2 / (N
    sigma^2 / 2) is non-central chi-square with 2 degrees of freedom (1 at DC and Nyquist) and
    non-centrality |s_k|^2 / (N sigma^2 / 2): Rician magnitudes in the signal bins, nearly Rayleigh in
    the rest. With C the bins within one bin of f0 (they do not count as false) and F_k the CDFs,

        P_correct(phi) = int dF_C(m) prod_{k not in C} F_k(m),   F_C = prod_{k in C} F_k,

    the probability that the largest bin of C exceeds every other bin; integrated numerically over the
    signal-bin power m, averaged over the phase phi (uniform), P_false = 1 - P_correct.

    Parameters
    ----------
    snr : float or (S,) array, linear per-sample SNR
    n_samples : int
    beat_hz, sample_rate_hz : float
    n_phases : int
        Phase quadrature points (the phase matters only through the image and DC leakage).
    n_grid : int
        Points of the integration grid over the bin power.

    Returns
    -------
    p_false : float or (S,) array
    """
    snr_arr = np.atleast_1d(np.asarray(snr, dtype=float))
    n = int(n_samples)
    k0 = beat_hz * n / sample_rate_hz
    t = np.arange(n)
    bins = np.arange(n // 2 + 1)
    in_c = np.abs(bins - k0) <= 1.0
    real_bin = (bins == 0) | ((n % 2 == 0) & (bins == n // 2))
    dof = np.where(real_bin, 1.0, 2.0)
    # noise scale per bin: complex bins have E|W|^2 = N (sigma = 1) -> N/2 per real dimension
    scale = np.where(real_bin, float(n), n / 2.0)
    phases = (np.arange(n_phases) + 0.5) * 2 * np.pi / n_phases
    unit = np.fft.rfft(np.cos(2 * np.pi * k0 * t[None, :] / n + phases[:, None]), axis=-1)  # A = 1
    out = np.empty(snr_arr.shape)
    for i, s in enumerate(snr_arr):  # a handful of SNR points; the bins and the grid are vectorized
        lam = 2.0 * s * np.abs(unit) ** 2 / scale  # (phases, bins) non-centralities, A^2 = 2 SNR
        # grid over the bin power (units of N/2, sigma = 1) where the largest C bin has its mass
        lam_c = lam[:, in_c].max()
        coarse = np.linspace(0.0, lam_c + 60 + 20 * np.sqrt(1 + lam_c), 4000)
        f_coarse = np.prod(_special.chndtr(coarse[:, None], 2.0, lam[:, in_c].min(axis=0)[None, :]), axis=1)
        lo = coarse[max(np.searchsorted(f_coarse, 1e-13) - 1, 0)]
        f_coarse = np.prod(_special.chndtr(coarse[:, None], 2.0, lam[:, in_c].max(axis=0)[None, :]), axis=1)
        hi = coarse[min(np.searchsorted(f_coarse, 1 - 1e-13) + 1, coarse.size - 1)]
        m = np.linspace(lo, hi, n_grid)
        y = m[:, None] * (n / 2.0) / scale[None, :]
        weak = lam.max(axis=0) < 1e-9  # noise-only bins: central chi-square, closed form
        log_weak = np.sum(np.where(real_bin[weak][None, :],
                                   np.log(np.maximum(_special.erf(np.sqrt(y[:, weak] / 2)), 1e-300)),
                                   np.log1p(-np.exp(-y[:, weak] / 2) + 0.0)), axis=1) if weak.any() else 0.0
        strong_rest = (~in_c) & (~weak)
        p_correct = 0.0
        for j in range(n_phases):
            f_c = np.prod(_special.chndtr(y[:, in_c], dof[in_c], lam[j, in_c]), axis=1)
            cdf = np.clip(_special.chndtr(y[:, strong_rest], dof[strong_rest], lam[j, strong_rest]), 1e-300, 1.0)
            rest = np.exp(np.sum(np.log(cdf), axis=1) + log_weak)
            p_correct += np.sum(np.diff(f_c) * 0.5 * (rest[1:] + rest[:-1])) + f_c[0] * rest[0]
        out[i] = 1.0 - p_correct / n_phases
    out = np.clip(out, 0.0, 1.0)
    return out if np.ndim(snr) else float(out[0])


def is_false_estimate(beat_hat_hz, beat_hz: float, sample_rate_hz: float, n_samples: int):
    """(...,) bool: the estimate lies more than one FFT bin (f_s/N) from the true beat."""
    return np.abs(np.asarray(beat_hat_hz) - beat_hz) > sample_rate_hz / n_samples * (1 + 1e-9)
