"""Tracked altitude and sink rate: a Kalman filter per altimeter on [AGL, vertical rate], the outputs a flight
control can fly on.

Each frame the filter predicts, then takes the altimeter's AGL
and vertical-speed measurements of the frame, each through an innovation gate. The prediction is inertially
aided (``inertial``, the default): navigation's vertical velocity change since the last frame (the vertical
accelerometer's integral, flightsim.pipeline.FramePipeline.delta_v_up) carries the rate, and the filter allows
white acceleration of density ``inertial_accel_noise_mps2`` for what the accelerometer gets wrong (its bias and
noise, the tilt of its axis). Without it, or on the first frame, a constant-rate model driven by white vertical
acceleration of density ``accel_noise_mps2`` (the airframe's manoeuvring) predicts: a track that lags a sink
rate's change by about a second, where the aided one follows it within the frame.
The gate: a measurement further than
``gate_sigma`` standard deviations of its innovation from the prediction is an outlier (a sidelobe's return, a
wrong beat peak) and is left out. A track that has taken no height for ``coast_s`` is lost: its outputs are
NaN with the ``_valid`` flag False, the avionics' "no computed data" (NCD); the next measurement starts it
again.

The measurement noise is the radar's own predicted accuracy at the frame's SNR, not a per-scenario tuning. A
range is the Cramér–Rao bound of its beat frequency (radar.detection.crb_real_tone_hz2, half of it for I/Q
samples) over the ramps that measure it, in metres through the waveform's Hz per metre, plus the floor a
leading edge on a distributed surface cannot beat, a uniform error over the range resolution c / 2B:
(c / 2B)^2 / 12. A triangle's vertical rate is the half difference of its down- and up-ramp ranges (times
c / (2 f_c) in Hz per metre): the surface's floor is common to both ramps and cancels, what is left is each
edge's CRB and its quantization to the range cube's grid, (c / 2B / oversample)^2 / 12.
``[processing.tracker]`` overrides the filter's settings (docs/scenarios.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightsim.estimators.base import Estimator, Output, flag
from radar.constants import SPEED_OF_LIGHT_M_S
from radar.detection import crb_real_tone_hz2


@dataclass(frozen=True)
class TrackerSettings:
    """The trackers' settings (``[processing.tracker]`` overrides each).

    Attributes
    ----------
    accel_noise_mps2 : float
        Standard deviation of the white vertical acceleration the constant-rate model allows, m/s^2 (per root
        second): a landing's gentle changes of sink rate, not a manoeuvre.
    gate_sigma : float
        A measurement whose innovation exceeds this many of its standard deviations is rejected.
    coast_s : float
        Seconds without an accepted height after which the track is lost (a rate alone does not hold it: a
        track whose heights have all been gated out for that long follows a surface that is no longer the
        nearest, and starts again at the height measured now).
    latency_s : float
        The output bus's transport delay, s: what a flight control reading the output sees is this old.
    inertial : bool
        Predict with navigation's vertical velocity change (inertial aiding) rather than a constant rate.
    acquire_s : float
        A new track's outputs are flagged "no computed data" for its first ``acquire_s`` (the altimeter's
        acquisition: one frame's rate is one measurement's error, up to a metre per second).
    terrain_slope : float
        The RMS slope of the ground the track expects (rise over run): times the horizontal speed, the rate at which
        the ground under a moving aircraft changes height, which the height above it follows and the aircraft's
        vertical rate does not.
    inertial_accel_noise_mps2 : float
        Standard deviation of the white vertical acceleration the aided prediction allows, m/s^2 per root
        second: the accelerometer's uncompensated bias (a few milli-g) and noise.
    """

    accel_noise_mps2: float = 0.3
    gate_sigma: float = 3.0
    coast_s: float = 1.0
    latency_s: float = 0.02
    inertial: bool = True
    inertial_accel_noise_mps2: float = 0.05
    acquire_s: float = 0.3
    terrain_slope: float = 0.1


def settings_of(processing) -> TrackerSettings:
    """The scenario's tracker settings: the defaults, with ``processing.tracker``'s fields where it has them."""
    return TrackerSettings(**{k: v for k, v in processing.tracker.model_dump().items() if v is not None})


def beat_sigma_m(fmcw, snr_db: float, n_ramps: int, elements: int = 1) -> float:
    """The CRB-limited standard deviation of a range from ``n_ramps`` ramps at the per-sample ``snr_db`` (times
    ``elements`` for an array's coherent gain), m; 0 when the SNR is not known."""
    if not math.isfinite(snr_db):
        return 0.0
    crb = float(crb_real_tone_hz2(10 ** (snr_db / 10) * max(elements, 1), fmcw.n_samples, fmcw.sample_rate_hz))
    if fmcw.sampling == "iq":
        crb *= 0.5
    return math.sqrt(crb / max(n_ramps, 1)) / fmcw.beat_hz_per_m


#: The vertical-speed noise assumed for a sawtooth's rate measurement (its ranges carry no Doppler split), m/s.
SAWTOOTH_RATE_SIGMA_MPS = 1.0


def measurement_sigmas(fmcw, snr_db: float, n_ramps: int, elements: int, grid_m: float) -> tuple[float, float]:
    """(AGL, vertical rate) standard deviations of one frame's measurements, m and m/s (the module docstring):
    ``n_ramps`` the frame's ramps, ``grid_m`` the range cube's bin."""
    if fmcw.shape != "triangle":
        floor = fmcw.range_resolution_m / math.sqrt(12.0)
        return math.hypot(beat_sigma_m(fmcw, snr_db, n_ramps, elements), floor), SAWTOOTH_RATE_SIGMA_MPS
    crb = beat_sigma_m(fmcw, snr_db, n_ramps // 2, elements)  # each of the up and the down ramps
    sigma_h = math.hypot(crb / math.sqrt(2.0), fmcw.range_resolution_m / math.sqrt(12.0))
    edge = math.hypot(crb, grid_m / math.sqrt(12.0))
    sigma_fd = 0.5 * math.sqrt(2.0) * edge * fmcw.beat_hz_per_m
    return sigma_h, sigma_fd * SPEED_OF_LIGHT_M_S / (2 * fmcw.carrier_hz)


class KalmanTrack:
    """The [AGL, vertical rate] filter of one altimeter over one run (state in metres and m/s, up positive)."""

    #: a new track's rate uncertainty, m/s: its gate (3 sigma) admits any sink rate a landing flies
    START_RATE_SIGMA_MPS = 1.5

    def __init__(self, settings: TrackerSettings):
        self.s = settings
        self.x: np.ndarray | None = None
        self.p: np.ndarray | None = None
        self.t = math.nan
        self.t_start = math.nan
        self.last_height = -math.inf  # when the track last took a height
        self.last_rate = -math.inf  # ... and a rate

    def step(self, t_s: float, agl_m: float, sigma_agl_m: float, vz_mps: float, sigma_vz_mps: float,
             delta_v_up_m_s: float = math.nan, speed_h_m_s: float = 0.0) -> tuple:
        """Predict to ``t_s`` (with navigation's vertical velocity change since the last step when it is finite
        and ``inertial`` is set) and take the frame's measurements (NaN: none); ``speed_h_m_s`` the horizontal
        ground speed, which moves the ground under the track (``terrain_slope``). Returns (agl, vz, valid)."""
        measurements = ((0, agl_m, sigma_agl_m), (1, vz_mps, sigma_vz_mps))
        took_height = False
        if self.x is None or t_s - self.last_height > self.s.coast_s:
            if not math.isfinite(agl_m):  # lost, and nothing to start from
                self.x = None
                return math.nan, math.nan, False
            # a new track at the measured height. Its rate: when only the heights were lost (the surface below
            # jumped: a roof edge, then the street) and rates were still taken, the aircraft's rate carries over
            # with its uncertainty; otherwise unknown within a landing's (one outlying rate, a sidelobe's
            # Doppler, cannot start it off by tens of m/s), and the frame's rate goes through the gate
            if self.x is not None and t_s - self.last_rate <= self.s.coast_s:
                xp, pp = self._predict(t_s, delta_v_up_m_s, speed_h_m_s)
                vz0, var0 = xp[1], pp[1, 1]
            else:
                vz0, var0 = 0.0, self.START_RATE_SIGMA_MPS**2
            x = np.array([agl_m, vz0])
            p = np.diag([sigma_agl_m**2, var0])
            self.t_start, measurements, took_height = t_s, measurements[1:], True
        else:
            x, p = self._predict(t_s, delta_v_up_m_s, speed_h_m_s)
        for i, z, sigma in measurements:
            if not math.isfinite(z):
                continue
            s = p[i, i] + sigma**2
            nu = z - x[i]
            if nu * nu > self.s.gate_sigma**2 * s:
                continue  # an outlier: left out
            k = p[:, i] / s
            x = x + k * nu
            p = p - np.outer(k, p[i, :])
            took_height = took_height or i == 0
            if i == 1:
                self.last_rate = t_s
        self.x, self.p, self.t = x, p, t_s
        if took_height:
            self.last_height = t_s
        return float(x[0]), float(x[1]), t_s - self.t_start >= self.s.acquire_s - 1e-9

    def _predict(self, t_s: float, delta_v_up_m_s: float, speed_h_m_s: float) -> tuple[np.ndarray, np.ndarray]:
        """The track's state and covariance predicted from its last step to ``t_s`` (the module docstring)."""
        dt = t_s - self.t
        f = np.array([[1.0, dt], [0.0, 1.0]])
        aided = self.s.inertial and math.isfinite(delta_v_up_m_s)
        sigma_a = self.s.inertial_accel_noise_mps2 if aided else self.s.accel_noise_mps2
        q = sigma_a**2 * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
        # the ground below changes height as the aircraft moves over it: white, of the terrain's slope times the
        # ground speed, on the height above it only (the aircraft's own rate does not see it)
        q[0, 0] += (self.s.terrain_slope * speed_h_m_s) ** 2 * dt
        x, p = f @ self.x, f @ self.p @ f.T + q
        if aided:  # a constant acceleration over the interval: the rate changes by dv, the height by dv dt / 2
            x = x + delta_v_up_m_s * np.array([0.5 * dt, 1.0])
        return x, p


class _Tracker(Estimator):
    """A tracker of one altimeter's measurements: ``source`` the estimator it tracks, ``agl``/``vz`` its columns,
    ``elements`` the coherent gain its range has over the single antenna's SNR."""

    source = ""
    agl = ""
    vz = ""

    def __init__(self, setup):
        super().__init__(setup)
        self.settings = settings_of(setup.processing)
        self.track = KalmanTrack(self.settings)

    def elements(self) -> int:
        return 1

    def direction_sigma_rad(self) -> float:
        """How far the return's direction may lie from the one its radial speed is converted along, rad (1
        sigma): a single antenna cannot tell where in its beam the first return is, uniform over the -3 dB
        half angle; times the horizontal speed it is an error of the vertical speed (docs/conventions.md)."""
        return self.setup.beam_half_angle_rad / math.sqrt(3.0)

    def measure(self, inputs) -> dict:
        row = inputs.earlier[self.source].row
        sigma_h, sigma_v = measurement_sigmas(inputs.mode.fmcw, inputs.earlier["link"].row["snr_db"],
                                              self.setup.ramps, self.elements(), inputs.cube.bin_m)
        speed_h = float(np.hypot(*inputs.velocity_m_s[:2]))
        sigma_v = math.hypot(sigma_v, speed_h * self.direction_sigma_rad())
        agl, vz, ok = self.track.step(float(inputs.state.time_s), row[self.agl], sigma_h, row[self.vz], sigma_v,
                                      inputs.delta_v_up_m_s, speed_h)
        names = [o.name for o in self.outputs]
        return {names[0]: agl if ok else math.nan, names[1]: vz if ok else math.nan, names[2]: ok}


class SingleTrack(_Tracker):
    """The single antenna's tracked altitude (its slant-corrected AGL) and vertical speed."""

    name = "single_track"
    source, agl, vz = "single", "agl_slant_corrected_m", "vz_single_mps"
    outputs = (
        Output("agl_single_track_m", "m", "single antenna's tracked AGL (Kalman, slant-corrected measurements)",
               truth="agl_true_m", quantity="agl", plot="plots/agl/single_track"),
        Output("vz_single_track_mps", "m/s", "single antenna's tracked vertical speed", truth="vz_true_mps",
               quantity="vz", plot="plots/vz/single_track"),
        flag("single_track_valid", description="single antenna's track valid (False: no computed data)"),
    )


class ArrayTracker(_Tracker):
    """The array altimeter's tracked altitude and vertical speed (NCD without an array)."""

    name = "array_track"
    source, agl, vz = "array", "agl_array_m", "vz_array_mps"
    outputs = (
        Output("agl_array_track_m", "m", "array altimeter's tracked AGL (Kalman)", truth="agl_true_m",
               quantity="agl", plot="plots/agl/array_track"),
        Output("vz_array_track_mps", "m/s", "array altimeter's tracked vertical speed", truth="vz_true_mps",
               quantity="vz", plot="plots/vz/array_track"),
        flag("array_track_valid", description="array altimeter's track valid (False: no computed data)"),
    )

    def elements(self) -> int:
        return self.setup.array.n_elements if self.setup.array is not None else 1

    def direction_sigma_rad(self) -> float:
        """The array measures its return's direction (its one-source DOA) and converts along it: no term."""
        return 0.0
