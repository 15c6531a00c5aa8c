"""The interference in the frame's IF (``[[interference.sources]]``, radar.interference): its power over the thermal
noise at the single antenna (element 0) and at the array's output steered to the estimated nadir."""

from __future__ import annotations

import math

import numpy as np

from flightsim.estimators.base import Estimator, Output, flag
from radar.channel import noise_variance_w
from radar.frames import true_nadir_body
from radar.interference import i_over_n_db


class InterferenceLevel(Estimator):
    """``i_over_n_db``: element 0's interference power per IF sample (the white parts' expected power, the tones'
    mean over the frame) over the thermal noise k T_sys B_n; ``i_over_n_array_db``: the same at the output of the
    array's conventional beam towards the estimated nadir, w^H R_I w / (w^H w k T_sys B_n) with w the nadir's
    steering vector over elements 1..M and R_I the interference's covariance. Null with its ``_valid`` flag False
    where no interference reaches the element (or the beam), without an array (the array's), and in a reprocessed
    frame (the interference is not saved)."""

    name = "interference"
    optional = True
    requires = "[[interference.sources]]"
    outputs = (
        Output("i_over_n_db", "dB", "interference over thermal noise in the IF band, element 0",
               plot="plots/interference/i_over_n"),
        flag("i_over_n_valid", description="i_over_n_db is valid: interference reaches element 0"),
        Output("i_over_n_array_db", "dB", "interference over thermal noise at the array's nadir beam output",
               plot="plots/interference/i_over_n_array"),
        flag("i_over_n_array_valid", description="i_over_n_array_db is valid"),
    )

    @classmethod
    def enabled(cls, setup) -> bool:
        return getattr(setup, "interference", None) is not None

    @classmethod
    def enabled_by_config(cls, cfg) -> bool:
        return bool(cfg.interference.sources)

    def measure(self, inputs) -> dict:
        row = {"i_over_n_db": math.nan, "i_over_n_valid": False, "i_over_n_array_db": math.nan,
               "i_over_n_array_valid": False}
        intf = inputs.interference
        if intf is None:
            return row
        n = noise_variance_w(inputs.mode.fmcw, inputs.mode.receiver)
        single = i_over_n_db(float(intf.power_w()[0]), n)
        row.update(i_over_n_db=single, i_over_n_valid=bool(np.isfinite(single)))
        array = self.setup.array
        if array is not None and intf.noise_cov.shape[0] > 1:
            w = array.steering(true_nadir_body(inputs.r_radar_est), include_pattern=False)
            r = intf.covariance(np.arange(1, intf.noise_cov.shape[0]))
            out = float(np.real(np.conj(w) @ r @ w)) / float(np.real(np.conj(w) @ w))
            arr = i_over_n_db(out, n)
            row.update(i_over_n_array_db=arr, i_over_n_array_valid=bool(np.isfinite(arr)))
        return row
