"""One radar frame, stage by stage, as the physics goes:

    FDM state -> scene truth -> ray stage (paths) -> receiver (IF samples) -> [burst excision] -> range cube
        -> estimators -> row

:class:`FramePipeline` holds the stages of one run. The ray stage (:class:`RayStage`) depends on the state and
the radar mode only, so the pipelined frame loop runs it for the next frame in a worker while this frame's
receiver and estimators run. What the estimators see is one frozen :class:`FrameInputs`; what the frame loop
yields is a :class:`Frame`.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np
import pyarrow as pa

from flightsim import estimators as registry
from flightsim.estimators.base import Output, count
from radar.channel import highpass_response, receive
from radar.excision import excise_bursts
from radar.frames import body_to_scene
from radar.imaging import range_cube
from radar.propagation import Pose, propagate
from radar.synthesis import total_delays_s

_Z = np.array([0.0, 0.0, 1.0])

#: The columns of the frame itself (pose) and of its truths, written by the pipeline, not by an estimator.
FRAME_OUTPUTS: tuple[Output, ...] = (
    count("frame", "radar frame index"),
    Output("sim_time_s", "s", "simulation time of the frame"),
    Output("east_m", "m", "antenna position, scene frame (ENU): east"),
    Output("north_m", "m", "antenna position, scene frame (ENU): north"),
    Output("up_m", "m", "antenna position, scene frame (ENU): up, above the scenario's origin"),
    Output("roll_rad", "rad", "attitude, true: roll, right wing down positive"),
    Output("pitch_rad", "rad", "attitude, true: pitch, nose up positive"),
    Output("yaw_rad", "rad", "attitude, true: yaw, from North towards East"),
    Output("agl_true_m", "m", "vertical distance from the antenna to the first surface below", plot="plots/agl/true"),
    Output("nearest_in_beam_m", "m", "shortest range to a surface inside the beam: the -3 dB two-way cone, or the "
           "cone processing.nearest_in_beam_level_db states (summary: nearest_in_beam_half_angle_deg)",
           plot="plots/agl/nearest_in_beam"),
    Output("vz_true_mps", "m/s", "vertical speed, up positive", plot="plots/vz/true"),
    Output("clearance_m", "m", "minimum distance from the airframe to the scene"),
)


def range_cube_of(x: np.ndarray, fmcw, processing):
    """The IF ``x`` (1 + M, R, N) as the estimators see it and its range cube: with ``processing.burst_excision``
    ("blank", "interpolate"; radar.excision) the chirp-crossing bursts excised first, then one FFT pass for every
    element. Returns (samples, cube); the samples are ``x`` itself when excision is off. What a run's frames and
    ``flightsim reprocess`` (from the saved, unexcised IF) both call."""
    p = processing
    if p.burst_excision != "off":
        x, _ = excise_bursts(x, p.burst_excision, p.burst_threshold_db)
    return x, range_cube(x, fmcw, p.window, p.sidelobe_db, p.oversample)


def mode_output(names) -> Output:
    """The ``radar_mode`` column of a mode-switching radar, its values named."""
    return Output("radar_mode", "1", "radar mode of the frame: 0 the [radar] table, i the i-th [[radar.modes]] "
                  "(names in labels)", pa.int64(), labels=tuple(names))


@dataclass(frozen=True)
class Truth:
    """The frame's truths from the scene (docs/conventions.md, truths): metres, m/s; NaN where there is none."""

    agl_true_m: float
    nearest_in_beam_m: float
    vz_true_mps: float


