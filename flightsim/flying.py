"""Flight and contact: the aircraft's states at every FDM step (JSBSim flying the plan through the autopilot,
with wind, or a recorded trajectory flown back kinematically), the estimates its flight control reads, and the
collision world's verdict on them.

A crash is the airframe touching the scene (FCL), or, for a fixed wing or a glider, ground contact (the gear
in the collision world, or JSBSim's weight on wheels) while sinking faster than its landing gear takes
(``AircraftSpec.landing_sink_limit_m_s``).

Closed loop. A segment whose ``altitude_source`` is a radar estimate reads it through the
:class:`EstimateBus`: the frame loop hands each processed frame's row over (:meth:`Flight.hand_over`), and
the word is the flight control's from the frame's time plus the bus latency (no earlier than the frame is
measured) until the next frame's, as a bus word is held. The barometer (flightsim.fdm.baro) is read at every
FDM step at its own rate.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from flightsim.errors import UserError
from flightsim.fdm import InitialState, WindModel
from flightsim.fdm.autopilot import (
    Approach,
    HeightReading,
    Hover,
    Translate,
    VerticalDescent,
    make_autopilot,
)
from flightsim.fdm.baro import Barometer
from flightsim.fdm.wind import CosineGust, SteadyWind, Turbulence
from radar.frames import body_to_scene
from terrain.collision import Airframe

#: Distance (m) kept between the aircraft and the scene before the collision world is asked again.
CRASH_MARGIN_M = 0.5

#: altitude source -> (its AGL column, that column's validity flag, its vertical-speed column, that column's flag).
#: The AGL is the antenna's (the single antenna's slant-corrected, or a track of it or of the array's).
RADAR_SOURCES = {
    "single": ("agl_slant_corrected_m", "agl_single_valid", "vz_single_mps", "vz_single_valid"),
    "single_track": ("agl_single_track_m", "single_track_valid", "vz_single_track_mps", "single_track_valid"),
    "array_track": ("agl_array_track_m", "array_track_valid", "vz_array_track_mps", "array_track_valid"),
}


def bus_timing(processing) -> tuple[float, float]:
    """(latency_s, coast_s) of the estimates the flight control reads: the trackers' settings
    (``[processing.tracker]``, flightsim.estimators.track.TrackerSettings), for every radar source."""
    from flightsim.estimators.track import settings_of

    t = settings_of(processing)
    return float(t.latency_s), float(t.coast_s)


def plan_sources(plan) -> tuple[str, ...]:
    """The altitude sources a plan's segments fly on, in plan order, each once."""
    return tuple(dict.fromkeys(seg.altitude_source for seg in plan))


def planned_landing_point(plan, initial_enu_m) -> np.ndarray | None:
    """(east, north) the plan ends over, m, where it fixes one: the initial position, moved by each hover with a
    position, translation target and approach (its ``touchdown_enu_m``, where the glide path meets the ground;
    the flare floats past it); a hover without one and a vertical descent keep the point they start over, and a
    segment that flies a course (cruise, climb, glide, pitch or bank step) leaves none (None)."""
    point = None if initial_enu_m is None else np.asarray(initial_enu_m, float)[:2]
    for seg in plan:
        if isinstance(seg, Hover):
            if seg.position_enu_m is not None:
                point = np.asarray(seg.position_enu_m, float)[:2]
        elif isinstance(seg, Translate):
            point = np.asarray(seg.target_enu_m, float)[:2]
        elif isinstance(seg, Approach):
            point = np.asarray(seg.touchdown_enu_m, float)[:2]
        elif not isinstance(seg, VerticalDescent):
            point = None
    return point


