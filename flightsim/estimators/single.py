"""The traditional single-antenna altimeter (element 0, co-located with the transmitter): the leading edge of
its range profile, with and without the slant correction from the attitude estimate, and its vertical speed
from the triangle's Doppler.

A triangle's up and down ramps are measured apart: the up ramp reads f_d / (2S/c) short, the down ramp as
much long (docs/conventions.md, Doppler), so their mean cancels the Doppler and half their difference gives
it. With ``processing.doppler_method = "beats"`` the Doppler comes from the ML-refined beat of each ramp
instead, one vertical speed per triangle (``vz_single_triangles_mps``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pyarrow as pa

from flightsim.estimators.base import Estimator, Measurement, Output, flag
from radar.constants import SPEED_OF_LIGHT_M_S
from radar.detection import boresight_tilt_rad, estimate_beats, vertical_range_m
from radar.imaging import first_return, noise_floor

_Z = np.array([0.0, 0.0, 1.0])


def vertical_speed(v_r, b_scene: np.ndarray, vel: np.ndarray):
    """Vertical speed from a radial velocity (> 0 closing) along the unit look direction b (scene):
    v_r = v . b, so v_z = (v_r - v_h . b_h) / b_z, with the horizontal velocity from navigation. A float
    for a float, an array for an array (a frame's triangles); NaN where v_r is not finite or the look
    is near horizontal."""
    v = np.asarray(v_r, dtype=float)
    if abs(b_scene[2]) < 1e-6:
        out = np.full(v.shape, math.nan)
    else:
        with np.errstate(invalid="ignore"):
            out = np.where(np.isfinite(v), (v - vel[0] * b_scene[0] - vel[1] * b_scene[1]) / b_scene[2], math.nan)
    return float(out) if out.ndim == 0 else out


def single_antenna(cube, p) -> tuple[float, float, np.ndarray]:
    """Range (leading edge of the first strong return, metres) and radial velocity (m/s, > 0 closing) of a
    one-element cube, and its ramp-mean power profile; ``p`` is the scenario's ``[processing]``."""
    power = np.abs(cube.spectra[0]) ** 2  # (R, F)
    prof = power.mean(axis=0)
    sign = cube.ramp_sign

    def edge(pw):
        if p.single_method == "peak":  # the FFT altimeter: the strongest return, interpolated in dB
            i = int(np.argmax(pw))
            if not 0 < i < pw.size - 1:
                return float(cube.range_m[i])
            l0, l1, l2 = 10 * np.log10(np.maximum(pw[i - 1:i + 2], 1e-300))
            den = l0 - 2 * l1 + l2
            off = 0.5 * (l0 - l2) / den if den < 0 else 0.0
            return float(cube.range_m[i] + np.clip(off, -0.5, 0.5) * cube.bin_m)
        floor = noise_floor(pw[None])
        thr = p.single_threshold_db
        if p.single_dynamic_range_db is not None:
            peak_db = 10 * math.log10(max(float(pw.max()), 1e-300) / max(float(floor[0, 0]), 1e-300))  # silence: 0
            thr = max(thr, peak_db - p.single_dynamic_range_db)
        r, _, pk = first_return(pw[None], cube.range_m, None, thr, 0.0, cube.kernel_width_m, floor, cube.kernel)
        return float(r[0]) if pk[0] >= 0 else math.nan

    if sign is not None and np.any(sign > 0) and np.any(sign < 0):
        r_up, r_dn = edge(power[sign > 0].mean(axis=0)), edge(power[sign < 0].mean(axis=0))
        mean = 0.5 * (r_up + r_dn)
        f_d = 0.5 * (r_dn - r_up) * cube.beat_hz_per_m
        return mean, f_d * SPEED_OF_LIGHT_M_S / (2 * cube.carrier_hz), prof
    return edge(prof), math.nan, prof


def triangle_radial_speeds(x0: np.ndarray, fm, receiver, min_range_m: float) -> np.ndarray:
    """(n_triangles,) radial velocities (m/s, > 0 closing) of element 0's IF ``x0`` (R, N), one per triangle:
    f_d = (f_b2 - f_b1) / 2 from the strongest peak of each ramp (ML-refined FFT beat,
    radar.detection.estimate_beats), v_r = f_d c / (2 f_c) = (f_b2 - f_b1) lambda / 4."""
    gate = max(fm.beat_hz(min_range_m), receiver.highpass_hz or 0.0)
    beats = estimate_beats(x0, fm.sample_rate_hz, window="hann", min_beat_hz=float(gate))  # (R,)
    n = (len(beats) // 2) * 2
    up, down = beats[0:n:2], beats[1:n:2]  # ramps 0, 2, ... rise; 1, 3, ... fall
    return (down - up) * fm.wavelength_m / 4.0


TRIANGLES = Output("vz_single_triangles_mps", "m/s", "single antenna vertical speed of each triangle, (f_b2 - f_b1) "
                   "lambda / 4 converted like the frame's", pa.list_(pa.float64()), truth="vz_true_mps")


class SingleAntenna(Estimator):
    """``agl_single_m`` (raw slant range, scored against nearest_in_beam_m), ``agl_slant_corrected_m``
    (times the cosine of the estimated boresight tilt, against agl_true_m), ``vz_single_mps``."""

    name = "single"
    outputs = (
        Output("agl_single_m", "m", "single-antenna altimeter, raw (null when invalid)", truth="nearest_in_beam_m",
               also_against=("agl_true_m",), quantity="agl", plot="plots/agl/single"),
        flag("agl_single_valid", description="single-antenna estimate valid"),
        Output("agl_slant_corrected_m", "m", "single antenna with the slant correction from the attitude estimate",
               truth="agl_true_m", quantity="agl", plot="plots/agl/slant_corrected"),
        Output("vz_single_mps", "m/s", "single-antenna vertical speed from the frame's Doppler, up positive (null "
               "when invalid)", truth="vz_true_mps", quantity="vz", plot="plots/vz/single"),
        flag("vz_single_valid", description="single-antenna vertical speed valid"),
    )

    @classmethod
    def outputs_for(cls, setup):
        return cls.outputs + ((TRIANGLES,) if setup.processing.doppler_method == "beats" else ())

    def measure(self, inputs) -> Measurement:
        p, mode = self.setup.processing, inputs.mode
        fm = mode.fmcw
        cube0 = dataclasses.replace(inputs.cube, spectra=inputs.cube.spectra[:1])
        b_est = inputs.r_radar_est @ _Z  # boresight from the attitude estimate
        vel = inputs.velocity_m_s
        rng_single, vr_edges, prof0 = single_antenna(cube0, p)
        # up and down edges further apart than the largest plausible Doppler belong to different returns
        valid = bool(np.isfinite(rng_single) and p.single_min_range_m < rng_single <= mode.radar.max_range_m
                     and not abs(vr_edges) > p.max_radial_speed_m_s)
        vr_single = vr_edges
        vr_triangles = None
        if p.doppler_method == "beats" and fm.shape == "triangle":
            vr_triangles = triangle_radial_speeds(inputs.if_samples[0], fm, mode.receiver, p.single_min_range_m)
            vr_single = float(np.mean(vr_triangles)) if vr_triangles.size else math.nan
            if abs(vr_single) > p.max_radial_speed_m_s:
                vr_single = math.nan
        att = inputs.attitude_estimate_rad
        tilt = float(boresight_tilt_rad(att[0], att[1]))
        row = {"agl_single_m": rng_single if valid else math.nan, "agl_single_valid": valid,
               "agl_slant_corrected_m": float(vertical_range_m(rng_single, tilt)) if valid else math.nan,
               "vz_single_mps": vertical_speed(vr_single, b_est, vel) if valid else math.nan}
        row["vz_single_valid"] = bool(math.isfinite(row["vz_single_mps"]))
        if vr_triangles is not None:
            # each triangle converted like the frame (no plausibility gate on one triangle); NaN when the
            # single antenna's range is invalid
            row["vz_single_triangles_mps"] = (vertical_speed(vr_triangles, b_est, vel).tolist() if valid
                                              else [math.nan] * len(vr_triangles))
        return Measurement(row, {"beat_spectrum_db": 10 * np.log10(np.maximum(prof0, 1e-30)),
                                 "beat_range_axis_m": cube0.range_m})