@dataclass(frozen=True)
class FrameInputs:
    """What one frame's estimators read.

    Attributes
    ----------
    index : int
    state : flightsim.fdm.FlightState
        The aircraft's true state.
    mode : flightsim.radar_setup.RadarMode
        The radar mode of the frame.
    attitude_estimate_rad : (3,) float
        Roll, pitch, yaw the estimators use (navigation's estimate, not the truth).
    r_body, r_radar, r_radar_est : (3, 3) float
        Body -> scene, radar -> scene (true), radar -> scene from the attitude estimate.
    antenna_m, velocity_m_s : (3,) float
        The antenna's position and the aircraft's velocity, scene frame (ENU).
    paths : radar.paths.PathSet
        The ray stage's paths of every element.
    if_samples : (1 + M, R, N) float or complex
        ADC samples of the single antenna (0) and the array elements over the frame's R ramps, with
        ``processing.burst_excision`` its bursts excised (:func:`range_cube_of`).
    cube : radar.imaging.RangeCube
        The range spectra of every element, ``spectra`` (1 + M, R, bins).
    truth : Truth
    earlier : mapping
        The measurements of the estimators that ran before, by estimator name.
    delta_v_up_m_s : float
        Navigation's vertical velocity change since the previous frame, m/s: the accelerometer's integral, with its
        noise and bias (``[navigation]``); NaN on a run's first frame.
    interference : radar.interference.FrameInterference, optional
        The interference the frame's IF holds (``[[interference.sources]]``); None without sources, and in a
        reprocessed frame.
    """

    index: int
    state: object
    mode: object
    attitude_estimate_rad: np.ndarray
    r_body: np.ndarray
    r_radar: np.ndarray
    r_radar_est: np.ndarray
    antenna_m: np.ndarray
    velocity_m_s: np.ndarray
    paths: object
    if_samples: np.ndarray
    cube: object
    truth: Truth
    earlier: Mapping = field(default_factory=lambda: MappingProxyType({}))
    delta_v_up_m_s: float = math.nan
    interference: object = None


@dataclass
class Frame:
    """What the frame loop yields for one radar frame.

    Attributes
    ----------
    index : int
    state : flightsim.fdm.FlightState
    attitude_estimate_rad : (3,) float
    paths : radar.paths.PathSet
    beat : (1 + M, R, N) float or complex
        The IF samples as received (before any burst excision, which FrameInputs.if_samples has had).
    estimates : dict
        The telemetry row (column -> value).
    extras : dict
        The estimators' products for the recording (beat spectrum, range-time row, the array's cube, obstacles,
        terrain map), the frame's ``antenna`` position and ``r_body`` rotation, and navigation's
        ``delta_v_up_m_s`` (what the IF sink saves for ``flightsim reprocess``).
    events : list of (level, text)
        The estimators' events (their Measurement.events, in registry order); the frame loop puts a radar
        mode change before them and a touchdown or crash after.
    """

    index: int
    state: object
    attitude_estimate_rad: np.ndarray
    paths: object
    beat: np.ndarray
    estimates: dict
    extras: dict = field(default_factory=dict)
    events: list = field(default_factory=list)


@dataclass(frozen=True)
class Probes:
    """A benchmark's hooks into a Simulation's frames (none by default; the frames compute the same with any).

    Attributes
    ----------
    ray_caster : callable, optional
        ``caster -> caster``: wraps the ray stage's caster (built once, with the Simulation).
    ray_stage : callable, optional
        ``stage -> stage``: wraps the ray stage (``state -> (paths, report)``), where it runs (a worker process
        included); what the wrapper returns as the report reaches ``on_report``.
    on_report : callable, optional
        ``report -> None``, handed each frame's report in the frame loop's process, in frame order.
    around_processing : callable, optional
        A context manager factory: each frame's processing (receiver, truth, estimators) runs inside it.
    """

    ray_caster: Callable | None = None
    ray_stage: Callable | None = None
    on_report: Callable | None = None
    around_processing: Callable | None = None

    @staticmethod
    def wrap(hook, obj):
        return obj if hook is None else hook(obj)

    def processing(self):
        return contextlib.nullcontext() if self.around_processing is None else self.around_processing()


