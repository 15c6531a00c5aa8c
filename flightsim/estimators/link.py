"""The frame's link: the single antenna's per-sample IF SNR and the path counts; and, with
``processing.snr_reference``, the Mars paper's closed-form SNR at the true altitude beside it."""

from __future__ import annotations

import math

import numpy as np

from flightsim.estimators.base import Estimator, Output, count
from radar.budget import snr_eq10_db
from radar.channel import noise_variance_w

_DOWN = np.array([[0.0, 0.0, -1.0]])


class Link(Estimator):
    """``snr_db``: the incoherent signal power of element 0's paths (after the receiver's loss) over the IF noise
    variance (docs/conventions.md, SNR); ``n_paths`` and ``n_nlos_paths`` of the frame, all elements."""

    name = "link"
    outputs = (
        Output("snr_db", "dB", "per-sample IF SNR of element 0: the power of all its paths over the IF noise variance",
               plot="plots/snr_db"),
        count("n_paths", "paths of the frame, all elements"),
        count("n_nlos_paths", "paths that are not the LOS"),
    )

    def measure(self, inputs) -> dict:
        paths, mode = inputs.paths, inputs.mode
        sel = paths.element == 0
        p_sig = float(np.sum(np.abs(paths.amplitude[sel]) ** 2)) * 10 ** (-mode.receiver.loss_db / 10)
        p_noise = noise_variance_w(mode.fmcw, mode.receiver)
        return {"snr_db": 10 * math.log10(p_sig / p_noise) if p_sig > 0 else math.nan,
                "n_paths": int(paths.n_paths), "n_nlos_paths": int(np.sum(~paths.is_los))}


class SnrReference(Estimator):
    """``snr_eq10_db``: the Mars paper's eqs. (9)-(10) at agl_true_m for the sigma0 at normal incidence of the
    material straight below, with k T_sys B_n noise: what the link budget promises, beside snr_db."""

    name = "snr_reference"
    flag = "snr_reference"
    outputs = (Output("snr_eq10_db", "dB", "Mars paper eqs. (9)-(10) at agl_true_m, k T_sys B_n noise"),)

    def measure(self, inputs) -> dict:
        mode, agl = inputs.mode, inputs.truth.agl_true_m
        below = self.setup.caster.cast(inputs.antenna_m[None], _DOWN)
        mat = mode.materials.get(int(np.asarray(below.material)[0])) if np.isfinite(below.distance[0]) else None
        if mat is None or not np.isfinite(agl):
            return {}
        s0 = float(mat.sigma0_of(np.zeros(1))[0])
        fm = mode.fmcw
        return {"snr_eq10_db": float(snr_eq10_db(mode.radar.budget, fm.wavelength_m, fm.effective_noise_bandwidth_hz,
                                                 agl, 10 * math.log10(s0), form="tsys"))}
