"""The JSBSim wrapper: the only place that knows JSBSim's feet, slugs, pounds and local frames.

An :class:`FDM` flies one shipped aircraft (``flightsim/data/aircraft``) on Earth (JSBSim's built-in
WGS-84) or Mars (``flightsim/data/planets/mars.xml``) over a scene: a flat East-North-Up patch at a
reference point (:class:`flightsim.fdm.planet.SceneFrame`) whose terrain height is a callable
``(east_m, north_m) -> up_m``.

Curvature. JSBSim's planet is an ellipsoid; the scene is its tangent plane, which rises above the
ellipsoid by about d^2 / 2R at distance d (21 m 12 km away on Mars). After every ``run()`` (so before the
next) the wrapper writes ``position/terrain-elevation-asl-ft`` for the new position as the geodetic height
of the scene surface under the aircraft, h_terrain = h_geodetic(aircraft) - (u_aircraft - h_scene(e, n)):
that carries the drop, so JSBSim's AGL equals the scene's AGL (measured along the scene's up). Positions
and velocities come back through ECEF into the scene frame, attitudes through the rotation from the
aircraft's local NED frame to the scene's NED axes (the local vertical tilts d/R from the scene's up:
0.8 deg 50 km away on Mars).

Where JSBSim's contact model stops being right: JSBSim's ground is one level plane at the terrain
elevation under the centre of gravity, so on slopes, roof edges and walls its gear forces are wrong; which
gear point touches first there is decided by FCL contact of the gear points (:meth:`FDM.gear_points_body`)
with the scene mesh. ``gear/wow`` is reported as well.

JSBSim 1.3.3 traps handled here: on Mars ``atmosphere/a-fps`` stays at Earth's value (Mach is computed
from the Mars temperature with gamma = 1.29, R = 191.8 J/(kg K)); FGMars's pressure scale height is
10.2 km instead of NASA Glenn's 11.1 km (pressure and density 8 % low at 10 km), so the aerodynamics use
``flightsim/rho-factor`` = rho_Glenn / rho_JSBSim at the current altitude and the state reports the Glenn
atmosphere; electric engines get a throttle rate limit; ``<external_reactions>`` magnitudes are lbf.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import jsbsim
import numpy as np

from flightsim.errors import UserError
from flightsim.fdm.aircraft import AircraftSpec, aircraft_spec
from flightsim.fdm.planet import (
    ENU_TO_NED,
    PLANETS,
    SceneFrame,
    enu_to_ecef_rotation,
    mars_glenn_atmosphere,
    speed_of_sound_m_s,
)
from radar.frames import body_to_ned, euler_from_body_to_ned

# Unit conversions (exact definitions).
FT_M = 0.3048
LBF_N = 4.4482216152605
SLUG_KG = 14.59390293720636
SLUG_FT3_KG_M3 = SLUG_KG / FT_M**3
PSF_PA = LBF_N / FT_M**2
RANKINE_K = 5.0 / 9.0

TerrainFn = Callable[[float, float], float]


def _jsbsim_notices_to_stderr():
    """JSBSim's Python bindings write its C++ notices (e.g. "Failed to tie property ..." on a repeated
    run_ic) to ``sys.stdout``; send them to stderr so a command's standard output stays its own."""
    return contextlib.redirect_stdout(sys.stderr)


class DivergedError(RuntimeError):
    """The flight dynamics produced a non-finite or absurd state; the run must stop.

    The scenario runner maps it to ``end_reason = "diverged"``. ``time_s`` and ``reason`` say when and why.
    """

    def __init__(self, time_s: float, reason: str):
        super().__init__(f"flight dynamics diverged at t = {time_s:.3f} s: {reason}")
        self.time_s = time_s
        self.reason = reason


def data_root() -> Path:
    """The directory holding flightsim's JSBSim aircraft, engine, system and planet files."""
    return Path(str(resources.files("flightsim") / "data"))


