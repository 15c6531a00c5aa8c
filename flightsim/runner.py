"""The scenario runner: :class:`Simulation` flies a scenario and measures it frame by frame.

Per scenario (once): the scene (terrain layers, buildings, materials), the ray caster, the radio
materials, the radar (waveform, link budget, receive chain), the antenna patterns and the receive array,
the collision world and the FDM. Per radar frame (at the radar's frame rate, the FDM stepping at its own):

    pose -> radar.propagation.propagate (PathSet) -> radar.channel.receive over the frame's ramps
         -> single antenna raw (FFT beat of element 0, triangle range/velocity)
         -> single antenna with the slant correction from the attitude *estimate*
         -> array altimeter (radar.imaging.array_altitude along the nadir of the attitude estimate)
         -> truth (agl_true_m, nearest_in_beam_m in the beam's cone), clearance, contact
         -> a telemetry row and the Rerun log.

A frame is measured once the FDM has flown its ramps; the collision world watches every FDM step, and
a crash (the airframe touching the scene, or a fixed wing's ground contact sinking faster than a landing
gear takes) ends the run at its time, without the frame in flight. With ``[[radar.modes]]`` every mode's
radar, receiver and front end are built once and each frame runs in the mode the previous frame's
estimate selects (:meth:`Simulation._select_mode`).

Element 0 of the front end is the single antenna (co-located with the transmitter, the link budget's rx
pattern); elements 1..M are the receive array. The seed fixes every draw through independent
``numpy.random.SeedSequence`` sub-streams (scene generation, attitude-estimate noise, receiver noise,
turbulence).
"""

from __future__ import annotations

import collections
import dataclasses
import json
import math
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flightsim.errors import UserError
from flightsim.scenario.loader import Scenario
from flightsim.scenario.schema import BUILDING_LAYERS, SCHEMA_VERSION, ScenarioConfig
from radar.frames import NED_TO_ENU, body_to_scene

END_REASONS = ("duration", "touchdown", "crash", "diverged", "interrupted", "error")
#: Each estimator's telemetry column and the truth it claims to measure.
ESTIMATOR_TRUTH = {
    "agl_single_m": "nearest_in_beam_m",
    "agl_slant_corrected_m": "agl_true_m",
    "agl_array_m": "agl_true_m",
    "vz_single_mps": "vz_true_mps",
    "vz_array_mps": "vz_true_mps",
}
def _extra_columns():
    from flightsim.record.telemetry import _f

    return {"inclination": (_f("ground_slope_deg", "deg", "ground inclination under the array (estimate)"),
                            _f("ground_slope_true_deg", "deg", "inclination of the surface straight below")),
            "snr_reference": (_f("snr_eq10_db", "dB", "Mars paper eqs. (9)-(10) at agl_true_m, k T_sys B_n noise"),)}


def _triangle_column():
    """The per-triangle vertical speeds of the single antenna (``doppler_method = "beats"``): one list per
    frame, whose mean is vz_single_mps when that passed the plausibility gate; null for a sawtooth."""
    import pyarrow as pa

    from flightsim.record.telemetry import Column

    return Column("vz_single_triangles_mps", pa.list_(pa.float64()), "m/s",
                  "single antenna vertical speed of each triangle, (f_b2 - f_b1) lambda / 4 converted like the frame's")


_SEGMENTS = {
    "cruise": "Cruise", "climb": "Climb", "glide": "Glide", "pitch_step": "PitchStep", "bank_step": "BankStep",
    "approach": "Approach", "hover": "Hover", "translate": "Translate", "vertical_descent": "VerticalDescent",
}


# ------------------------------------------------------------------------------------------- building
def _deg_to_rad_fields(d: dict) -> dict:
    out = {}
    for k, v in d.items():
        if k.endswith("_deg"):
            out[k[:-4] + "_rad"] = None if v is None else math.radians(v)
        else:
            out[k] = v
    return out


def build_plan(cfg: ScenarioConfig) -> list:
    """The fdm segments of ``[[aircraft.plan]]`` (degrees converted to radians)."""
    import flightsim.fdm as fdm

    plan = []
    for seg in cfg.aircraft.plan:
        kw = seg.model_dump()
        kind = kw.pop("type")
        plan.append(getattr(fdm, _SEGMENTS[kind])(**_deg_to_rad_fields(kw)))
    return plan


def build_scene(cfg: ScenarioConfig, rng: np.random.Generator, base_dir: Path):
    """The terrain Scene of ``[terrain]`` and the names of its building objects."""
    from terrain import generators as gen
    from terrain import loaders
    from terrain.materials import material
    from terrain.scene import Scene

    t = cfg.terrain
    scene = Scene(seed=cfg.simulation.seed)
    mats = {}
    for name, m in t.materials.items():
        changes = {k: v for k, v in (("backscatter", m.backscatter), ("near_nadir", m.near_nadir),
                                     ("target_class", m.target_class)) if v is not None}
        mats[name] = material(m.base).with_(name=name, **changes)
    ground_hf = None
    buildings = []
    for i, layer in enumerate(t.layers):
        if layer.type in BUILDING_LAYERS and not t.include_buildings:
            continue
        name = layer.name or f"{layer.type}_{i}"
        default_mat = "concrete" if layer.type in BUILDING_LAYERS else (
            "mars_regolith" if cfg.simulation.planet == "mars" else "medium_dry_ground")
        mat_name = layer.material or default_mat
        mat = mats.get(mat_name, mat_name)
        if layer.type == "flat":
            mesh = gen.flat_ground(layer.size_m, layer.height_m, layer.center_m, layer.pixel_m)
        elif layer.type == "tilted":
            mesh = gen.tilted_plane(layer.size_m, math.radians(layer.slope_deg), math.radians(layer.aspect_deg),
                                    layer.height_m, layer.center_m, layer.pixel_m)
        elif layer.type == "fractal":
            hf = gen.fractal_heightfield(rng, layer.size_m, layer.pixel_m, layer.hurst, layer.rms_height_m)
            if layer.height_m:
                hf = type(hf)(hf.z + layer.height_m, hf.origin, hf.pixel_m)
            ground_hf = hf
            mesh = hf.to_mesh()
        elif layer.type == "craters":
            base = None
            if layer.base_rms_height_m > 0:
                base = gen.fractal_heightfield(rng, layer.size_m, layer.pixel_m, 0.8, layer.base_rms_height_m)
            hf = gen.crater_field(rng, layer.size_m, layer.pixel_m, layer.d_min_m, layer.d_max_m,
                                  layer.density_per_km2, layer.slope, layer.depth_ratio, layer.rim_ratio, base)
            ground_hf = hf
            mesh = hf.to_mesh()
        elif layer.type == "heightfield_file":
            hf = loaders.load_heightfield(base_dir / layer.path, pixel_m=layer.pixel_m, z_scale=layer.z_scale)
            ground_hf = hf
            mesh = hf.to_mesh()
        elif layer.type == "mesh_file":
            mesh = loaders.load_mesh(base_dir / layer.path)
        elif layer.type == "city_blocks":
            mesh = gen.city_blocks(rng, layer.size_m, layer.block_m, layer.street_m, layer.lots_per_side, layer.fill,
                                   layer.height_median_m, layer.height_sigma, layer.max_height_m, layer.occupancy,
                                   ground_hf, layer.center_m)
        elif layer.type == "boxes":
            b = layer.boxes
            mesh = gen.boxes(np.array([x.center_m for x in b]), np.array([x.size_m for x in b]),
                             np.array([x.base_m for x in b]), np.array([x.height_m - x.base_m for x in b]))
        elif layer.type == "wall":
            mesh = gen.vertical_wall(layer.start_m, layer.end_m, layer.height_m, layer.base_m, layer.thickness_m)
        else:  # pragma: no cover - the schema lists every type
            raise UserError(f"terrain.layers.{i}.type: unknown layer {layer.type!r}")
        scene.add(name, mesh, mat)
        if layer.type in BUILDING_LAYERS or (layer.type == "mesh_file" and layer.building):
            buildings.append(name)
    return scene, tuple(buildings)


