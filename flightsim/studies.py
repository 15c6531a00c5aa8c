"""Built-in sweep studies: Monte Carlo experiments on the radar models, run by :mod:`flightsim.sweep`.

A study is a function ``(params: dict, seed: int) -> dict[str, float | int | str | bool]``: one row of
metrics for one run. Its parameters are validated by a pydantic model (``StrictModel``, unknown keys are
errors) before a sweep starts, so a typo in a sweep file is a one-line error rather than a failed run;
values a model accepts but the radar refuses (a range beyond the sweep's limit) fail that run only.

Studies
-------
``beat_snr``
    One radar over flat ground: the per-sample SNR measured on the receiver's samples against the one
    requested, and the range error of the beat-frequency estimate (:func:`beat_snr`).
``pitch_doppler``
    The Mars altimeter on an aircraft cruising level with a pitch: the Doppler of the boresight's return,
    the range error of a triangle and of a sawtooth (the range-Doppler coupling) and the triangle's
    vertical-speed error, each beside its closed form (:func:`pitch_doppler`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from flightsim.config import StrictModel, validate
from flightsim.errors import UserError
from radar.channel import ReceiverParams, noise_variance_w, receive
from radar.constants import SPEED_OF_LIGHT_M_S
from radar.detection import estimate_beats, sawtooth_range_bias_m, sawtooth_range_m, triangle_range_velocity
from radar.frames import body_to_scene
from radar.paths import PathSet
from radar.synthesis import beat_signal
from radar.waveform import FMCWParams

Row = dict[str, float | int | str | bool]


class MarsRadarParams(StrictModel):
    """The sweep and receiver of a study's radar. Defaults: the Mars altimeter (Mars paper, Table II and
    Sec. III: 24.15 GHz, B = 72.6 MHz, f_m = 66.7 Hz, f_s = 400 kS/s, N = 1024, real samples)."""

    carrier_hz: float = Field(24.15e9, gt=0)
    sweep_bandwidth_hz: float = Field(72.6e6, gt=0)
    modulation_hz: float = Field(66.7, gt=0)
    sample_rate_hz: float = Field(400e3, gt=0)
    samples_per_ramp: int = Field(1024, ge=8)
    shape: Literal["triangle", "sawtooth"] = "triangle"
    sampling: Literal["real", "iq"] = "real"
    max_range_m: float | None = Field(None, gt=0)
    noise_figure_db: float = Field(6.0, ge=0)
    antenna_temperature_k: float = Field(210.0, ge=0)

    def fmcw(self) -> FMCWParams:
        return FMCWParams(
            carrier_hz=self.carrier_hz, sweep_bandwidth_hz=self.sweep_bandwidth_hz,
            modulation_hz=self.modulation_hz, sample_rate_hz=self.sample_rate_hz, shape=self.shape,
            sampling=self.sampling, samples_per_ramp=self.samples_per_ramp, max_range_m=self.max_range_m,
        )

    def receiver(self) -> ReceiverParams:
        return ReceiverParams(noise_figure_db=self.noise_figure_db, antenna_temperature_k=self.antenna_temperature_k)


class BeatSnrParams(MarsRadarParams):
    """Parameters of :func:`beat_snr`: the Mars altimeter (:class:`MarsRadarParams`) 1 km above flat
    ground, 10 dB per-sample SNR."""

    altitude_m: float = Field(1000.0, gt=0)
    snr_db: float | None = None
    power_w: float | None = Field(None, gt=0)
    trials: int = Field(64, ge=1, le=1_000_000)
    window: Literal["hann", "boxcar"] = "hann"
    method: Literal["fast", "exact"] = "fast"

    @model_validator(mode="after")
    def _one_power(self):
        if self.snr_db is not None and self.power_w is not None:
            raise ValueError("give snr_db or power_w, not both")
        return self


@dataclass(frozen=True)
class Study:
    """A built-in study: its function and the model that validates its parameters."""

    name: str
    function: Callable[[dict[str, Any], int], Row]
    params_model: type[StrictModel]

    def validate(self, params: dict[str, Any], source: str) -> StrictModel:
        """The validated parameters; a bad one is a one-line :class:`flightsim.errors.UserError`."""
        return validate(self.params_model, params, source)


def _fallback_estimate_beat(x: np.ndarray, sample_rate_hz: float, window: str) -> np.ndarray:
    """FFT peak with a three-point parabola on the log magnitude, per row.

    Parameters
    ----------
    x : (trials, N) float or complex
        One ramp per row.
    sample_rate_hz : float
    window : {"hann", "boxcar"}

    Returns
    -------
    (trials,) float, Hz
        Beat estimate of every row; |f| for I/Q input (a triangle's down-ramp beats are negative).
        Bins 0 and, for real input, N/2 are excluded from the peak search (DC and Nyquist).
    """
    n = x.shape[-1]
    w = np.hanning(n) if window == "hann" else np.ones(n)
    if np.iscomplexobj(x):
        mag = np.abs(np.fft.fft(x * w, axis=-1))
        freqs_bins = np.fft.fftfreq(n) * n
        lo, hi = 1, n - 1  # exclude DC; the neighbours of bin k are k -+ 1 modulo n
    else:
        mag = np.abs(np.fft.rfft(x * w, axis=-1))
        freqs_bins = np.arange(mag.shape[-1], dtype=float)
        lo, hi = 1, mag.shape[-1] - 2
    search = mag[:, lo:hi + 1]
    k = lo + np.argmax(search, axis=-1)
    rows = np.arange(x.shape[0])
    size = mag.shape[-1]
    tiny = np.finfo(float).tiny
    lm = np.log(mag[rows, (k - 1) % size] + tiny)
    l0 = np.log(mag[rows, k] + tiny)
    lp = np.log(mag[rows, (k + 1) % size] + tiny)
    den = lm - 2.0 * l0 + lp
    delta = np.where(den < 0, 0.5 * (lm - lp) / np.where(den < 0, den, -1.0), 0.0)
    delta = np.clip(delta, -0.5, 0.5)
    return np.abs(freqs_bins[k] + delta) * sample_rate_hz / n


def _estimate_beats(x: np.ndarray, sample_rate_hz: float, window: str) -> tuple[np.ndarray, str]:
    """(trials,) beat estimates in Hz (magnitudes) and the estimator's name.

    Uses ``radar.detection.estimate_beat`` (boxcar window, sub-bin refinement) when it exists, else the
    local FFT-peak fallback :func:`_fallback_estimate_beat`.
    """
    try:
        from radar.detection import estimate_beat
    except ImportError:
        return _fallback_estimate_beat(x, sample_rate_hz, window), f"fft_parabolic_log_{window}"
    try:  # one call for all trials if it takes (trials, N); its contract promises one ramp -> one float
        out = np.asarray(estimate_beat(x, sample_rate_hz, window="boxcar", interpolate=True), dtype=float)
    except Exception:
        out = None
    if out is None or out.shape != (x.shape[0],):
        out = np.array([estimate_beat(row, sample_rate_hz, window="boxcar", interpolate=True) for row in x])
    return np.abs(out), "radar.detection.estimate_beat"


def beat_crb_hz2(sample_rate_hz: float, snr: float, n: int, sampling: str) -> float:
    """Cramér–Rao bound on the frequency variance of one tone in white noise, Hz^2.

    Real tone: CRB = 12 f_s^2 / ((2 pi)^2 SNR N (N^2 - 1)) with SNR = A^2 / (2 sigma^2), the per-sample
    SNR (docs/conventions.md); a complex tone has half of it, 6 f_s^2 / ((2 pi)^2 SNR N (N^2 - 1)).
    """
    factor = 12.0 if sampling == "real" else 6.0
    return factor * sample_rate_hz**2 / ((2.0 * math.pi) ** 2 * snr * n * (n * n - 1.0))


def noise_free_ramps(radar: FMCWParams, paths: PathSet, n_ramps: int, method: str) -> np.ndarray:
    """(n_ramps, N) noise-free IF of element 0 for static paths (delay rate 0), one period synthesized.

    With a constant delay, ramp r's phase polynomial depends only on its start frequency and slope
    (:func:`radar.synthesis.ramp_coefficients`), i.e. on r modulo the ramps per period, so the ramps of
    one period are tiled: the same numbers as ``beat_signal(..., n_ramps=n_ramps)``, at a fraction of its
    cost.
    """
    if np.any(paths.delay_rate != 0):
        return beat_signal(radar, paths, n_ramps=n_ramps, method=method)[0]
    period = beat_signal(radar, paths, n_ramps=min(n_ramps, radar.ramps_per_period), method=method)[0]
    reps = -(-n_ramps // period.shape[0])
    return np.tile(period, (reps, 1))[:n_ramps]


def beat_snr(params: dict[str, Any], seed: int) -> Row:
    """Per-sample SNR and range error over flat ground, ``trials`` ramps in one batch.

    The ground is one path at the nadir delay ``2 h / c`` with a random phase (drawn from the run's
    generator) and the received power ``power_w``, or ``snr_db`` times the noise power
    ``k T_sys B_n`` (:func:`radar.channel.noise_variance_w`; the per-sample SNR of docs/conventions.md, landing paper
    eq. 25). ``trials`` consecutive ramps go through :func:`radar.channel.receive` in one call (no
    coupling, high-pass, loss or ADC), so each ramp is one trial with its own noise.

    Measured SNR: signal power from the noise-free synthesis (:func:`radar.synthesis.beat_signal` of the
    same paths and ramps, :func:`noise_free_ramps`), noise power from the receiver's output minus that
    signal, both averaged over all samples of all trials.

    Range: each ramp's beat is estimated (``radar.detection.estimate_beat`` when it exists, else an FFT
    peak with a parabola on the log spectrum: the row's ``estimator``), converted with
    :meth:`FMCWParams.range_from_beat_m` and compared with ``altitude_m``. ``p_false`` is the fraction of
    trials whose beat is more than one FFT bin from the true beat (the Mars paper's "false estimation",
    Fig. 9); ``range_crb_m`` is sqrt(CRB) of the beat (:func:`beat_crb_hz2`) over the beat per metre.

    Parameters
    ----------
    params : dict
        Fields of :class:`BeatSnrParams`.
    seed : int
        Seed of the run's ``numpy.random.Generator`` (phase and noise).

    Returns
    -------
    dict
        ``snr_db_requested, snr_db_measured, snr_error_db, signal_power_w, noise_power_w, beat_true_hz,
        range_error_mean_m, range_error_std_m, range_rmse_m, range_error_max_m, range_crb_m,
        range_bin_m, p_false, n_samples, estimator``.
    """
    p = BeatSnrParams.model_validate(params)
    radar = p.fmcw()
    if p.altitude_m > radar.max_unambiguous_range_m * (1 + 1e-12):
        raise UserError(
            f"altitude_m: {p.altitude_m:g} m is beyond what this sweep can measure "
            f"({radar.max_unambiguous_range_m:.6g} m)"
        )
    receiver = p.receiver()
    noise_w = noise_variance_w(radar, receiver)
    power_w = p.power_w if p.power_w is not None else noise_w * 10.0 ** ((10.0 if p.snr_db is None else p.snr_db) / 10)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2.0 * math.pi)
    paths = PathSet.single_element(2.0 * p.altitude_m / SPEED_OF_LIGHT_M_S, math.sqrt(power_w) * np.exp(1j * phase))

    y = receive(radar, paths, receiver, rng, n_ramps=p.trials, method=p.method)[0]  # (trials, N)
    s = noise_free_ramps(radar, paths, p.trials, p.method)
    signal_w = float(np.mean(np.abs(s) ** 2))
    noise_meas_w = float(np.mean(np.abs(y - s) ** 2))

    beats, estimator = _estimate_beats(y, radar.sample_rate_hz, p.window)
    beat_true = abs(float(radar.beat_hz(p.altitude_m)))
    err = radar.range_from_beat_m(beats) - p.altitude_m
    snr = power_w / noise_w
    crb_m = math.sqrt(beat_crb_hz2(radar.sample_rate_hz, snr, radar.n_samples, radar.sampling)) / radar.beat_hz_per_m
    return {
        "snr_db_requested": 10.0 * math.log10(snr),
        "snr_db_measured": 10.0 * math.log10(signal_w / noise_meas_w),
        "snr_error_db": 10.0 * math.log10(signal_w / noise_meas_w) - 10.0 * math.log10(snr),
        "signal_power_w": signal_w,
        "noise_power_w": noise_meas_w,
        "beat_true_hz": beat_true,
        "range_error_mean_m": float(np.mean(err)),
        "range_error_std_m": float(np.std(err)),
        "range_rmse_m": float(np.sqrt(np.mean(err**2))),
        "range_error_max_m": float(np.max(np.abs(err))),
        "range_crb_m": crb_m,
        "range_bin_m": radar.fft_bin_range_m,
        "p_false": float(np.mean(np.abs(beats - beat_true) > radar.fft_bin_hz)),
        "n_samples": radar.n_samples,
        "estimator": estimator,
    }


class PitchDopplerParams(MarsRadarParams):
    """Parameters of :func:`pitch_doppler`: the Mars altimeter (:class:`MarsRadarParams`, designed for
    3 km) on the Mars airplane cruising level at its cruise airspeed, 58 m/s, 1.5 km above flat ground (the
    shipped Mars scenarios' cruise), at 10 dB per-sample SNR. ``trials`` triangles (or up ramps), each with
    its own scatterer phase and noise."""

    max_range_m: float | None = Field(3000.0, gt=0)
    altitude_m: float = Field(1500.0, gt=0)
    pitch_deg: float = Field(0.0, ge=-60.0, le=60.0)
    horizontal_speed_m_s: float = Field(58.0, ge=0)
    vertical_speed_m_s: float = 0.0
    snr_db: float = 10.0
    trials: int = Field(32, ge=2, le=100_000)
    method: Literal["fast", "exact"] = "fast"


def pitch_doppler(params: dict[str, Any], seed: int) -> Row:
    """Doppler, range and vertical speed of a pitched aircraft cruising over flat ground (Mars paper eq. 11).

    Geometry (docs/conventions.md): heading North with roll 0, the body-fixed nadir boresight is
    ``body_to_scene(0, psi, 0) @ (0, 0, 1)``; the ground's return is one path along it, at the slant range
    h / cos psi, with the delay rate -2 v_r / c of the velocity (0, v_h, v_z) along the boresight, so nose-up
    pitch closes: v_r = v_h sin psi - v_z cos psi. The closed forms beside each measurement are written from
    that formula, the measurements from the rotation and the signal alone.

    Each trial is one triangle (an up and a down ramp) or one sawtooth up ramp through
    :func:`radar.channel.receive` (trials are the receive elements of one call: each its own scatterer phase
    and noise, all at the same slant range when the ramp starts). The beats are
    :func:`radar.detection.estimate_beats`' (boxcar, least-squares refinement); a triangle gives range and
    v_r by :func:`radar.detection.triangle_range_velocity`, a sawtooth its up-ramp range
    (:func:`radar.detection.sawtooth_range_m`) and no Doppler (its metrics are NaN). The vertical speed is
    v_z = (v_r - v_h . b_h) / b_z with the true attitude and horizontal velocity.

    The range truth is the slant range at the mean of the ramps' sample windows' centres. Closed forms:
    Doppler 2 v_r f_c / c; range error 0 for a triangle (its mean beat cancels f_d), -v_r f_c / S for a
    sawtooth (:func:`radar.detection.sawtooth_range_bias_m`). What the closed forms leave out: the range
    shrinks by v_r T/2 between a triangle's up and down ramps, so (f_b2 - f_b1)/2 reads f_d (1 - B / 2 f_c),
    0.15 % low with the Mars sweep; and the windows' instantaneous carriers are not f_c (the up window sits
    below it, the down window above), which leaves the triangle's range a few centimetres of f_d in it.

    Returns
    -------
    dict
        ``radial_velocity_closed_form_mps, radial_velocity_mps, doppler_hz, doppler_std_hz,
        doppler_closed_form_hz, doppler_error_hz, range_true_m, range_m, range_error_m, range_error_std_m,
        range_error_closed_form_m, vz_error_mps, vz_rmse_mps, beat_up_hz, snr_db_requested``.
    """
    p = PitchDopplerParams.model_validate(params)
    radar, receiver = p.fmcw(), p.receiver()
    psi = math.radians(p.pitch_deg)
    look = body_to_scene(0.0, psi, 0.0) @ np.array([0.0, 0.0, 1.0])  # radar -> ground, ENU
    velocity = np.array([0.0, p.horizontal_speed_m_s, p.vertical_speed_m_s])
    v_r = float(velocity @ look)
    slant_m = float(p.altitude_m / -look[2])
    n_ramps = radar.ramps_per_period
    design_m = radar.max_range_m if radar.max_range_m is not None else radar.max_unambiguous_range_m
    farthest_m = max(slant_m, slant_m - v_r * n_ramps * radar.ramp_duration_s)
    if farthest_m > design_m * (1 + 1e-12):
        raise UserError(
            f"altitude_m, pitch_deg: the slant range {farthest_m:.6g} m is beyond the range the radar is "
            f"designed for ({design_m:.6g} m, max_range_m)"
        )
    rng = np.random.default_rng(seed)
    power_w = noise_variance_w(radar, receiver) * 10.0 ** (p.snr_db / 10)
    paths = PathSet(
        n_elements=p.trials, element=np.arange(p.trials), delay_s=np.full(p.trials, 2.0 * slant_m / SPEED_OF_LIGHT_M_S),
        delay_rate=np.full(p.trials, -2.0 * v_r / SPEED_OF_LIGHT_M_S),
        amplitude=math.sqrt(power_w) * np.exp(1j * rng.uniform(0.0, 2.0 * math.pi, p.trials)),
    )
    y = receive(radar, paths, receiver, rng, n_ramps=n_ramps, method=p.method)  # (trials, ramps, N)
    beats = np.abs(estimate_beats(y, radar.sample_rate_hz))  # an I/Q down ramp's beat is negative
    t_ref = float(np.mean(radar.ramp_duration_s * np.arange(n_ramps)) + np.mean(radar.sample_times_s))
    range_true = slant_m - v_r * t_ref
    v_r_closed = p.horizontal_speed_m_s * math.sin(psi) - p.vertical_speed_m_s * math.cos(psi)
    nan = np.full(p.trials, math.nan)
    if radar.shape == "triangle":
        range_est, v_est = triangle_range_velocity(beats[:, 0], beats[:, 1], radar)
        vz_err = (v_est - velocity[:2] @ look[:2]) / look[2] - p.vertical_speed_m_s
        bias_closed = 0.0
    else:
        range_est, v_est, vz_err = sawtooth_range_m(beats[:, 0], radar), nan, nan
        bias_closed = float(sawtooth_range_bias_m(v_r_closed, radar))
    doppler = radar.doppler_hz(v_est)
    doppler_closed = float(radar.doppler_hz(v_r_closed))
    err = range_est - range_true
    return {
        "radial_velocity_closed_form_mps": v_r_closed,
        "radial_velocity_mps": float(np.mean(v_est)),
        "doppler_hz": float(np.mean(doppler)),
        "doppler_std_hz": float(np.std(doppler, ddof=1)),
        "doppler_closed_form_hz": doppler_closed,
        "doppler_error_hz": float(np.mean(doppler)) - doppler_closed,
        "range_true_m": range_true,
        "range_m": float(np.mean(range_est)),
        "range_error_m": float(np.mean(err)),
        "range_error_std_m": float(np.std(err, ddof=1)),
        "range_error_closed_form_m": bias_closed,
        "vz_error_mps": float(np.mean(vz_err)),
        "vz_rmse_mps": float(np.sqrt(np.mean(vz_err**2))),
        "beat_up_hz": float(np.mean(beats[:, 0])),
        "snr_db_requested": p.snr_db,
    }


#: Built-in studies by name (a sweep's ``task``).
STUDIES: dict[str, Study] = {
    "beat_snr": Study("beat_snr", beat_snr, BeatSnrParams),
    "pitch_doppler": Study("pitch_doppler", pitch_doppler, PitchDopplerParams),
}
