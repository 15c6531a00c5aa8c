"""Sub-bin refinement of an FFT peak: the three-bin interpolators (Jacobsen's with Candan's correction, the
Gaussian log-magnitude parabola) and the least-squares fit of one tone to the bins around the peak, with the
real signal's negative-frequency image in the model."""

from __future__ import annotations

import numpy as np

from radar.numeric import tones


def _three_bin_delta(xm, x0, xp, *, jacobsen: bool, n_samples: int):
    """Sub-bin offset (in FFT bins) of the peak from three complex bins (..,) each.

    Jacobsen: delta = Re[(X_{k-1} - X_{k+1}) / (2 X_k - X_{k-1} - X_{k+1})], times Candan's correction
    tan(pi/N)/(pi/N) (E. Jacobsen, P. Kootsookos, IEEE SP Mag. 2007; C. Candan, IEEE SPL 2011). Otherwise
    the Gaussian interpolator: a parabola through the log magnitudes.
    """
    if jacobsen:
        den = 2 * x0 - xm - xp
        safe = np.where(np.abs(den) > 0, den, 1.0)
        delta = np.real((xm - xp) / safe)
        delta *= np.tan(np.pi / n_samples) / (np.pi / n_samples)
    else:
        tiny = np.finfo(float).tiny
        lm, l0, lp = (np.log(np.abs(v) + tiny) for v in (xm, x0, xp))
        den = 2 * l0 - lm - lp
        safe = np.where(den > 0, den, 1.0)
        delta = np.where(den > 0, (lp - lm) / (2 * safe), 0.0)
    return np.clip(delta, -0.5, 0.5)


def _band_columns(weights, omega, kbins, nfft: int, real: bool):
    """DFT of the windowed model tone at the bins ``kbins`` (m, B): (m, B, 2) real-model columns or (m, B).

    E+_k = sum_n w_n exp(j(omega - 2 pi k / N_fft) n), one FFT of w exp(j omega n) per signal;
    E-_k = sum_n w_n exp(j(-omega - 2 pi k / N_fft) n) = conj(E+ at bin -k) for a real window. The real
    model a cos + b sin has the columns C = (E+ + E-)/2 and S = (E+ - E-)/(2j), so the negative-frequency
    image is part of the model.
    """
    tone = tones(omega, weights.shape[0])
    tone *= weights
    full = np.fft.fft(tone, n=nfft, axis=-1)
    ep = np.take_along_axis(full, kbins % nfft, axis=-1)
    if not real:
        return ep
    em = np.conj(np.take_along_axis(full, (-kbins) % nfft, axis=-1))
    return np.stack([(ep + em) / 2, (ep - em) / 2j], axis=-1)


def _band_objective(xk, weights, omega, kbins, nfft: int, real: bool):
    """Concentrated least-squares objective of one tone fitted to the spectrum bins ``kbins``, (m,).

    Real: J = g^T G^{-1} g with g_i = Re sum conj(M_i) X, G_ij = Re sum conj(M_i) M_j over the model
    columns M = (C, S); complex: J = |sum conj(E+) X|^2 / sum |E+|^2.
    """
    cols = _band_columns(weights, omega, kbins, nfft, real)
    if not real:
        return np.abs(np.sum(np.conj(cols) * xk, axis=-1)) ** 2 / np.sum(np.abs(cols) ** 2, axis=-1)
    g = np.real(np.einsum("mbi,mb->mi", np.conj(cols), xk))
    gm = np.real(np.einsum("mbi,mbj->mij", np.conj(cols), cols))
    det = gm[:, 0, 0] * gm[:, 1, 1] - gm[:, 0, 1] ** 2
    det = np.where(det > 1e-12 * (gm[:, 0, 0] * gm[:, 1, 1] + 1e-300), det, np.inf)
    return (gm[:, 1, 1] * g[:, 0] ** 2 - 2 * gm[:, 0, 1] * g[:, 0] * g[:, 1] + gm[:, 0, 0] * g[:, 1] ** 2) / det


def _ml_refine(spec, k, weights, omega0, nfft: int, real: bool, half_band: int):
    """Maximize the band objective near ``omega0`` (m,) rad/sample by finite-difference Newton steps,
    each clipped to half a bin (2 pi / N), the result kept within one bin of ``omega0``.

    ``spec`` (m, n_bins) is the unnormalized windowed DFT of length ``nfft``; ``k`` (m,) the peak bins. The
    fit uses the 2 ``half_band`` + 1 bins around the peak (in units of the unpadded bin), so tones
    outside the band enter only through their sidelobes there.
    """
    n = weights.shape[0]
    pad = nfft // n
    nbins = spec.shape[-1]
    offsets = np.arange(-half_band * pad, half_band * pad + 1, pad)
    kb = k[:, None] + offsets[None, :]
    if real:  # reflect below DC / beyond Nyquist onto valid bins (conjugate symmetry)
        kb = np.abs(kb)
        kb = np.where(kb > nbins - 1, 2 * (nbins - 1) - kb, kb)
    else:
        kb = kb % nbins
    xk = np.take_along_axis(spec, kb, axis=-1)
    bin_rad = 2 * np.pi / n
    omega = omega0.copy()
    m = omega.shape[0]
    xk3, kb3 = np.concatenate([xk] * 3), np.concatenate([kb] * 3)
    for frac in (0.05, 0.01, 0.002, 0.0005):
        h = frac * bin_rad
        # the three probes of every signal in one evaluation (one FFT batch instead of three)
        j3 = _band_objective(xk3, weights, np.concatenate([omega - h, omega, omega + h]), kb3, nfft, real)
        jm, j0, jp = j3[:m], j3[m:2 * m], j3[2 * m:]
        curv = jm - 2 * j0 + jp
        concave = curv < 0
        step = np.where(concave, h * (jm - jp) / (2 * np.where(concave, curv, -1.0)), np.sign(jp - jm) * 0.25 * bin_rad)
        step = np.clip(step, -0.5 * bin_rad, 0.5 * bin_rad)
        omega = np.clip(omega + step, omega0 - bin_rad, omega0 + bin_rad)
    if real:
        omega = np.clip(omega, 1e-9, np.pi - 1e-9)
    return omega
