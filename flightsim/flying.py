"""Flight and contact: the aircraft's states at every FDM step (JSBSim flying the plan through the autopilot,
with wind, or a recorded trajectory flown back kinematically), and the collision world's verdict on them.

A crash is the airframe touching the scene (FCL), or, for a fixed wing or a glider, ground contact (the gear
in the collision world, or JSBSim's weight on wheels) while sinking faster than a landing gear takes.
"""

from __future__ import annotations

import math

import numpy as np

from flightsim.fdm import InitialState, WindModel
from flightsim.fdm.autopilot import make_autopilot
from flightsim.fdm.wind import CosineGust, SteadyWind, Turbulence
from radar.frames import body_to_scene
from terrain.collision import Airframe

#: Distance (m) kept between the aircraft and the scene before the collision world is asked again.
CRASH_MARGIN_M = 0.5
#: A fixed wing touching the ground sinking faster than this (m/s) crashes: the design limit descent
#: velocity of landing gear, 10 ft/s (FAR 23.473 / 25.473).
MAX_SINK_M_S = 3.05


def terrain_height_fn(scene):
    """(east_m, north_m) -> the scene's height under the point (0 where there is no surface): the FDM's ground."""
    top = float(scene.mesh.bounds[1, 2]) + 1.0

    def height(east_m: float, north_m: float) -> float:
        h = scene.height_below_point(east_m, north_m, top)
        return h if math.isfinite(h) else 0.0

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
        ap = make_autopilot(fdm)
        ap.reset(s)
        yield s
        multirotor = sim.spec.kind == "multirotor"
        for k, seg in enumerate(sim.plan):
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
            if s.wow and k == len(sim.plan) - 1:
                return "touchdown"
        return "completed"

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

    def __init__(self, collision, box_m, gear_body: np.ndarray, fixed_wing: bool, dt_s: float):
        self.collision = collision
        self.airframe = Airframe(box_m=box_m, gear_points_m=gear_body)
        self.reach_m = max(0.5 * float(np.linalg.norm(box_m)), float(np.max(np.linalg.norm(gear_body, axis=1),
                                                                             initial=0.0)))
        self.fixed_wing = fixed_wing
        self.dt_s = dt_s
        self._budget_m = 0.0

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
        hard = self.fixed_wing and (contact.kind == "touchdown" or s.wow) and vz < -MAX_SINK_M_S
        if contact.kind != "crash" and not hard:
            return None
        objects = contact.objects or tuple(sorted(set(clear.gear_object) | {clear.airframe_object}))
        return {"time_s": float(s.time_s), "object": ", ".join(o for o in objects if o) or "unknown",
                "vertical_speed_mps": vz}

    def contact(self, s, r_body: np.ndarray):
        """The collision world's contact of the airframe at state ``s`` (kind "crash", "touchdown" or none)."""
        return self.collision.contact(self.airframe, np.asarray(s.position_enu_m, float), r_body)