# ----------------------------------------------------------------------------------------------- frame
@dataclass
class Frame:
    """What :meth:`Simulation.frames` yields for one radar frame.

    Attributes
    ----------
    index : int
    state : flightsim.fdm.FlightState
        The aircraft's true state at the frame.
    attitude_estimate_rad : (3,) float
        Roll, pitch, yaw of the attitude estimate the estimators used.
    paths : radar.paths.PathSet
    beat : (1 + M, R, N) float or complex
        ADC samples of the single antenna (0) and the array elements, over the frame's R ramps.
    estimates : dict
        The telemetry row (column -> value).
    extras : dict
        Per-frame arrays for the recording (beat spectrum, nadir profile, DOA image, obstacles).
    events : list of (level, text)
    """

    index: int
    state: object
    attitude_estimate_rad: np.ndarray
    paths: object
    beat: np.ndarray
    estimates: dict
    extras: dict = field(default_factory=dict)
    events: list = field(default_factory=list)


#: Invalid single-antenna estimates in a row after which a mode-switching radar returns to mode 0.
_MODE_LOST_FRAMES = 3
#: Distance (m) kept between the aircraft and the scene before the collision world is asked again.
_CRASH_MARGIN_M = 0.5
#: A fixed wing touching the ground sinking faster than this (m/s) crashes: the design limit descent
#: velocity of landing gear, 10 ft/s (FAR 23.473 / 25.473).
_MAX_SINK_M_S = 3.05


@dataclass(frozen=True)
class _RadarMode:
    """One radar mode, built once per scenario: the radar, its receive chain, the front end and the radio
    materials at its carrier, the two-way -3 dB half angle, and the band it serves (below ``below_agl_m``,
    back up above ``below_agl_m + hysteresis_m``; infinite for mode 0, the [radar] table)."""

    name: str
    radar: object
    fmcw: object
    receiver: object
    front: object
    materials: dict
    half_angle_rad: float
    below_agl_m: float
    hysteresis_m: float


class _Stop(Exception):
    def __init__(self, reason: str, detail: str = ""):
        super().__init__(detail or reason)
        self.reason = reason


_PIPELINE_BY_DEFAULT = True


def set_pipeline_default(enabled: bool) -> bool:
    """Whether Simulations built without ``pipeline=`` pipeline their frame loop on two or more cores (True
    to start with); returns the previous setting. Sweep workers, one process per core, set False."""
    global _PIPELINE_BY_DEFAULT
    previous, _PIPELINE_BY_DEFAULT = _PIPELINE_BY_DEFAULT, bool(enabled)
    return previous