class EstimateBus:
    """The altitude sources other than the truth as one flight's control reads them (autopilot.HeightReading).

    Radar sources: each frame handed over is one word per source, the CG's height above the ground (the
    antenna's AGL plus the antenna's depth below the CG, turned by the attitude estimate) and the vertical speed,
    readable from ``frame time + latency_s``. An invalid estimate (NaN, or its flag False) leaves the last good
    height held; ``coast_s`` after the last good word became readable (or before the first) the reading is
    ``safe``. The vertical speed is the latest word's only (NaN while that word is invalid): a rate held across a
    gap is not a measurement (flown, it wound up a quad's vertical-speed loop and bounced it 0.9 m back up when
    the single antenna went blind 0.36 m above the ground). The barometer: a reading at every FDM step (its own
    rate and noise), never invalid. Either way the scene altitude is ``site_ground_m`` plus the height."""

    def __init__(self, sources, latency_s: float, coast_s: float, antenna_offset_body_m, site_ground_m: float,
                 barometer: Barometer | None = None):
        self.latency_s, self.coast_s = float(latency_s), float(coast_s)
        self.offset_body_m = np.asarray(antenna_offset_body_m, float)
        self.site_ground_m = float(site_ground_m)
        self.barometer = barometer
        self._radar = {src: RADAR_SOURCES[src] for src in sources if src in RADAR_SOURCES}
        self._pending = {src: deque() for src in self._radar}
        self._held = {src: (math.nan, math.nan, -math.inf) for src in self._radar}  # height, vz, time readable

    @property
    def reads_radar(self) -> bool:
        return bool(self._radar)

    def hand_over(self, frame_time_s: float, row: dict, attitude_estimate_rad) -> None:
        """A processed frame's telemetry row, measured at ``frame_time_s`` with the attitude estimate (roll, pitch,
        yaw): one word per radar source, readable from ``frame_time_s + latency_s``."""
        depth = -float((body_to_scene(*attitude_estimate_rad) @ self.offset_body_m)[2])  # antenna below the CG
        t = float(frame_time_s) + self.latency_s
        for src, (agl_col, agl_flag, vz_col, vz_flag) in self._radar.items():
            agl, vz = float(row[agl_col]), float(row[vz_col])
            good = math.isfinite(agl) and bool(row[agl_flag])
            self._pending[src].append((t, agl + depth if good else math.nan, vz if row[vz_flag] else math.nan))

    def read(self, seg, s) -> HeightReading:
        """The reading of segment ``seg``'s altitude source at state ``s``."""
        src = seg.altitude_source
        if src == "baro":
            h = self.barometer.height_m(float(s.time_s), float(s.pressure_pa), seg.baro_bias_m)
            return HeightReading(h, self.site_ground_m + h, math.nan, not math.isfinite(h))
        height, vz, t_good = self._held[src]
        pending = self._pending[src]
        while pending and pending[0][0] <= s.time_s + 1e-9:
            t, h, v = pending.popleft()
            if math.isfinite(h):
                height, t_good = h, t
            vz = v if math.isfinite(h) else math.nan  # a speed is not held: see the class docstring
        self._held[src] = (height, vz, t_good)
        return HeightReading(height, self.site_ground_m + height, vz, s.time_s - t_good > self.coast_s)


def terrain_height_fn(scene):
    """(east_m, north_m) -> the scene's height under the point, NaN where there is no surface: the FDM's ground
    (which then has none, flightsim.fdm.jsbsim_fdm.NO_GROUND_BELOW_M). A streamed scene's top changes with its
    tiles: the probe starts above the current one."""
    top = float(scene.mesh.bounds[1, 2]) + 1.0
    if scene.streams:
        def height(east_m: float, north_m: float) -> float:
            return float(scene.height_below_point(east_m, north_m, scene.top_m + 1.0))

        return height

    def height(east_m: float, north_m: float) -> float:
        return float(scene.height_below_point(east_m, north_m, top))

    return height