#: Where the scene has no surface under the aircraft, JSBSim's ground is put this far below it, m: no contact,
#: and no height invented under it.
NO_GROUND_BELOW_M = 100e3


def flat_terrain(east_m: float, north_m: float) -> float:
    """Scene height of a flat scene: 0 m everywhere."""
    return 0.0


@dataclass(frozen=True)
class InitialState:
    """Initial conditions in the scene frame.

    Attributes
    ----------
    position_enu_m : (3,) float, metres
        Centre of gravity in the scene frame.
    heading_rad : float, radians
        Course over the scene, from north towards east.
    airspeed_m_s : float, m/s
        True airspeed (0 for a multirotor at rest).
    flight_path_rad : float, radians
        Flight-path angle above the scene's horizontal.
    bank_rad : float, radians
    trim : bool
        Trim elevator, throttle and angle of attack with JSBSim's longitudinal trim (fixed wings).
    """

    position_enu_m: tuple[float, float, float]
    heading_rad: float = 0.0
    airspeed_m_s: float = 0.0
    flight_path_rad: float = 0.0
    bank_rad: float = 0.0
    trim: bool = True


@dataclass(frozen=True)
class FlightState:
    """The aircraft's state in SI units and the scene frame.

    Attributes
    ----------
    time_s : float
    position_enu_m : (3,) float, metres (centre of gravity)
    velocity_enu_m_s : (3,) float, m/s, relative to the ground
    roll_rad, pitch_rad, yaw_rad : float
        Euler angles (z-y-x) of the body frame (x forward, y right, z down) against the scene's NED axes.
    body_rates_rad_s : (3,) float
        p, q, r.
    airspeed_m_s, mach : float
        True airspeed and Mach number (Mars: from the Mars temperature).
    alpha_rad, beta_rad : float
    height_agl_m : float
        JSBSim's height of the CG above the terrain under it (equal to the scene's by construction); NaN where
        the scene has no surface under the aircraft.
    altitude_geodetic_m : float
        Height above the planet's ellipsoid.
    terrain_elevation_m : float
        Geodetic height of the scene surface under the aircraft written to JSBSim (scene height + drop); NaN
        where there is none.
    lat_rad, lon_rad : float
        Geodetic latitude and longitude.
    density_kg_m3, pressure_pa, temperature_k : float
        The atmosphere the airframe flies in.
    qbar_pa : float
        Dynamic pressure the aerodynamics use.
    wow : bool
        Weight on wheels: some contact point touches JSBSim's ground plane.
    throttle : float
        Throttle position (0..1), or the mean rotor command of a multirotor.
    """

    time_s: float
    position_enu_m: np.ndarray
    velocity_enu_m_s: np.ndarray
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    body_rates_rad_s: np.ndarray
    airspeed_m_s: float
    mach: float
    alpha_rad: float
    beta_rad: float
    height_agl_m: float
    altitude_geodetic_m: float
    terrain_elevation_m: float
    lat_rad: float
    lon_rad: float
    density_kg_m3: float
    pressure_pa: float
    temperature_k: float
    qbar_pa: float
    wow: bool
    throttle: float

    @property
    def vertical_speed_m_s(self) -> float:
        return float(self.velocity_enu_m_s[2])


def _no_output_logs(fdm) -> None:
    """Turn off the <output> logs an aircraft file declares (the JSBSim data's ball asks for BallOut.csv):
    JSBSim opens each file at the first initial condition, in its root folder, whether or not output is
    disabled, so each is pointed at the null device as well."""
    fdm.disable_output()
    for n in range(64):
        if not fdm.set_output_filename(n, os.devnull):
            break