class RayStage:
    """A frame's paths from its state (the pose, propagation, the echoes beyond the design range dropped), in
    the radar mode ``mode_of()`` gives. Calling the stage returns ``(paths, None)``: the report slot is a
    benchmark's (Probes.ray_stage). It is what the pipelined loop's worker runs."""

    def __init__(self, setup, scene_seed: int, mode_of):
        self.setup, self.scene_seed, self.mode_of = setup, scene_seed, mode_of

    def __call__(self, state):
        s, mode = self.setup, self.mode_of()
        fm = mode.fmcw
        r_radar = body_to_scene(state.roll_rad, state.pitch_rad, state.yaw_rad) @ s.r_mount
        cg = np.asarray(state.position_enu_m, float)
        pose = Pose(cg, r_radar, np.asarray(state.velocity_enu_m_s, float), s.r_mount.T @ state.body_rates_rad_s,
                    float(state.time_s))
        paths = propagate(s.caster, mode.materials, mode.front, pose, self.scene_seed, s.settings)
        if mode.dust is not None:  # a Martian dust storm's two-way loss (radar.dust)
            paths = mode.dust.apply(paths, fm.carrier_hz, cg)
        # echoes from beyond the radar's design range: dropped, or (radar.beyond_range = "alias") kept for the
        # receiver's anti-alias filter up to the delay of a whole ramp within the frame
        tau = total_delays_s(fm, paths)
        if mode.antialias is None:
            far = tau > fm.blanking_s
        else:
            far = tau + np.abs(paths.delay_rate) * s.ramps * fm.ramp_duration_s >= 0.999 * fm.ramp_duration_s
        if np.any(far):
            paths = paths.select(~far)
        return paths, None