class Simulation:
    """A scenario ready to run: everything fixed per scenario is built here, once.

    ``frames()`` yields :class:`Frame` objects; ``run(out_dir)`` writes the run directory and returns the
    telemetry table and the summary dict.
    """

    def __init__(self, scenario: Scenario, pipeline: bool | None = None):
        from flightsim.fdm import EARTH, FDM, MARS, SceneFrame
        from flightsim.radar_config import RadarConfig, radar_from_config
        from radar.antenna import CosinePowerPattern, two_way_half_angle_rad
        from radar.array import URA
        from radar.propagation import PropagationSettings, RadarFrontEnd, RadioMaterial
        from terrain.collision import Airframe, CollisionWorld
        from terrain.rays import RayCaster

        if not isinstance(scenario, Scenario):
            raise UserError(f"scenario: expected a flightsim Scenario (load_scenario), got {type(scenario).__name__}")
        self.scenario = scenario
        # the frame loop's pipelining (:meth:`_pipelined`): None decides by the cores; the telemetry is the
        # same bit for bit either way
        self.pipeline = pipeline
        #: the kind of ray-stage worker of the last pipelined run ("process" or "thread"), None when serial
        self.ray_stage_worker: str | None = None
        # a benchmark's hooks: _stage_probe() runs right after each frame's ray stage, where it ran (a worker
        # process included), and what it returns is handed to _stage_sink in this process
        self._stage_probe = None
        self._stage_sink = None
        cfg = self.cfg = scenario.config
        where = f"{scenario.source}: radar"
        seed = cfg.simulation.seed
        ss = np.random.SeedSequence(seed)
        s_scene, s_nav, s_noise, s_turb = ss.spawn(4)
        self._nav_seed, self._noise_seed = s_nav, s_noise
        self.turbulence_seed = int(s_turb.generate_state(1)[0] % (2**31 - 1))

        # scene, rays, materials
        self.scene, self.building_names = build_scene(cfg, np.random.default_rng(s_scene), scenario.base_dir)
        self.ray_backend = cfg.terrain.ray_backend
        self.caster = RayCaster(self.scene, backend=self.ray_backend)
        radar_fields = {k: v for k, v in cfg.radar.model_dump().items() if k in RadarConfig.model_fields}
        self.radar = radar_from_config(RadarConfig(**radar_fields), where)
        self.fmcw = self.radar.fmcw
        budget = self.radar.budget
        carrier = self.fmcw.carrier_hz
        self.materials = {i: RadioMaterial.from_spec(spec, carrier) for i, spec in self.scene.material_specs().items()}
        rcv = {}
        if cfg.radar.coupling_power_dbm is not None:
            rcv = dict(coupling_range_m=0.0, coupling_power_w=10 ** (cfg.radar.coupling_power_dbm / 10) * 1e-3)
        self.receiver = self.radar.receiver(**rcv)
        tx_pat, rx_pat = budget.antenna_patterns()
        self.beam_half_angle_rad = float(two_way_half_angle_rad(tx_pat, rx_pat))  # -3 dB, the footprint drawn
        level = cfg.processing.nearest_in_beam_level_db
        self.half_angle_rad = min(float(two_way_half_angle_rad(tx_pat, rx_pat, level)), math.pi / 2)
        # mount and array, in the radar frame (body frame rotated by the mount orientation)
        m = cfg.radar.mount
        self.r_mount = body_to_scene(*np.radians(m.orientation_deg))
        # body_to_scene gives body->ENU for level-north; the mount rotation is body->radar relative: strip NED->ENU
        self.r_mount = NED_TO_ENU.T @ self.r_mount
        self.antenna_offset_body_m = np.asarray(m.position_m, float)
        tx_radar = self.r_mount.T @ self.antenna_offset_body_m
        a = cfg.radar.array
        self.array = None
        rx_positions = [tx_radar]
        patterns = [rx_pat]
        if a.type != "none":
            elem = CosinePowerPattern.from_beamwidth(math.radians(a.element_beamwidth_deg), a.element_gain_dbi)
            nx, ny = (a.nx, a.ny) if a.type == "ura" else (a.nx, 1)
            if a.type == "ula":
                from radar.array import ULA

                self.array = ULA(a.nx, a.spacing_wavelengths, carrier)
            else:
                centre = tuple(tx_radar + np.asarray(a.centre_m))
                self.array = URA(nx, ny, a.spacing_wavelengths, carrier, centre_m=centre)
            rx_positions.extend(self.array.positions_m)
            patterns.extend([elem] * self.array.n_elements)
        self._half_beam_rad = math.radians(30.0)
        if self.array is not None and a.type == "ura":
            try:
                self._half_beam_rad = max(self.array.beamwidth_cut_rad(-3.0) / 2, math.radians(4.0))
            except Exception:  # a beamwidth the cut cannot find keeps 30 deg
                pass
        self.front = RadarFrontEnd(carrier, budget.tx_power_w, tx_pat, tuple(patterns), np.array(rx_positions),
                                   tx_radar, 0.0)
        p = cfg.processing
        self.settings = PropagationSettings(n_rays=p.n_rays, max_bounces=p.max_bounces, max_reflectors=p.max_reflectors)
        self.ramps = cfg.radar.ramps_per_frame
        if self.fmcw.shape == "triangle" and self.ramps % 2:
            raise UserError(f"{where}.ramps_per_frame: a triangle needs an even number of ramps, got {self.ramps}")
        self.frame_dt_s = 1.0 / cfg.radar.frame_rate_hz
        frame_time = self.ramps * self.fmcw.ramp_duration_s
        if frame_time > self.frame_dt_s + 1e-12:
            raise UserError(f"{where}.ramps_per_frame: {self.ramps} ramps last {frame_time:.4g} s, longer than a "
                            f"frame at {cfg.radar.frame_rate_hz} Hz")
        self.modes = self._build_modes(rcv, tx_radar, where)
        self.frame_time_s = max([frame_time] + [self.ramps * m.fmcw.ramp_duration_s for m in self.modes])
        # FDM
        planet = MARS if cfg.simulation.planet == "mars" else EARTH
        s = cfg.simulation
        self.scene_frame = SceneFrame(planet, math.radians(s.origin_lat_deg), math.radians(s.origin_lon_deg),
                                      s.origin_alt_m)
        self.fdm_dt_s = 1.0 / s.fdm_rate_hz
        self._fdm_cls = FDM
        from flightsim.fdm import aircraft_spec

        spec = aircraft_spec(cfg.aircraft.model)
        if spec.planet != s.planet:
            raise UserError(f"{scenario.source}: aircraft.model = {cfg.aircraft.model!r}: flies on {spec.planet}, "
                            f"the scenario is on {s.planet}")
        self.spec = spec
        if not cfg.aircraft.plan and cfg.aircraft.trajectory_file is None:
            raise UserError(f"{scenario.source}: aircraft.plan: give [[aircraft.plan]] segments or trajectory_file")
        if cfg.aircraft.trajectory_file is None and cfg.aircraft.initial is None:
            raise UserError(f"{scenario.source}: aircraft.initial: required with a plan")
        self.plan = build_plan(cfg)
        box = cfg.aircraft.airframe_box_m or (max(spec.chord_m, 0.3), spec.span_m, 0.12)
        self._airframe_box = box
        self._Airframe = Airframe
        self.collision = CollisionWorld(self.scene)
        self.truth_rays = 1024
        self._track_history: collections.deque = collections.deque(maxlen=64)  # (t, agl_array_m, vz_array_mps)
        self.summary_partial: dict = {}

    # ---------------------------------------------------------------------------------------- radar modes
    def _build_modes(self, rcv: dict, tx_radar: np.ndarray, where: str) -> tuple:
        """The radar modes of ``[[radar.modes]]``, each built once: mode 0 is the ``[radar]`` table (the
        radar built above), mode i the i-th entry. Empty without modes (one radar for the whole run)."""
        from flightsim.radar_config import RadarConfig, radar_from_config
        from radar.antenna import two_way_half_angle_rad
        from radar.propagation import RadarFrontEnd, RadioMaterial

        cfg = self.cfg
        if not cfg.radar.modes:
            return ()
        if cfg.radar.array.type != "none":
            raise UserError(f'{where}.modes: radar modes switch the single antenna; set radar.array.type = "none" '
                            f"(got {cfg.radar.array.type!r})")
        level = cfg.processing.nearest_in_beam_level_db  # the truth's cone, in every mode alike
        modes = [_RadarMode(cfg.radar.preset or "radar", self.radar, self.fmcw, self.receiver, self.front,
                            self.materials, self.half_angle_rad, math.inf, 0.0)]
        for i, m in enumerate(cfg.radar.modes):
            w = f"{where}.modes.{i}"
            if m.below_agl_m >= modes[-1].below_agl_m:
                raise UserError(f"{w}.below_agl_m: list the modes from the highest band down ({m.below_agl_m:g} m "
                                f"after {modes[-1].below_agl_m:g} m)")
            radar = radar_from_config(RadarConfig(**{k: v for k, v in m.model_dump().items()
                                                     if k in RadarConfig.model_fields}), w)
            fm = radar.fmcw
            if fm.shape == "triangle" and self.ramps % 2:
                raise UserError(f"{w}.shape: a triangle needs an even radar.ramps_per_frame, got {self.ramps}")
            frame_time = self.ramps * fm.ramp_duration_s
            if frame_time > self.frame_dt_s + 1e-12:
                raise UserError(f"{w}.modulation_hz: {self.ramps} ramps last {frame_time:.4g} s, longer than a "
                                f"frame at {cfg.radar.frame_rate_hz} Hz")
            top = m.below_agl_m + m.hysteresis_m
            if top > radar.max_range_m:
                raise UserError(f"{w}.below_agl_m: the mode serves up to {top:g} m (below_agl_m + hysteresis_m), "
                                f"beyond its design range {radar.max_range_m:.0f} m")
            name = m.name or m.preset or f"mode_{i + 1}"
            if name in [x.name for x in modes]:
                raise UserError(f"{w}.name: {name!r} names two modes; give each mode a name")
            tx_pat, rx_pat = radar.budget.antenna_patterns()
            front = RadarFrontEnd(fm.carrier_hz, radar.budget.tx_power_w, tx_pat, (rx_pat,), np.array([tx_radar]),
                                  tx_radar, 0.0)
            materials = self.materials if fm.carrier_hz == self.fmcw.carrier_hz else {
                j: RadioMaterial.from_spec(spec, fm.carrier_hz) for j, spec in self.scene.material_specs().items()}
            modes.append(_RadarMode(name, radar, fm, radar.receiver(**rcv), front, materials,
                                    min(float(two_way_half_angle_rad(tx_pat, rx_pat, level)), math.pi / 2),
                                    m.below_agl_m, m.hysteresis_m))
        return tuple(modes)

    def _mode_for(self, agl_m: float, current: int | None) -> int:
        """The mode serving ``agl_m``: the lowest band whose ``below_agl_m`` it is under; from ``current``,
        down as soon as it is under a lower band's threshold, up only once it is ``hysteresis_m`` above the
        current band's (a noisy estimate at a threshold does not chatter)."""
        modes = self.modes
        if current is None:
            return max([0] + [i for i, m in enumerate(modes) if agl_m < m.below_agl_m])
        m = current
        while m + 1 < len(modes) and agl_m < modes[m + 1].below_agl_m:
            m += 1
        while m > 0 and agl_m >= modes[m].below_agl_m + modes[m].hysteresis_m:
            m -= 1
        return m

    def _select_mode(self, k: int, state) -> list:
        """Make the radar mode of frame ``k`` the current radar (``self.radar``, ``fmcw``, ``receiver``,
        ``front``, ``materials``, ``half_angle_rad``, read by the frame's processing) and return its events.

        The mode follows the single antenna's slant-corrected AGL estimate of the previous frame: the
        altimeter's own measurement, vertical like the thresholds (the raw range reads the slant range);
        the truth never steers it after the start. Frame 0 has no estimate yet, so it takes the mode of
        the antenna's true AGL, standing in for the altitude navigation hands the altimeter at switch-on.
        An invalid estimate holds the mode; after ``_MODE_LOST_FRAMES`` invalid frames in a row the radar
        goes back to mode 0 (the [radar] table, the longest range) to find the ground again.
        """
        events = []
        if self._mode is None:
            r_body = body_to_scene(state.roll_rad, state.pitch_rad, state.yaw_rad)
            antenna = np.asarray(state.position_enu_m, float) + r_body @ self.antenna_offset_body_m
            agl = float(self.scene.agl_true_m(antenna[None])[0])
            new = self._mode_for(agl if np.isfinite(agl) else math.inf, None)
            events.append(("INFO", f"radar mode {self.modes[new].name} at frame 0 (true AGL {agl:.0f} m)"))
            self.mode_switches.append({"frame": k, "time_s": float(state.time_s), "from": None,
                                       "to": self.modes[new].name, "agl_m": _finite_or_none(agl),
                                       "agl_source": "agl_true_m"})
        else:
            agl = self._mode_agl_m
            if np.isfinite(agl):
                self._mode_lost = 0
                new = self._mode_for(agl, self._mode)
            else:
                self._mode_lost += 1
                new = 0 if self._mode_lost >= _MODE_LOST_FRAMES else self._mode
            if new != self._mode:
                old = self.modes[self._mode].name
                why = (f"estimated AGL {agl:.0f} m" if np.isfinite(agl)
                       else f"no AGL estimate for {self._mode_lost} frames")
                events.append(("INFO", f"radar mode {old} -> {self.modes[new].name} at t = {state.time_s:.2f} s "
                                       f"({why})"))
                self.mode_switches.append({"frame": k, "time_s": float(state.time_s), "from": old,
                                           "to": self.modes[new].name, "agl_m": _finite_or_none(agl),
                                           "agl_source": "agl_slant_corrected_m"})
        self._mode = new
        self._use_mode(new)
        return events

    def _lowest_snr_fmcw(self, table):
        """The waveform of the run's lowest-SNR frame (its radar mode's; the one radar without modes)."""
        if not self.modes or "radar_mode" not in table.column_names or table.num_rows == 0:
            return self.fmcw
        snr = np.asarray(table.column("snr_db").to_numpy(zero_copy_only=False), float)
        if not np.any(np.isfinite(snr)):
            return self.fmcw
        mode = int(table.column("radar_mode")[int(np.nanargmin(snr))].as_py())
        return self.modes[mode].fmcw

    def _use_mode(self, i: int) -> None:
        m = self.modes[i]
        self.radar, self.fmcw, self.receiver, self.front = m.radar, m.fmcw, m.receiver, m.front
        self.materials, self.half_angle_rad = m.materials, m.half_angle_rad

    # -------------------------------------------------------------------------------------------- flight
    def _terrain_fn(self):
        scene = self.scene
        top = float(scene.mesh.bounds[1, 2]) + 1.0

        def height(east_m: float, north_m: float) -> float:
            h = scene.height_below_point(east_m, north_m, top)
            return h if math.isfinite(h) else 0.0

        return height

    def _set_airframe(self) -> None:
        """The airframe's collision shape (its box and the FDM's gear points) and its reach, the farthest
        of its points from the CG: fixed for the flight, built once it knows its gear."""
        self.airframe = self._Airframe(box_m=self._airframe_box, gear_points_m=self.gear_body)
        self._reach_m = max(0.5 * float(np.linalg.norm(self._airframe_box)),
                            float(np.max(np.linalg.norm(self.gear_body, axis=1), initial=0.0)))

    def _flight(self):
        """Yields FlightState objects at every FDM step (the kinematic trajectory or the autopilot flying
        the plan); returns the end reason of the plan ("completed" or "touchdown")."""
        from flightsim.fdm import InitialState, WindModel
        from flightsim.fdm.autopilot import make_autopilot
        from flightsim.fdm.wind import CosineGust, SteadyWind, Turbulence

        cfg = self.cfg
        if cfg.aircraft.trajectory_file is not None:
            from flightsim.fdm import KinematicFlight, read_trajectory_csv

            traj = read_trajectory_csv(self.scenario.base_dir / cfg.aircraft.trajectory_file, self.scene_frame)
            kf = KinematicFlight(traj, self.scene_frame, self._terrain_fn(), self.fdm_dt_s)
            self.gear_body = np.zeros((0, 3))
            self._set_airframe()
            self.initial_atmosphere = (float("nan"),) * 3
            self.gravity = float("nan")
            s = kf.state()
            self.initial_atmosphere = (s.temperature_k, s.pressure_pa, s.density_kg_m3)
            yield s
            while not kf.done:
                kf.step()
                yield kf.state()
            return "completed"
        fdm = self._fdm_cls(cfg.aircraft.model, self.scene_frame, terrain=self._terrain_fn(), dt_s=self.fdm_dt_s)
        self.fdm = fdm
        i = cfg.aircraft.initial
        s = fdm.initialize(InitialState(tuple(i.position_enu_m), math.radians(i.heading_deg), i.airspeed_m_s,
                                        math.radians(i.flight_path_deg), math.radians(i.bank_deg), i.trim))
        self.gear_body = np.asarray(fdm.gear_points_body(), float)
        self._set_airframe()
        self.gravity = fdm.gravity_m_s2()
        self.initial_atmosphere = fdm.atmosphere()
        w = cfg.wind
        wind = None
        if any(w.steady_enu_m_s) or w.gusts or w.turbulence is not None:
            turb = None
            if w.turbulence is not None:
                turb = Turbulence(w.turbulence.severity, self.turbulence_seed, w.turbulence.wind_at_20ft_m_s)
            wind = WindModel(SteadyWind(tuple(w.steady_enu_m_s)),
                             tuple(CosineGust(g.start_s, g.magnitude_m_s, tuple(g.direction_enu), g.ramp_s, g.steady_s,
                                              g.end_s) for g in w.gusts), turb)
            wind.apply_initial(fdm)
        ap = make_autopilot(fdm)
        ap.reset(s)
        yield s
        multirotor = self.spec.kind == "multirotor"
        for k, seg in enumerate(self.plan):
            t0 = s.time_s
            ap.start_segment(s)
            while not ap.segment_step(seg, s, fdm.dt_s, s.time_s - t0):
                if wind is not None:
                    wind.update(fdm, s.time_s)
                fdm.step()
                s = fdm.state()
                yield s
                if multirotor and s.wow and s.velocity_enu_m_s[2] > -0.05:
                    return "touchdown"
            if s.wow and k == len(self.plan) - 1:
                return "touchdown"
        return "completed"

    # --------------------------------------------------------------------------------------------- radar
    def _attitude_estimate(self, state, rng: np.random.Generator) -> np.ndarray:
        nav = self.cfg.navigation
        noise = rng.standard_normal(2) * math.radians(nav.attitude_noise_deg)
        bias = math.radians(nav.attitude_bias_deg)
        return np.array([state.roll_rad + bias + noise[0], state.pitch_rad + bias + noise[1], state.yaw_rad])

    def _stage_report(self, report) -> None:
        """Hand what ``_stage_probe`` returned after a frame's ray stage (in the worker, or here when serial)
        to ``_stage_sink``: a benchmark's hooks, None otherwise."""
        if self._stage_sink is not None:
            self._stage_sink(report)

    def _ray_stage(self, state):
        """A frame's ray stage where it runs (a pipelined worker, or here when serial): its paths and what
        ``_stage_probe`` returns right after it (None without the hook)."""
        paths = self._frame_paths(state)
        return paths, (self._stage_probe() if self._stage_probe is not None else None)

    def _frame_paths(self, state):
        """The paths of the frame at ``state`` (the ray stage: pose, propagation, echoes beyond the design
        range dropped). It depends on the state and the radar mode only, so the pipelined frame loop runs
        it for the next frame while this one is processed."""
        from radar.propagation import Pose, propagate
        from radar.synthesis import total_delays_s

        fm = self.fmcw
        r_radar = body_to_scene(state.roll_rad, state.pitch_rad, state.yaw_rad) @ self.r_mount
        cg = np.asarray(state.position_enu_m, float)
        pose = Pose(cg, r_radar, np.asarray(state.velocity_enu_m_s, float), self.r_mount.T @ state.body_rates_rad_s)
        paths = propagate(self.caster, self.materials, self.front, pose, self.scene.seed, self.settings)
        # echoes from beyond the radar's design range land in the blanked start of the next ramp: not sampled
        far = total_delays_s(fm, paths) > fm.blanking_s
        if np.any(far):
            paths = paths.select(~far)
        return paths

    def _radar_frame(self, k: int, state, rng_nav, rng_noise, paths=None) -> Frame:
        from radar.channel import noise_variance_w, receive
        from radar.detection import (
            boresight_tilt_rad,
            vertical_range_m,
        )
        from radar.frames import true_nadir_body
        from radar.imaging import (
            array_altitude,
            beam_profiles,
            discrete_returns,
            ground_inclination,
            noise_floor,
            range_cube,
        )

        cfg, fm = self.cfg, self.fmcw
        r_body = body_to_scene(state.roll_rad, state.pitch_rad, state.yaw_rad)
        r_radar = r_body @ self.r_mount
        att = self._attitude_estimate(state, rng_nav)
        r_radar_est = body_to_scene(*att) @ self.r_mount
        cg = np.asarray(state.position_enu_m, float)
        antenna = cg + r_body @ self.antenna_offset_body_m
        if paths is None:
            paths, report = self._ray_stage(state)
            self._stage_report(report)
        x = receive(fm, paths, self.receiver, rng_noise, n_ramps=self.ramps)
        row: dict = {"frame": k, "sim_time_s": float(state.time_s), "east_m": antenna[0], "north_m": antenna[1],
                     "up_m": antenna[2], "roll_rad": state.roll_rad, "pitch_rad": state.pitch_rad,
                     "yaw_rad": state.yaw_rad}
        # ---- truth
        agl = float(self.scene.agl_true_m(antenna[None])[0])
        boresight = r_radar @ np.array([0.0, 0.0, 1.0])
        nib = float(self.scene.nearest_in_beam_m(antenna, boresight, self.half_angle_rad, self.truth_rays))
        row["agl_true_m"] = agl if np.isfinite(agl) else math.nan
        row["nearest_in_beam_m"] = nib if np.isfinite(nib) else math.nan
        vel = np.asarray(state.velocity_enu_m_s, float)
        row["vz_true_mps"] = float(vel[2])
        # ---- single antenna (element 0): leading edge of its range profile, up and down ramps apart
        p = cfg.processing
        cube_all = range_cube(x, fm, p.window, p.sidelobe_db, p.oversample)  # one FFT pass for every element
        cube0 = dataclasses.replace(cube_all, spectra=cube_all.spectra[:1])
        b_est = r_radar_est @ np.array([0.0, 0.0, 1.0])  # boresight from the attitude estimate
        rng_single, vr_edges, prof0 = self._single_antenna(cube0)
        # up and down edges further apart than the largest plausible Doppler belong to different returns
        valid = bool(np.isfinite(rng_single) and p.single_min_range_m < rng_single <= self.radar.max_range_m
                     and not abs(vr_edges) > p.max_radial_speed_m_s)
        vr_single = vr_edges
        vr_triangles = None
        if p.doppler_method == "beats" and fm.shape == "triangle":
            vr_triangles = self._doppler_beats(x[0])
            vr_single = float(np.mean(vr_triangles)) if vr_triangles.size else math.nan
            if abs(vr_single) > p.max_radial_speed_m_s:
                vr_single = math.nan
        row["agl_single_m"] = rng_single if valid else math.nan
        row["agl_single_valid"] = valid
        tilt = float(boresight_tilt_rad(att[0], att[1]))
        row["agl_slant_corrected_m"] = float(vertical_range_m(rng_single, tilt)) if valid else math.nan
        row["vz_single_mps"] = self._vz(vr_single, b_est, vel) if valid else math.nan
        if vr_triangles is not None:
            # each triangle converted like the frame (no plausibility gate on one triangle); NaN when the
            # single antenna's range is invalid
            row["vz_single_triangles_mps"] = (self._vz(vr_triangles, b_est, vel).tolist() if valid
                                              else [math.nan] * len(vr_triangles))
        # ---- SNR: incoherent signal power of element 0 over the noise variance
        sel = paths.element == 0
        p_sig = float(np.sum(np.abs(paths.amplitude[sel]) ** 2)) * 10 ** (-self.receiver.loss_db / 10)
        p_noise = noise_variance_w(fm, self.receiver)
        row["snr_db"] = 10 * math.log10(p_sig / p_noise) if p_sig > 0 else math.nan
        row["n_paths"] = int(paths.n_paths)
        row["n_nlos_paths"] = int(np.sum(~paths.is_los))
        extras: dict = {}
        # ---- array
        n_obst = 0
        if self.array is not None:
            cube = dataclasses.replace(cube_all, spectra=cube_all.spectra[1:])
            nadir = true_nadir_body(r_radar_est)
            pw, _ = beam_profiles(cube, self.array, nadir[None])
            threshold = p.threshold_db
            if p.array_dynamic_range_db is not None:
                # a return far below the nadir beam's strongest is a sidelobe/off-nadir echo, not the ground
                peak_db = 10 * math.log10(float(pw.max()) / max(float(noise_floor(pw)[0, 0]), 1e-300))
                threshold = max(threshold, peak_db - p.array_dynamic_range_db)
            if p.nadir_tolerance_deg is not None:
                tol = math.radians(p.nadir_tolerance_deg)
            else:
                # the leading-edge bin of a surface R below holds a disc of angular radius sqrt(2 w / R): the
                # one-source direction of its return scatters within it; anything further off is not nadir
                r_peak = float(cube.range_m[int(np.argmax(pw[0]))])
                tol = float(np.clip(math.sqrt(2 * cube.kernel_width_m / max(r_peak, 1e-3)), math.radians(4.0),
                                    self._half_beam_rad))
            track = self._array_track_m(float(state.time_s)) if p.array_track else None
            est = array_altitude(cube, self.array, rotation=r_radar_est, threshold_db=threshold,
                                 min_rho=p.min_rho, nadir_tolerance_rad=tol, max_candidates=p.max_candidates,
                                 edge_fit=p.array_edge_fit, track_m=track)
            ok = bool(np.isfinite(est.altitude_m))
            row["agl_array_m"] = float(est.altitude_m) if ok else math.nan
            row["agl_array_valid"] = ok
            nadir_scene = np.array([0.0, 0.0, -1.0])
            v_r = est.radial_velocity_m_s if abs(est.radial_velocity_m_s) <= p.max_radial_speed_m_s else math.nan
            row["vz_array_mps"] = self._vz(v_r, nadir_scene, vel) if ok else math.nan
            if ok:
                self._track_history.append((float(state.time_s), row["agl_array_m"], row["vz_array_mps"]))
            if p.obstacles and k % p.obstacles_every_n_frames == 0:
                try:
                    dr = discrete_returns(cube, self.array, rotation=r_radar_est,
                                          altitude_m=est.altitude_m if ok else None, position_m=antenna,
                                          max_returns=p.max_obstacles, near_field=p.obstacles_near_field)
                    obst = dr.target_class == 1
                    n_obst = int(obst.sum())
                    extras["obstacles"] = dr.point_scene[obst]
                    extras["terrain_map"] = dr.point_scene[~obst]
                except Exception as err:
                    extras["obstacle_error"] = str(err)
            power, _ = beam_profiles(cube, self.array, est.nadir_body[None])
            extras["range_time_row"] = 10 * np.log10(np.maximum(power[0], 1e-30))
            extras["range_axis_m"] = cube.range_m
            extras["cube"] = cube
        else:
            row.update(agl_array_m=math.nan, agl_array_valid=False, vz_array_mps=math.nan)
        row["n_obstacles"] = n_obst
        if p.snr_reference:
            from radar.budget import snr_eq10_db

            below = self.caster.cast(antenna[None], np.array([[0.0, 0.0, -1.0]]))
            mat = self.materials.get(int(np.asarray(below.material)[0])) if np.isfinite(below.distance[0]) else None
            if mat is not None and np.isfinite(agl):
                s0 = float(mat.sigma0_of(np.zeros(1))[0])
                row["snr_eq10_db"] = float(snr_eq10_db(self.radar.budget, fm.wavelength_m,
                                                       fm.effective_noise_bandwidth_hz, agl, 10 * math.log10(s0),
                                                       form="tsys"))
        if p.inclination:
            hit = self.caster.cast(antenna[None], np.array([[0.0, 0.0, -1.0]]))
            n_true = np.asarray(hit.normal, float)[0]
            row["ground_slope_true_deg"] = math.degrees(math.acos(min(1.0, abs(float(n_true[2]))))) \
                if np.isfinite(hit.distance[0]) else math.nan
            row["ground_slope_deg"] = math.nan
            if self.array is not None:
                try:
                    fit = ground_inclination(cube, self.array, rotation=r_radar_est, position_m=antenna)
                    row["ground_slope_deg"] = math.degrees(fit.slope_rad)
                except Exception as err:
                    extras["inclination_error"] = str(err)
        # ---- clearance
        af = self.airframe
        clear = self.collision.clearance(af, cg, r_body)
        row["clearance_m"] = float(min(clear.airframe_m, np.min(clear.gear_m, initial=np.inf)))
        extras["beat_spectrum_db"] = 10 * np.log10(np.maximum(prof0, 1e-30))
        extras["beat_range_axis_m"] = cube0.range_m
        extras["antenna"] = antenna
        extras["r_body"] = r_body
        extras["airframe"] = af
        return Frame(k, state, att, paths, x, row, extras)

    def _array_track_m(self, t_s: float) -> float | None:
        """The array altitude predicted for time ``t_s`` from the last valid estimates (None: no track).

        Each valid estimate of the last second is carried forward with the median of their vertical speeds
        (the array's Doppler) and the median of those predictions is the track; a track whose newest
        estimate is more than three frames old is lost."""
        h = self._track_history
        if not h or t_s - h[-1][0] > 3.0 * self.frame_dt_s + 1e-9:
            return None
        recent = [e for e in h if e[0] >= h[-1][0] - 1.0]
        vz = np.array([e[2] for e in recent])
        vz = vz[np.isfinite(vz)]
        slope = float(np.median(vz)) if vz.size else 0.0
        # the median of the recent estimates carried forward: one wrong frame does not move the track
        return float(np.median([e[1] + slope * (t_s - e[0]) for e in recent]))

    def _single_antenna(self, cube) -> tuple[float, float, np.ndarray]:
        """Range (leading edge of the first strong return, metres) and radial velocity (m/s, > 0 closing)
        of a one-element cube, and its ramp-mean power profile. A triangle's up and down ramps are measured
        apart: the up ramp reads f_d / (2S/c) short, the down ramp as much long (DESIGN.md), so the mean
        cancels the Doppler and half the difference gives it."""
        from radar.constants import SPEED_OF_LIGHT_M_S
        from radar.imaging import first_return, noise_floor

        p = self.cfg.processing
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
                peak_db = 10 * math.log10(float(pw.max()) / max(float(floor[0, 0]), 1e-300))
                thr = max(thr, peak_db - p.single_dynamic_range_db)
            r, _, pk = first_return(pw[None], cube.range_m, None, thr, 0.0, cube.kernel_width_m, floor, cube.kernel)
            return float(r[0]) if pk[0] >= 0 else math.nan

        if sign is not None and np.any(sign > 0) and np.any(sign < 0):
            r_up, r_dn = edge(power[sign > 0].mean(axis=0)), edge(power[sign < 0].mean(axis=0))
            mean = 0.5 * (r_up + r_dn)
            f_d = 0.5 * (r_dn - r_up) * cube.beat_hz_per_m
            return mean, f_d * SPEED_OF_LIGHT_M_S / (2 * cube.carrier_hz), prof
        return edge(prof), math.nan, prof

    def _doppler_beats(self, x0: np.ndarray) -> np.ndarray:
        """(n_triangles,) radial velocities (m/s, > 0 closing) of element 0, one per triangle: f_d =
        (f_b2 - f_b1) / 2 from the strongest peak of each ramp (ML-refined FFT beat,
        radar.detection.estimate_beats), v_r = f_d c / (2 f_c) = (f_b2 - f_b1) lambda / 4. The frame's
        radial velocity is their mean."""
        from radar.detection import estimate_beats

        fm = self.fmcw
        gate = max(fm.beat_hz(self.cfg.processing.single_min_range_m), self.receiver.highpass_hz or 0.0)
        beats = estimate_beats(x0, fm.sample_rate_hz, window="hann", min_beat_hz=float(gate))  # (R,)
        n = (len(beats) // 2) * 2
        up, down = beats[0:n:2], beats[1:n:2]  # ramps 0, 2, ... rise; 1, 3, ... fall
        return (down - up) * fm.wavelength_m / 4.0

    @staticmethod
    def _vz(v_r, b_scene: np.ndarray, vel: np.ndarray):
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

    # ------------------------------------------------------------------------------------------- frames
    def frames(self, duration_s: float | None = None) -> Iterator[Frame]:
        """Fly the scenario and yield each radar frame. ``self.end_reason`` holds why it ended.

        A frame is measured at the state where it is due, once the FDM has flown its ramps (or, when the
        ramps fill the frame to within an FDM step, as the next frame falls due; the last frame, when the
        flight or the duration ends first): the collision world watches every FDM step (:meth:`_crashed`),
        and a crash during a frame's ramps ends the run without that frame (its echoes would come from
        inside the ground)."""
        from flightsim.allocator import keep_freed_memory
        from flightsim.fdm import DivergedError

        keep_freed_memory()  # the frames' numpy temporaries reuse freed memory instead of faulting in pages
        # one BLAS thread while the frames run (restored when they end): the frames' matrices are small, and
        # an idle OpenBLAS thread spins on the core the synthesis's second transform thread needs
        from threadpoolctl import threadpool_limits

        blas = threadpool_limits(limits=1, user_api="blas")

        duration = self.cfg.simulation.duration_s if duration_s is None else duration_s
        rng_nav = np.random.default_rng(self._nav_seed)
        rng_noise = np.random.default_rng(self._noise_seed)
        self._track_history.clear()
        self.end_reason = "duration"
        self.touchdown = None
        self.crash = None
        self.end_events: list = []  # (time_s, level, text) of what ended the run between frames
        self.mode_switches: list = []
        self.diverged = None
        self._mode, self._mode_lost = None, 0
        self._clear_budget_m = 0.0
        flight = self._flight()
        k = 0
        next_t = None
        pending = None  # the state of the next frame, waiting for its ramps to be flown
        pipelined = self._pipelined()
        # pipelined: a frame's ray stage starts in a worker (flightsim.raystage: a forked process, or a thread)
        # as the frame falls due, and the frame is processed (synthesis, estimators) once the next frame has
        # fallen due and its ray stage is under way beside it. The FDM flies no differently (nothing the
        # frames compute feeds back into it), and every end is decided in the serial order: a frame flown
        # before an end is processed before it.
        from flightsim import raystage

        pool = raystage.start(self) if pipelined else None
        self.ray_stage_worker = pool.kind if pool is not None else None
        threads_before = None
        if pipelined:
            from radar.synthesis import set_threads

            threads_before = set_threads(1)  # the second core runs the ray stage, not a transform thread
        pending_fut = None
        ready = None  # pipelined: (k, state, future) of a frame flown and not yet processed

        def start(state):
            return pool.submit(state) if pool is not None else None

        def measure(k_, state, fut):
            paths = None
            if fut is not None:
                paths, report = fut.result()
                self._stage_report(report)
            return self._measure(k_, state, rng_nav, rng_noise, paths)

        def ended():
            return self.end_reason in ("crash", "touchdown")

        def flush():
            """The frame flown and not yet processed, if any (pipelined)."""
            nonlocal ready
            if ready is not None:
                job, ready = ready, None
                yield measure(*job)

        try:
            while True:
                try:
                    s = next(flight)
                except StopIteration as stop:
                    yield from flush()
                    if ended():
                        break
                    if pending is not None:
                        yield measure(k, pending, pending_fut)
                    if stop.value == "touchdown" and self.end_reason == "duration":
                        self._set_touchdown(s)
                        self.end_reason = "touchdown"
                    break
                if s.time_s > duration + 1e-9:
                    yield from flush()
                    if ended():
                        break
                    if pending is not None:
                        yield measure(k, pending, pending_fut)
                    break
                # a pending frame is measured once its ramps are flown, or at the latest when the next frame
                # falls due (ramps that fill the frame to within one FDM step)
                flown = pending is not None and (s.time_s + 1e-9 >= pending.time_s + self.frame_time_s
                                                 or s.time_s + 1e-9 >= next_t)
                crash = self._crashed(s)
                if flown:
                    if pipelined:
                        ready = (k, pending, pending_fut)
                    else:
                        yield measure(k, pending, None)
                    k += 1
                    pending = pending_fut = None
                    if ended():
                        break
                if crash is not None:
                    yield from flush()  # the frame flown before the crash comes first
                    if ended():
                        break
                    self.crash = crash
                    self.end_reason = "crash"
                    self.end_events.append((crash["time_s"], "ERROR", f"crash at t = {crash['time_s']:.2f} s into "
                                                                       f"{crash['object']}"))
                    break
                if next_t is None:
                    next_t = s.time_s
                if s.time_s + 1e-9 < next_t:
                    continue
                pending = s
                pending_fut = start(s)
                next_t += self.frame_dt_s
                yield from flush()  # processed while the new frame's ray stage runs
                if ended():
                    break
        except DivergedError as err:
            yield from flush()
            if not ended():
                self.end_reason = "diverged"
                self.diverged = str(err)
        finally:
            if pool is not None:
                pool.close()
                set_threads(threads_before)
            blas.restore_original_limits()
            if self.modes:  # the Simulation's radar is mode 0 again between runs
                self._use_mode(0)

    def _pipelined(self) -> bool:
        """Whether the frame loop runs the next frame's ray stage beside this frame's processing: with two
        cores or more (unless :func:`set_pipeline_default` turned that off, as sweep workers do), never when a
        radar mode (chosen from the previous frame's estimate) decides the next frame's radar; ``self.pipeline``
        True or False overrides the cores."""
        if self.pipeline is not None:
            return bool(self.pipeline) and not self.modes
        from radar.numeric import available_cores

        return _PIPELINE_BY_DEFAULT and available_cores() >= 2 and not self.modes

    def _measure(self, k: int, s, rng_nav, rng_noise, paths=None) -> Frame:
        """Radar frame ``k`` at state ``s`` (in the radar mode it selects), with its contact check; ``paths``
        when its ray stage has run already."""
        mode_events = self._select_mode(k, s) if self.modes else []
        f = self._radar_frame(k, s, rng_nav, rng_noise, paths)
        if self.modes:
            f.estimates["radar_mode"] = self._mode
            self._mode_agl_m = f.estimates["agl_slant_corrected_m"]
            f.events[:0] = mode_events
        contact = self.collision.contact(f.extras["airframe"], np.asarray(s.position_enu_m, float),
                                         f.extras["r_body"])
        if contact.kind == "crash":
            self.crash = {"time_s": float(s.time_s), "object": ", ".join(contact.objects) or "unknown",
                          "vertical_speed_mps": float(s.velocity_enu_m_s[2])}
            f.events.append(("ERROR", f"crash at t = {s.time_s:.2f} s into {self.crash['object']}"))
            self.end_reason = "crash"
        elif (contact.kind == "touchdown" or s.wow) and s.velocity_enu_m_s[2] > -0.5 and k > 0:
            self._set_touchdown(s)
            f.events.append(("INFO", f"touchdown at t = {s.time_s:.2f} s, v_z = "
                                     f"{s.velocity_enu_m_s[2]:.2f} m/s"))
            self.end_reason = "touchdown"
        if f.estimates["n_obstacles"]:
            f.events.append(("WARN", f"{f.estimates['n_obstacles']} obstacle(s) in the beam"))
        return f

    def _crashed(self, s) -> dict | None:
        """The crash at FDM state ``s`` (time, the objects hit, the vertical speed), or None.

        A crash is the airframe touching the scene (FCL), or, for a fixed wing or a glider, ground
        contact (the gear in the collision world, or JSBSim's weight on wheels) while sinking faster than
        ``_MAX_SINK_M_S``. The collision world is asked only when the aircraft may have used up the
        clearance it had at the last query: each step spends (|v| + r |omega|) dt of it (r the farthest
        airframe or gear point from the CG), so far from the ground this costs nothing and near it every
        step is checked."""
        if self._clear_budget_m > 0.0:
            rot = self._reach_m * float(np.linalg.norm(s.body_rates_rad_s))
            speed = float(np.linalg.norm(s.velocity_enu_m_s)) + rot
            self._clear_budget_m -= speed * self.fdm_dt_s
            if self._clear_budget_m > 0.0 and not s.wow:
                return None
        af = self.airframe
        cg = np.asarray(s.position_enu_m, float)
        r_body = body_to_scene(s.roll_rad, s.pitch_rad, s.yaw_rad)
        contact = self.collision.contact(af, cg, r_body)
        clear = self.collision.clearance(af, cg, r_body)
        self._clear_budget_m = min(clear.airframe_m, float(np.min(clear.gear_m, initial=np.inf))) - _CRASH_MARGIN_M
        vz = float(s.velocity_enu_m_s[2])
        hard = (self.spec.kind != "multirotor" and (contact.kind == "touchdown" or s.wow) and vz < -_MAX_SINK_M_S)
        if contact.kind != "crash" and not hard:
            return None
        objects = contact.objects or tuple(sorted(set(clear.gear_object) | {clear.airframe_object}))
        return {"time_s": float(s.time_s), "object": ", ".join(o for o in objects if o) or "unknown",
                "vertical_speed_mps": vz}

    def _set_touchdown(self, s) -> None:
        self.touchdown = {"time_s": float(s.time_s), "vertical_speed_mps": float(s.velocity_enu_m_s[2]),
                          "position_enu_m": [float(v) for v in s.position_enu_m]}

    # ---------------------------------------------------------------------------------------------- run
    def run(self, out_dir, *, overwrite: bool = False, progress: bool = False, spawn: bool = False,
            connect_url: str | None = None, duration_s: float | None = None):
        """Run the scenario into ``out_dir``: telemetry.parquet, summary.json, scenario.resolved.toml and
        recording.rrd. Returns (telemetry table, summary dict). A failure mid-run keeps the frames
        computed so far (the telemetry stream is compacted) and writes a partial summary with end_reason
        "error" (or "interrupted" on Ctrl-C) before re-raising."""
        from flightsim.expect import estimator_rmse, evaluate_expect, false_estimates
        from flightsim.record.rerun_log import RerunRecorder
        from flightsim.record.telemetry import TELEMETRY_COLUMNS, TelemetryWriter

        out = prepare_out_dir(out_dir, overwrite)
        (out / "scenario.resolved.toml").write_text(self.scenario.to_toml())
        wall0 = time.perf_counter()
        columns = TELEMETRY_COLUMNS
        for flag, extra in _extra_columns().items():
            if getattr(self.cfg.processing, flag):
                columns = columns + extra
        if self.modes:
            import pyarrow as pa

            from flightsim.record.telemetry import Column

            columns = columns + (Column("radar_mode", pa.int64(), "1", "radar mode of the frame: 0 the [radar] "
                                        "table, i the i-th [[radar.modes]] (names in labels)",
                                        tuple(m.name for m in self.modes)),)
        if self.cfg.processing.doppler_method == "beats":
            columns = columns + (_triangle_column(),)
        writer = TelemetryWriter(out, columns)
        rec = None
        if self.cfg.output.rerun:
            rec = RerunRecorder(out / "recording.rrd", recording_id=f"{self.cfg.simulation.name}-"
                                f"{self.cfg.simulation.seed}-{self.scenario.hash[:12]}", spawn=spawn,
                                connect_url=connect_url)
            self._log_static(rec)
        duration = self.cfg.simulation.duration_s if duration_s is None else duration_s
        bar = _progress(duration) if progress else None
        error: BaseException | None = None
        self.end_reason = "duration"
        n = 0
        last_t = 0.0
        try:
            for f in self.frames(duration):
                writer.write(f.estimates)
                if rec is not None:
                    rec.log_frame(self._frame_log(f))
                n += 1
                if bar is not None:
                    bar.update(f.estimates["sim_time_s"] - last_t)
                last_t = f.estimates["sim_time_s"]
        except KeyboardInterrupt as err:
            self.end_reason, error = "interrupted", err
        except Exception as err:
            self.end_reason, error = "error", err
        finally:
            if bar is not None:
                bar.close()
            table = writer.close()
            if rec is not None:
                for t, level, text in getattr(self, "end_events", ()):
                    rec.log_event(max(n - 1, 0), t, level, text)  # on the last frame: no frame was measured
                rec.close()
        summary = {
            "schema_version": SCHEMA_VERSION,
            "scenario": self.cfg.simulation.name,
            "frames": int(table.num_rows),
            "sim_time_s": float(last_t),
            "wall_time_s": time.perf_counter() - wall0,
            "seed": int(self.cfg.simulation.seed),
            "planet": self.cfg.simulation.planet,
            "end_reason": self.end_reason,
            "touchdown": self.touchdown if hasattr(self, "touchdown") else None,
            "crash": self.crash if hasattr(self, "crash") else None,
            "gravity_mps2": _finite_or_none(getattr(self, "gravity", float("nan"))),
            "nearest_in_beam_half_angle_deg": math.degrees(self.half_angle_rad),
            "initial_atmosphere": _atmosphere(getattr(self, "initial_atmosphere", (float("nan"),) * 3)),
            "rmse": estimator_rmse(table),
            "expect": evaluate_expect(self.cfg.expect, table, self),
            "false_estimates": (None if self.cfg.expect.false_estimate_tolerance_m is None else
                                false_estimates(table, self.cfg.expect.false_estimate_tolerance_m,
                                                self._lowest_snr_fmcw(table))),
            "provenance": provenance(self),
        }
        if error is not None:
            summary["error"] = f"{type(error).__name__}: {error}"
        if getattr(self, "diverged", None):
            summary["diverged"] = self.diverged
        if self.modes:
            summary["radar_modes"] = {"names": [m.name for m in self.modes],
                                      "switches": list(getattr(self, "mode_switches", []))}
        summary["realtime_factor"] = summary["sim_time_s"] / summary["wall_time_s"] if summary["wall_time_s"] else None
        (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False, default=_json_default))
        if error is not None:
            raise error
        return table, summary

    # ------------------------------------------------------------------------------------------- rerun
    def _log_static(self, rec) -> None:
        names = self.building_names
        objs = self.scene.objects
        for kind, sel in (("terrain", [o for o in objs if o.name not in names]), ("buildings",
                                                                                [o for o in objs if o.name in names])):
            if not sel:
                continue
            verts, faces, off = [], [], 0
            for o in sel:
                verts.append(np.asarray(o.mesh.vertices))
                faces.append(np.asarray(o.mesh.faces) + off)
                off += len(o.mesh.vertices)
            color = (140, 120, 100) if kind == "terrain" else (170, 170, 190)
            rec.log_mesh(kind, np.concatenate(verts), np.concatenate(faces), color)
        rec.log_array(self.front.rx_positions_m @ self.r_mount.T)

    def _frame_log(self, f: Frame):
        from flightsim.record.rerun_log import FrameLog

        out = self.cfg.output
        heavy = f.index % out.every_n_frames == 0
        e = f.extras
        kw: dict = {}
        if heavy:
            paths = f.paths
            sel0 = np.flatnonzero(paths.element == 0)
            if sel0.size and out.max_rays:
                pick = sel0[np.linspace(0, sel0.size - 1, min(out.max_rays, sel0.size)).astype(int)]
                ant = e["antenna"]
                pts = paths.point[pick]
                seg = np.stack([np.broadcast_to(ant, pts.shape), pts], axis=1)
                los = paths.is_los[pick]
                kw["rays_los"] = seg[los]
                kw["rays_nlos"] = seg[~los]
                kw["hits"] = pts
            for key in ("obstacles", "terrain_map"):
                if key in e:
                    kw[key] = e[key]
            # beam footprint: the -3 dB cone on a horizontal plane at the true AGL
            agl = f.estimates["agl_true_m"]
            if np.isfinite(agl):
                ang = np.linspace(0, 2 * np.pi, 33)
                rad = agl * math.tan(self.beam_half_angle_rad)
                ant = e["antenna"]
                kw["beam_footprint"] = np.column_stack([ant[0] + rad * np.cos(ang), ant[1] + rad * np.sin(ang),
                                                        np.full(ang.size, ant[2] - agl)])
            step = max(1, len(e["beat_spectrum_db"]) // 512)
            kw["beat_spectrum_db"] = e["beat_spectrum_db"][::step]
            kw["beat_range_axis_m"] = e["beat_range_axis_m"][::step]
            if "range_time_row" in e:
                kw["range_time_row"] = e["range_time_row"][:: max(1, len(e["range_time_row"]) // 512)]
                kw["doa_spectrum"] = self._doa_image(e["cube"], f)
        return FrameLog(frame=f.index, sim_time_s=f.estimates["sim_time_s"], position_m=e["antenna"],
                        rotation_body_to_scene=e["r_body"], scalars=f.estimates, events=f.events, **kw)

    def _doa_image(self, cube, f: Frame) -> np.ndarray:
        """Beam power (dB) over an (el, az) grid at the array's return bin: the DOA view of the frame."""
        from radar.array import direction_from_azel
        from radar.imaging import beam_profiles

        n = self.cfg.processing.doa_grid
        az = np.linspace(-np.pi, np.pi, 2 * n, endpoint=False)
        el = np.linspace(np.radians(30.0), np.radians(90.0), n)
        aa, ee = np.meshgrid(az, el)
        d = direction_from_azel(aa.ravel(), ee.ravel())
        r = f.estimates["agl_array_m"]
        if np.isfinite(r):
            b = int(np.argmin(np.abs(cube.range_m - r)))
        else:
            b = int(np.argmax(np.abs(cube.spectra).sum((0, 1))))
        sub = type(cube)(cube.spectra[:, :, b:b + 1], cube.range_m[b:b + 1], cube.carrier_hz, cube.kernel_width_m,
                         cube.bin_m)
        power, _ = beam_profiles(sub, self.array, d)
        return (10 * np.log10(np.maximum(power[:, 0], 1e-30))).reshape(n, 2 * n)


# ------------------------------------------------------------------------------------------ helpers
def prepare_out_dir(out_dir, overwrite: bool) -> Path:
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a directory")
    if out.exists() and any(out.iterdir()):
        if not overwrite:
            raise UserError(f"--out {out}: directory is not empty (use --overwrite)")
        for name in ("telemetry.parquet", "telemetry.arrows", "summary.json", "scenario.resolved.toml",
                     "recording.rrd"):
            (out / name).unlink(missing_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    return out


def _finite_or_none(v):
    v = float(v)
    return v if math.isfinite(v) else None


def _atmosphere(t_p_rho) -> dict:
    t, p, rho = t_p_rho
    return {"density_kg_m3": _finite_or_none(rho), "pressure_pa": _finite_or_none(p),
            "temperature_k": _finite_or_none(t)}


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


def provenance(sim: Simulation) -> dict:
    import importlib.metadata as md

    versions = {"python": sys.version.split()[0]}
    for pkg in ("flightsim", "numpy", "scipy", "jsbsim", "trimesh", "embreex", "python-fcl", "rerun-sdk", "pyarrow",
                "pydantic", "finufft"):
        try:
            versions[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            versions[pkg] = None
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).resolve().parent).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        rev = None
    return {"versions": versions, "git_revision": rev, "ray_backend": sim.ray_backend,
            "scenario_hash": sim.scenario.hash}


class _StderrBar:
    def __init__(self, total: float):
        self.total, self.done, self._last = total, 0.0, -1

    def update(self, dt: float) -> None:
        self.done += dt
        pct = int(100 * self.done / self.total) if self.total else 100
        if pct != self._last:
            self._last = pct
            print(f"\r  sim time {self.done:7.1f} / {self.total:.1f} s  [{pct:3d} %]", end="", file=sys.stderr)

    def close(self) -> None:
        print(file=sys.stderr)


def _progress(total_s: float):
    try:
        from tqdm import tqdm

        return tqdm(total=total_s, unit="sim s", file=sys.stderr, bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s "
                    "[{elapsed}<{remaining}]")
    except ImportError:  # pragma: no cover
        return _StderrBar(total_s)