class FDM:
    """One JSBSim aircraft flying over a scene.

    Parameters
    ----------
    aircraft : str
        A name of :data:`flightsim.fdm.aircraft.AIRCRAFT`.
    frame : SceneFrame
        The scene's reference point and planet.
    terrain : callable (east_m, north_m) -> up_m, optional
        Scene terrain height under a point (flat at 0 m by default).
    dt_s : float
        Integration step (120 Hz by default).
    """

    def __init__(self, aircraft: str, frame: SceneFrame, terrain: TerrainFn | None = None, dt_s: float = 1.0 / 120.0):
        if not (0.0 < dt_s <= 0.05):
            raise UserError(f"dt_s: integration step must be in (0, 0.05] s, got {dt_s}")
        self.spec: AircraftSpec = aircraft_spec(aircraft)
        self.frame = frame
        self.terrain: TerrainFn = terrain or flat_terrain
        self.dt_s = float(dt_s)
        self._mars = frame.planet.name == "mars"
        root = data_root()
        aircraft_root = root
        if self.spec.data == "jsbsim":
            aircraft_root = Path(jsbsim.get_default_root_dir())
            if not (aircraft_root / "aircraft" / self.spec.name / f"{self.spec.name}.xml").is_file():
                raise UserError(f"aircraft: {self.spec.name!r} is not in the installed jsbsim package's data")
        jsbsim.FGJSBBase().debug_lvl = 0
        planet = PLANETS[frame.planet.name]
        with _jsbsim_notices_to_stderr():
            fdm = jsbsim.FGFDMExec(str(aircraft_root))
            fdm.set_debug_level(0)
            loaded = fdm.load_model(self.spec.name)
            _no_output_logs(fdm)
            planet_ok = planet.planet_file is None or fdm.load_planet(str(root / planet.planet_file), False)
        if not loaded:
            raise UserError(f"aircraft: JSBSim could not load {self.spec.name!r}")
        if not planet_ok:
            raise UserError(f"planet: JSBSim could not load {planet.planet_file!r}")
        fdm.set_dt(self.dt_s)
        self._fdm = fdm
        self._r_enu_ecef = frame.r_enu_to_ecef  # ecef = R @ enu
        self._origin = frame.origin_ecef_m
        self._throttle = 0.0
        self._throttle_cmd = 0.0
        self._initialized = False
        self._no_ground = False  # no scene surface under the aircraft (see _terrain_elevation_for)
        self._gear = _gear_points_body(aircraft_root / "aircraft" / self.spec.name / f"{self.spec.name}.xml")

    # ----------------------------------------------------------------------------------------------------
    # properties
    # ----------------------------------------------------------------------------------------------------

    def __getitem__(self, name: str) -> float:
        """Raw JSBSim property (JSBSim units)."""
        return self._fdm[name]

    def __setitem__(self, name: str, value: float) -> None:
        self._fdm[name] = value

    @property
    def exec(self) -> jsbsim.FGFDMExec:
        """The underlying ``jsbsim.FGFDMExec`` (JSBSim units)."""
        return self._fdm

    @property
    def time_s(self) -> float:
        return self._fdm.get_sim_time()

    def gear_points_body(self) -> np.ndarray:
        """Contact points of the aircraft in the body frame (x forward, y right, z down) from the CG.

        Returns
        -------
        (n, 3) float, metres
        """
        return self._gear.copy()

    # ----------------------------------------------------------------------------------------------------
    # initial conditions
    # ----------------------------------------------------------------------------------------------------

    def initialize(self, init: InitialState) -> FlightState:
        """Place the aircraft (scene frame), trim it if asked, and return its state."""
        pos = np.asarray(init.position_enu_m, float)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise UserError(f"position_enu_m: need three finite numbers, got {init.position_enu_m!r}")
        if init.airspeed_m_s < 0.0:
            raise UserError(f"airspeed_m_s: must be >= 0, got {init.airspeed_m_s}")
        f = self._fdm
        target = pos.copy()
        alpha0 = self._alpha_estimate(init, float(pos[2])) if init.trim else 0.0
        for _ in range(3):  # JSBSim's ic/h-sl-ft is radius minus sea-level radius: correct to geodetic
            lat, lon, h = self.frame.enu_to_geodetic(target)
            lat, lon, h = float(lat), float(lon), float(h)
            m = self.frame.local_ned_to_scene_ned(lat, lon)
            ch, sh = math.cos(init.heading_rad), math.sin(init.heading_rad)
            cg, sg = math.cos(init.flight_path_rad), math.sin(init.flight_path_rad)
            d_local = m.T @ np.array([ch * cg, sh * cg, -sg])
            f["ic/lat-geod-rad"] = lat
            f["ic/long-gc-rad"] = lon
            f["ic/h-sl-ft"] = h / FT_M
            f["ic/terrain-elevation-ft"] = self._terrain_elevation_for(pos, h) / FT_M
            f["ic/vt-fps"] = init.airspeed_m_s / FT_M
            f["ic/psi-true-rad"] = math.atan2(d_local[1], d_local[0])
            f["ic/gamma-rad"] = -math.asin(max(-1.0, min(1.0, d_local[2])))
            f["ic/phi-rad"] = init.bank_rad
            f["ic/alpha-rad"] = alpha0
            f["ic/beta-rad"] = 0.0
            f["ic/p-rad_sec"] = 0.0
            f["ic/q-rad_sec"] = 0.0
            f["ic/r-rad_sec"] = 0.0
            # with no airspeed JSBSim takes the attitude from the (null) velocity's direction when gamma and
            # alpha are set, so the heading becomes 0: set it again once the rest is in place
            f["ic/psi-true-rad"] = math.atan2(d_local[1], d_local[0])
            with _jsbsim_notices_to_stderr():
                ic_ok = f.run_ic()
            if not ic_ok:
                raise UserError("initial_state: JSBSim rejected the initial conditions")
            err = pos - self._enu_now()
            if float(np.max(np.abs(err))) < 1e-4:
                break
            target = target + err
        f["propulsion/set-running"] = -1
        self._update_atmosphere_factor()
        self._write_terrain()
        self._throttle = 0.0
        fixed_wing = self.spec.kind != "multirotor"
        self._throttle_cmd = self.spec.cruise_throttle if (init.trim and fixed_wing) else 0.0
        f["fcs/throttle-cmd-norm"] = 0.0
        if self.spec.control == "collective_rates":
            f["fcs/ScasEngage"] = 1.0  # the F450's rate loops
        self._initialized = True
        return self.state()

    def _alpha_estimate(self, init: InitialState, up_m: float) -> float:
        """Angle of attack for lift = weight cos(gamma) / cos(bank) from the spec's CL0 and lift slope.

        JSBSim's trim cannot be used with electric engines on 1.3.3 (its steady-state search marches the
        propeller with a 0.5 s step, which the P / omega torque makes unstable); the propeller starts
        windmilling and the throttle ramps up from 0 to ``spec.cruise_throttle``.
        """
        sp = self.spec
        if sp.kind == "multirotor" or sp.cl_alpha_per_rad <= 0.0 or init.airspeed_m_s <= 0.0:
            return 0.0
        if self._mars:
            _, _, rho = mars_glenn_atmosphere(up_m)
            g = 3.71
        else:
            rho = 1.225 * math.exp(-up_m / 8500.0)
            g = 9.81
        q = 0.5 * float(rho) * init.airspeed_m_s**2
        cl = sp.mass_kg * g * math.cos(init.flight_path_rad) / max(math.cos(init.bank_rad), 0.3) / (q * sp.wing_area_m2)
        return min(0.2, max(-0.1, (cl - sp.cl0) / sp.cl_alpha_per_rad))

    # ----------------------------------------------------------------------------------------------------
    # controls
    # ----------------------------------------------------------------------------------------------------

    def set_surfaces(self, elevator: float, aileron: float, rudder: float) -> None:
        """Normalized surface commands in [-1, 1] (added to JSBSim's pitch trim)."""
        f = self._fdm
        f["fcs/elevator-cmd-norm"] = min(1.0, max(-1.0, elevator))
        f["fcs/aileron-cmd-norm"] = min(1.0, max(-1.0, aileron))
        f["fcs/rudder-cmd-norm"] = min(1.0, max(-1.0, rudder))

    def set_throttle(self, throttle: float) -> None:
        """Throttle command in [0, 1]; the wrapper rate-limits it (``spec.throttle_rate_per_s``)."""
        self._throttle_cmd = min(1.0, max(0.0, throttle))

    @property
    def pitch_trim(self) -> float:
        return float(self._fdm["fcs/pitch-trim-cmd-norm"])

    @property
    def throttle(self) -> float:
        """Throttle position now (after the rate limit), 0..1."""
        return self._throttle

    @property
    def throttle_command(self) -> float:
        """Throttle the rate limit is moving towards, 0..1."""
        return self._throttle_cmd

    def set_rotor_commands(self, commands) -> None:
        """Multirotor with ``control = "rotors"``: thrust command of each rotor, (rotor_count,) in [0, 1]."""
        f = self._fdm
        for i, c in enumerate(commands):
            f[f"fcs/rotor-{i + 1}-cmd-norm"] = min(1.0, max(0.0, float(c)))

    def set_collective_rates(self, throttle: float, rates_rad_s) -> None:
        """Multirotor with ``control = "collective_rates"``: collective throttle in [0, 1] and body-rate
        commands (3,) rad/s, p, q, r, sent as normalized stick commands to the aircraft's rate loops."""
        f = self._fdm
        k = 1.0 / self.spec.rate_per_cmd_rad_s
        f["fcs/throttle-cmd-norm"] = min(1.0, max(0.0, throttle))
        f["fcs/aileron-cmd-norm"] = min(1.0, max(-1.0, rates_rad_s[0] * k))
        f["fcs/elevator-cmd-norm"] = min(1.0, max(-1.0, rates_rad_s[1] * k))
        f["fcs/rudder-cmd-norm"] = min(1.0, max(-1.0, rates_rad_s[2] * k))

    # ----------------------------------------------------------------------------------------------------
    # stepping
    # ----------------------------------------------------------------------------------------------------

    def step(self, n: int = 1) -> None:
        """Advance ``n`` integration steps: density factor, ``run()``, terrain under the new position, checks.

        Raises
        ------
        DivergedError
            On a non-finite state, body rates beyond ``spec.max_body_rate_rad_s`` or speeds beyond 1 km/s.
        """
        if not self._initialized:
            raise UserError("initial_state: call FDM.initialize before stepping")
        f = self._fdm
        max_rate = self.spec.max_body_rate_rad_s
        dthr = self.spec.throttle_rate_per_s * self.dt_s
        for _ in range(n):
            if self._throttle != self._throttle_cmd:
                self._throttle += min(dthr, max(-dthr, self._throttle_cmd - self._throttle))
                f["fcs/throttle-cmd-norm"] = self._throttle
            if self._mars:
                self._update_atmosphere_factor()
            f.run()
            self._write_terrain()  # for the new position: the read-out's AGL and the next step's contacts
            vt = f["velocities/vt-fps"]
            p, q, r = f["velocities/p-rad_sec"], f["velocities/q-rad_sec"], f["velocities/r-rad_sec"]
            if not (math.isfinite(vt) and math.isfinite(p) and math.isfinite(q) and math.isfinite(r)):
                raise DivergedError(self.time_s, "non-finite airspeed or body rates")
            if max(abs(p), abs(q), abs(r)) > max_rate:
                raise DivergedError(self.time_s, f"body rate beyond {max_rate} rad/s")
            if vt * FT_M > 1000.0:
                raise DivergedError(self.time_s, "airspeed beyond 1 km/s")

    def run(self, seconds: float) -> None:
        """Step for ``seconds`` of simulated time (rounded to whole steps)."""
        self.step(max(0, int(round(seconds / self.dt_s))))

    # ----------------------------------------------------------------------------------------------------
    # read-out
    # ----------------------------------------------------------------------------------------------------

    def _ecef_now(self) -> np.ndarray:
        f = self._fdm
        return np.array([f["position/ecef-x-ft"], f["position/ecef-y-ft"], f["position/ecef-z-ft"]]) * FT_M

    def _enu_now(self) -> np.ndarray:
        return (self._ecef_now() - self._origin) @ self._r_enu_ecef

    def _terrain_elevation_for(self, enu: np.ndarray, h_geod: float) -> float:
        """Geodetic height of the scene surface under a point: h_geod - (u - h_scene(e, n)). Where the scene has
        no surface under the point (the terrain callable gives NaN) JSBSim's ground goes NO_GROUND_BELOW_M below
        the point, out of reach of the gear, and the state reports no height above the ground (NaN)."""
        up = float(self.terrain(float(enu[0]), float(enu[1])))
        self._no_ground = not math.isfinite(up)
        if self._no_ground:
            return h_geod - NO_GROUND_BELOW_M
        return h_geod - (float(enu[2]) - up)

    def _write_terrain(self) -> None:
        f = self._fdm
        enu = self._enu_now()
        h = f["position/geod-alt-ft"] * FT_M
        f["position/terrain-elevation-asl-ft"] = self._terrain_elevation_for(enu, h) / FT_M

    def _update_atmosphere_factor(self) -> None:
        if not self._mars:
            return
        f = self._fdm
        h = f["position/h-sl-ft"] * FT_M
        rho_j = f["atmosphere/rho-slugs_ft3"] * SLUG_FT3_KG_M3
        _, _, rho_g = mars_glenn_atmosphere(h)
        f["flightsim/rho-factor"] = float(rho_g) / rho_j if rho_j > 0.0 else 1.0

    def atmosphere(self) -> tuple[float, float, float]:
        """(temperature_k, pressure_pa, density_kg_m3) the airframe flies in now.

        Mars: the NASA Glenn model at JSBSim's altitude above sea level (what the aerodynamics use through
        ``flightsim/rho-factor``). Earth: JSBSim's standard atmosphere.
        """
        f = self._fdm
        if self._mars:
            t, p, rho = mars_glenn_atmosphere(f["position/h-sl-ft"] * FT_M)
            return float(t), float(p), float(rho)
        return (
            f["atmosphere/T-R"] * RANKINE_K,
            f["atmosphere/P-psf"] * PSF_PA,
            f["atmosphere/rho-slugs_ft3"] * SLUG_FT3_KG_M3,
        )

    def jsbsim_atmosphere(self) -> tuple[float, float, float]:
        """JSBSim's own (temperature_k, pressure_pa, density_kg_m3), unmodified."""
        f = self._fdm
        return (
            f["atmosphere/T-R"] * RANKINE_K,
            f["atmosphere/P-psf"] * PSF_PA,
            f["atmosphere/rho-slugs_ft3"] * SLUG_FT3_KG_M3,
        )

    def gravity_m_s2(self) -> float:
        """JSBSim's gravitation magnitude at the aircraft (no centrifugal term), m/s^2."""
        return self._fdm["accelerations/gravity-ft_sec2"] * FT_M

    def state(self) -> FlightState:
        """The state now, in SI units and the scene frame."""
        f = self._fdm
        r_t = self._r_enu_ecef
        ecef = self._ecef_now()
        enu = (ecef - self._origin) @ r_t
        vel = np.array([f["velocities/ecef-x-fps"], f["velocities/ecef-y-fps"], f["velocities/ecef-z-fps"]])
        vel_enu = (vel * FT_M) @ r_t
        lat, lon = f["position/lat-geod-rad"], f["position/long-gc-rad"]
        r_local = enu_to_ecef_rotation(lat, lon) @ ENU_TO_NED
        r_b_local = body_to_ned(f["attitude/phi-rad"], f["attitude/theta-rad"], f["attitude/psi-rad"])
        roll, pitch, yaw = euler_from_body_to_ned(ENU_TO_NED @ r_t.T @ r_local @ r_b_local)
        t_k, p_pa, rho = self.atmosphere()
        vt = f["velocities/vt-fps"] * FT_M
        if self._mars:
            mach = vt / float(speed_of_sound_m_s(self.frame.planet, t_k))
        else:
            mach = f["velocities/mach"]
        if self.spec.kind == "multirotor" and self.spec.control == "rotors":
            thr = float(np.mean([f[f"fcs/rotor-{i + 1}-cmd-norm"] for i in range(self.spec.rotor_count)]))
        elif self.spec.kind == "multirotor":
            thr = float(np.mean([f[f"fcs/throttle-pos-norm[{i}]"] for i in range(self.spec.rotor_count)]))
        else:
            thr = self._throttle
        return FlightState(
            time_s=f.get_sim_time(),
            position_enu_m=enu,
            velocity_enu_m_s=vel_enu,
            roll_rad=roll,
            pitch_rad=pitch,
            yaw_rad=yaw,
            body_rates_rad_s=np.array(
                [f["velocities/p-rad_sec"], f["velocities/q-rad_sec"], f["velocities/r-rad_sec"]]
            ),
            airspeed_m_s=vt,
            mach=mach,
            alpha_rad=f["aero/alpha-rad"],
            beta_rad=f["aero/beta-rad"],
            height_agl_m=math.nan if self._no_ground else f["position/h-agl-ft"] * FT_M,
            altitude_geodetic_m=f["position/geod-alt-ft"] * FT_M,
            terrain_elevation_m=math.nan if self._no_ground else f["position/terrain-elevation-asl-ft"] * FT_M,
            lat_rad=lat,
            lon_rad=lon,
            density_kg_m3=rho,
            pressure_pa=p_pa,
            temperature_k=t_k,
            qbar_pa=0.5 * rho * vt * vt,
            wow=bool(f["gear/wow"]),
            throttle=thr,
        )

    def from_start_neu_m(self) -> np.ndarray:
        """JSBSim's own ``position/from-start-neu-{n,e,u}-ft`` in metres, (3,) north, east, up."""
        f = self._fdm
        return np.array(
            [f["position/from-start-neu-n-ft"], f["position/from-start-neu-e-ft"], f["position/from-start-neu-u-ft"]]
        ) * FT_M