class FramePipeline:
    """The stages of one run's frames: built per run, with the run's estimators (their state lives one run)."""

    def __init__(self, setup, scene, collision, navigation, mode_of, truth_rays: int = 1024):
        self.setup, self.scene, self.collision, self.nav = setup, scene, collision, navigation
        self.mode_of = mode_of
        self.truth_rays = truth_rays
        self.estimators = registry.build(setup)
        # the accelerometer's noise has its own stream: drawing it does not move the attitude noise's
        self._rng_accel = np.random.default_rng((int(scene.seed), 0xACCE1))
        self._last_v_up: tuple[float, float] | None = None  # (time, true vertical velocity) of the last frame

    def delta_v_up(self, state) -> float:
        """Navigation's vertical velocity change since the last frame, m/s: what the vertical accelerometer,
        gravity removed, integrates over the interval (the truth's change plus the bias times the interval and
        white noise of density ``accel_noise_density_mps2``, sqrt(dt) of it); NaN on the first frame."""
        t, v = float(state.time_s), float(state.velocity_enu_m_s[2])
        last, self._last_v_up = self._last_v_up, (t, v)
        noise = float(self._rng_accel.standard_normal())
        if last is None or t <= last[0]:
            return math.nan
        dt = t - last[0]
        return v - last[1] + self.nav.accel_bias_mps2 * dt + self.nav.accel_noise_density_mps2 * math.sqrt(dt) * noise

    def attitude_estimate(self, state, rng: np.random.Generator) -> np.ndarray:
        """Roll, pitch, yaw of navigation's estimate: the truth, biased and noisy in roll and pitch."""
        nav = self.nav
        noise = rng.standard_normal(2) * math.radians(nav.attitude_noise_deg)
        bias = math.radians(nav.attitude_bias_deg)
        return np.array([state.roll_rad + bias + noise[0], state.pitch_rad + bias + noise[1], state.yaw_rad])

    def truth(self, antenna: np.ndarray, boresight: np.ndarray, velocity: np.ndarray, half_angle_rad: float) -> Truth:
        agl = float(self.scene.agl_true_m(antenna[None])[0])
        nib = float(self.scene.nearest_in_beam_m(antenna, boresight, half_angle_rad, self.truth_rays))
        return Truth(agl if np.isfinite(agl) else math.nan, nib if np.isfinite(nib) else math.nan, float(velocity[2]))

    def frame(self, k: int, state, paths, airframe, rng_nav, rng_noise) -> Frame:
        """Frame ``k`` at ``state`` from its ray stage's ``paths``: receiver, truth, estimators, clearance."""
        s, mode = self.setup, self.mode_of()
        p = s.processing
        r_body = body_to_scene(state.roll_rad, state.pitch_rad, state.yaw_rad)
        r_radar = r_body @ s.r_mount
        att = self.attitude_estimate(state, rng_nav)
        cg = np.asarray(state.position_enu_m, float)
        antenna = cg + r_body @ s.antenna_offset_body_m
        vel = np.asarray(state.velocity_enu_m_s, float)
        intf = None if s.interference is None else self.interference(k, state, mode, cg, r_radar, vel)
        x = receive(mode.fmcw, paths, mode.receiver, rng_noise, n_ramps=s.ramps, antialias=mode.antialias,
                    interference=intf)
        truth = self.truth(antenna, r_radar @ _Z, vel, mode.half_angle_rad)
        x_used, cube = range_cube_of(x, mode.fmcw, p)  # the frame keeps the IF as received (what --save-if saves)
        inputs = FrameInputs(k, state, mode, att, r_body, r_radar, body_to_scene(*att) @ s.r_mount, antenna, vel,
                             paths, x_used, cube, truth, delta_v_up_m_s=self.delta_v_up(state), interference=intf)
        row: dict = {"frame": k, "sim_time_s": float(state.time_s), "east_m": antenna[0], "north_m": antenna[1],
                     "up_m": antenna[2], "roll_rad": state.roll_rad, "pitch_rad": state.pitch_rad,
                     "yaw_rad": state.yaw_rad, "agl_true_m": truth.agl_true_m,
                     "nearest_in_beam_m": truth.nearest_in_beam_m, "vz_true_mps": truth.vz_true_mps}
        extras, events = self.estimate(inputs, row)
        clear = self.collision.clearance(airframe, cg, r_body)
        row["clearance_m"] = float(min(clear.airframe_m, np.min(clear.gear_m, initial=np.inf)))
        extras["antenna"] = antenna
        extras["r_body"] = r_body
        extras["delta_v_up_m_s"] = inputs.delta_v_up_m_s  # what a saved frame is reprocessed with
        return Frame(k, state, att, paths, x, row, extras, events)

    def interference(self, k: int, state, mode, cg, r_radar, vel):
        """The frame's interference at every element (radar.interference), through the IF's response (the
        high-pass and the anti-alias filter at each instantaneous beat)."""
        s = self.setup
        pose = Pose(cg, r_radar, vel, s.r_mount.T @ state.body_rates_rad_s, float(state.time_s))
        h, aa = highpass_response(mode.receiver), mode.antialias
        h_if = h if aa is None else (aa if h is None else (lambda f: h(f) * aa(f)))
        return s.interference.frame_at(s.caster, mode.materials, mode.front, pose, mode.fmcw, mode.receiver, s.ramps,
                                       k, h_if, s.settings.polarization)

    def estimate(self, inputs: FrameInputs, row: dict) -> tuple[dict, list]:
        """The estimators on one frame's ``inputs``, in registry order, their columns added to ``row``; returns
        (products, events). What a run's frames and ``flightsim reprocess`` (from saved IF) both call."""
        extras: dict = {}
        events: list = []
        done: dict = {}
        for est in self.estimators:
            m = registry.as_measurement(est.measure(replace(inputs, earlier=MappingProxyType(dict(done)))))
            done[est.name] = m
            row.update(m.row)
            extras.update(m.products)
            events.extend(m.events)
        return extras, events

    def outputs(self) -> tuple[Output, ...]:
        """Every column of the run: the frame's and the truths', then the estimators'."""
        extra = (mode_output(m.name for m in self.setup.modes),) if self.setup.switching else ()
        return FRAME_OUTPUTS + registry.outputs(self.estimators) + extra


def contract_outputs() -> tuple[Output, ...]:
    """The columns every run writes: the frame's, the truths' and those of the registered estimators no
    ``[processing]`` switch turns on or off and nothing else makes optional (the interference's)."""
    return FRAME_OUTPUTS + tuple(o for cls in registry.ESTIMATORS.values() if cls.flag is None and not cls.optional
                                 for o in cls.outputs)


def contract_columns() -> tuple:
    """:func:`contract_outputs` as telemetry columns (flightsim.record.telemetry.Column), in file order."""
    from flightsim.record.telemetry import telemetry_columns

    return telemetry_columns(o.column() for o in contract_outputs())