class Flight:
    """One flight of a scenario. Iterating yields a FlightState at every FDM step and ends with the plan's end
    ("completed" or "touchdown", the generator's return value). Once the first state is out, ``gear_body``
    ((n, 3) body frame, metres), ``gravity`` (m/s^2, NaN when kinematic) and ``initial_atmosphere``
    (temperature K, pressure Pa, density kg/m^3) are known; ``fdm`` is the JSBSim wrapper (None when kinematic).
    """

    def __init__(self, sim):
        self.sim = sim
        self.fdm = None
        self.gear_body = np.zeros((0, 3))
        self.gravity = math.nan
        self.initial_atmosphere = (math.nan,) * 3
        self.bus: EstimateBus | None = None
        self.watch: ContactWatch | None = None  # the frame loop's, once the first state is out
        self.segment = -1  # the plan segment being flown

    def states(self):
        sim = self.sim
        cfg = sim.cfg
        if cfg.aircraft.trajectory_file is not None:
            return (yield from self._kinematic())
        fdm = sim.fdm_class(cfg.aircraft.model, sim.scene_frame, terrain=terrain_height_fn(sim.scene),
                            dt_s=sim.fdm_dt_s)
        self.fdm = sim.fdm = fdm
        i = cfg.aircraft.initial
        s = fdm.initialize(InitialState(tuple(i.position_enu_m), math.radians(i.heading_deg), i.airspeed_m_s,
                                        math.radians(i.flight_path_deg), math.radians(i.bank_deg), i.trim))
        self.gear_body = np.asarray(fdm.gear_points_body(), float)
        self.gravity = fdm.gravity_m_s2()
        self.initial_atmosphere = fdm.atmosphere()
        wind = self._wind(fdm)
        self.bus = self._bus(s)
        ap = make_autopilot(fdm, reader=None if self.bus is None else self.bus.read)
        ap.reset(s)
        yield s
        multirotor = sim.spec.kind == "multirotor"
        for k, seg in enumerate(sim.plan):
            t0 = s.time_s
            self.segment = k
            ap.start_segment(s, seg)
            while not ap.segment_step(seg, s, fdm.dt_s, s.time_s - t0):
                if wind is not None:
                    wind.update(fdm, s.time_s)
                fdm.step()
                s = fdm.state()
                yield s
                if multirotor and s.wow and s.velocity_enu_m_s[2] > -0.05:
                    return "touchdown"
            if s.wow and k == len(sim.plan) - 1:
                return "touchdown"
        return "completed"

    def hand_over(self, frame_time_s: float, row: dict, attitude_estimate_rad) -> None:
        """A processed frame's estimates for the flight control (EstimateBus.hand_over); nothing when no segment
        reads the radar."""
        if self.bus is not None and self.bus.reads_radar:
            self.bus.hand_over(frame_time_s, row, attitude_estimate_rad)

    def _bus(self, s0) -> EstimateBus | None:
        """The estimates the plan's closed-loop segments read (None when every segment flies the truth); the
        landing site is the plan's planned landing point (else the initial position), on the ground there."""
        sim = self.sim
        sources = [src for src in plan_sources(sim.plan) if src != "truth"]
        if not sources:
            return None
        site = planned_landing_point(sim.plan, s0.position_enu_m)
        site = np.asarray(s0.position_enu_m, float)[:2] if site is None else site
        ground = terrain_height_fn(sim.scene)(float(site[0]), float(site[1]))
        if not math.isfinite(ground):
            raise UserError(f"{sim.scenario.source}: aircraft.plan: the landing site ({site[0]:.1f}, {site[1]:.1f}) m "
                            "has no terrain under it")
        baro = None
        if "baro" in sources:
            spec = sim.spec
            baro = Barometer(sim.cfg.simulation.planet, spec.baro_noise_m, spec.baro_rate_hz,
                             np.random.default_rng(sim.baro_seed))
            site_h = float(sim.scene_frame.enu_to_geodetic(np.array([site[0], site[1], ground]))[2])
            baro.set_site(s0.pressure_pa, s0.altitude_geodetic_m - site_h)
        latency, coast = bus_timing(sim.cfg.processing)
        return EstimateBus(sources, latency, coast, sim.setup.antenna_offset_body_m, ground, baro)

    def _kinematic(self):
        from flightsim.fdm import KinematicFlight, read_trajectory_csv

        sim = self.sim
        traj = read_trajectory_csv(sim.scenario.base_dir / sim.cfg.aircraft.trajectory_file, sim.scene_frame)
        kf = KinematicFlight(traj, sim.scene_frame, terrain_height_fn(sim.scene), sim.fdm_dt_s)
        s = kf.state()
        self.initial_atmosphere = (s.temperature_k, s.pressure_pa, s.density_kg_m3)
        yield s
        while not kf.done:
            kf.step()
            yield kf.state()
        return "completed"

    def _wind(self, fdm):
        w = self.sim.cfg.wind
        if not (any(w.steady_enu_m_s) or w.gusts or w.turbulence is not None):
            return None
        turb = None
        if w.turbulence is not None:
            turb = Turbulence(w.turbulence.severity, self.sim.turbulence_seed, w.turbulence.wind_at_20ft_m_s)
        wind = WindModel(SteadyWind(tuple(w.steady_enu_m_s)),
                         tuple(CosineGust(g.start_s, g.magnitude_m_s, tuple(g.direction_enu), g.ramp_s, g.steady_s,
                                          g.end_s) for g in w.gusts), turb)
        wind.apply_initial(fdm)
        return wind