def _section(root: ET.Element, tag: str, directory: Path) -> ET.Element | None:
    """A section of an aircraft file, following a ``file=`` reference to a separate file."""
    el = root.find(tag)
    if el is not None and el.get("file"):
        name = el.get("file")
        path = directory / (name if name.endswith(".xml") else name + ".xml")
        return ET.parse(path).getroot()
    return el


def _gear_points_body(path: Path) -> np.ndarray:
    """Contact points of an aircraft file in the body frame (x fwd, y right, z down) from the CG, (n, 3) m."""
    root = ET.parse(path).getroot()
    mass = _section(root, "mass_balance", path.parent)
    gear = _section(root, "ground_reactions", path.parent)
    scale = {"M": 1.0, "IN": 0.0254, "FT": FT_M}

    def xyz(el) -> np.ndarray:
        s = scale[el.get("unit", "IN").upper()]
        return np.array([float(el.find(k).text) for k in ("x", "y", "z")]) * s

    if mass is None or gear is None:
        return np.zeros((0, 3))
    c = xyz(mass.find("location[@name='CG']"))
    pts = [xyz(loc) - c for loc in gear.findall("contact/location")]
    if not pts:
        return np.zeros((0, 3))
    s = np.array(pts)
    return np.column_stack([-s[:, 0], s[:, 1], -s[:, 2]])