class ContactWatch:
    """The collision world's watch over one flight: crashes at every FDM step, contact at every frame.

    The collision world is asked only when the aircraft may have used up the clearance it had at the last
    query: each step spends (|v| + r |omega|) dt of it (r the farthest airframe or gear point from the CG), so
    far from the ground this costs nothing and near it every step is checked."""

    def __init__(self, collision, box_m, gear_body: np.ndarray, fixed_wing: bool, dt_s: float,
                 sink_limit_m_s: float = 3.05):
        self.collision = collision
        self.airframe = Airframe(box_m=box_m, gear_points_m=gear_body)
        self.reach_m = max(0.5 * float(np.linalg.norm(box_m)), float(np.max(np.linalg.norm(gear_body, axis=1),
                                                                             initial=0.0)))
        self.fixed_wing = fixed_wing
        self.dt_s = dt_s
        self.sink_limit_m_s = float(sink_limit_m_s)
        self._budget_m = 0.0
        #: the first FDM step touching the scene (gear or airframe in FCL, or weight on wheels): its time, CG
        #: position and velocity (scene frame), the contact's kind and the objects touched; None before it
        self.first_contact: dict | None = None

    def crash(self, s) -> dict | None:
        """The crash at FDM state ``s`` (time, the objects hit, the vertical speed), or None."""
        if self._budget_m > 0.0:
            rot = self.reach_m * float(np.linalg.norm(s.body_rates_rad_s))
            speed = float(np.linalg.norm(s.velocity_enu_m_s)) + rot
            self._budget_m -= speed * self.dt_s
            if self._budget_m > 0.0 and not s.wow:
                return None
        af = self.airframe
        cg = np.asarray(s.position_enu_m, float)
        r_body = body_to_scene(s.roll_rad, s.pitch_rad, s.yaw_rad)
        contact = self.collision.contact(af, cg, r_body)
        clear = self.collision.clearance(af, cg, r_body)
        self._budget_m = min(clear.airframe_m, float(np.min(clear.gear_m, initial=np.inf))) - CRASH_MARGIN_M
        vz = float(s.velocity_enu_m_s[2])
        hard = self.fixed_wing and (contact.kind == "touchdown" or s.wow) and vz < -self.sink_limit_m_s
        touching = contact.kind != "none" or s.wow
        if touching or hard:
            objects = contact.objects or tuple(sorted(set(clear.gear_object) | {clear.airframe_object}))
        if touching and self.first_contact is None:
            self.first_contact = {"time_s": float(s.time_s), "position_enu_m": np.array(s.position_enu_m, float),
                                  "velocity_enu_m_s": np.array(s.velocity_enu_m_s, float),
                                  "kind": "crash" if contact.kind == "crash" or hard else "touchdown",
                                  "objects": tuple(o for o in objects if o)}
        if contact.kind != "crash" and not hard:
            return None
        return {"time_s": float(s.time_s), "object": ", ".join(o for o in objects if o) or "unknown",
                "vertical_speed_mps": vz}

    def contact(self, s, r_body: np.ndarray):
        """The collision world's contact of the airframe at state ``s`` (kind "crash", "touchdown" or none)."""
        return self.collision.contact(self.airframe, np.asarray(s.position_enu_m, float), r_body)
