"""Autopilots and flight plans.

A plan is a list of segments (plain frozen dataclasses; the scenario schema maps TOML tables onto them).
Fixed wings: :class:`Cruise` (altitude, airspeed and heading hold), :class:`Climb` (vertical rate),
:class:`Glide` (airspeed held with pitch, engine idle: the glider's mode),
:class:`PitchStep` and :class:`BankStep` (commanded attitude for Doppler studies), :class:`Approach`
(glide slope and flare). Multirotors: :class:`Hover`, :class:`Translate`, :class:`VerticalDescent`.

The control laws are classical cascades, written out where they run:
- pitch: elevator = -s (Kp (theta_c - theta) + Ki integral - Kq q), s = qbar_ref / qbar (gain schedule);
- vertical speed: theta_c = asin(w_c / V) + Kvs (w_c - w) + Kvi integral(w_c - w), the integral starting
  at the current angle of attack (it becomes the trim angle of attack);
- altitude: w_c = clip(Kh (h_c - h), +/- w_max);
- airspeed: throttle = throttle_0 + Kv (V_c - V) + Ki integral (the wrapper rate-limits the throttle);
  gliding, pitch holds it: theta_c = bias - 0.03 (V_c - V) + 0.15 dV/dt (phugoid damping, dV/dt low-passed
  at 0.5 s), the bias integrating -0.004 (V_c - V);
- heading: phi_c = clip(Kpsi wrap(psi_c - psi), +/- phi_max);
  aileron = s (Kp (phi_c - phi + 0.6 integral) - Kp' p), the integral paused while |phi_c - phi| > 0.2;
  rudder = s (Kr r_hp - 2 beta) (washed-out yaw rate damper and sideslip coordination);
- multirotor: desired acceleration from position/velocity loops, tilt = atan(a_h / g), thrust =
  m (g + a_z) / (cos(roll) cos(pitch)), attitude by a PD law on the angular acceleration, I * alpha
  mixed into the four rotor thrusts of an X layout.
Altitude sources. Each segment names the ``altitude_source`` its vertical channel flies on
(:data:`ALTITUDE_SOURCES`). ``"truth"`` (the default) is the state: the scene altitude of the CG, from
``altitude_source(state)`` (:func:`truth_altitude` unless :func:`flightsim.fdm.fly` is given another), its
height above the terrain and the inertial vertical speed. Any other source is read through the autopilot's
``reader(segment, state) -> HeightReading`` (flightsim.flying.EstimateBus: the radar's estimates at its frame
rate, or the barometer, flightsim.fdm.baro): the CG's height above the ground, and the scene altitude made of it
(the landing site's ground height plus that height). Every altitude, height and flare law reads it; the
vertical-speed loops keep the inertial vertical speed (the state's), as do the horizontal channels their
navigation. (A radar's vertical speed is on the bus too, but flying the inner loop on it fails: over the urban
street the single antenna's Doppler reads -2.2 m/s while the quad hovers at 96 m, which stalled a 2.5 m/s
descent there for 16 s, and the tracked array's lag and innovation gate made the descent oscillate at +/-11
m/s.) With ``safe`` set (no good estimate for the coast time) the vertical channel holds its vertical speed at
zero (level flight, a hover), unless the wheels were last seen below :data:`COMMIT_HEIGHT_M` in a flare: that
landing is committed and flies the held height to contact.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from flightsim.errors import UserError
from flightsim.fdm.jsbsim_fdm import FDM, FlightState


def truth_altitude(state: FlightState) -> float:
    """Scene altitude of the CG (ENU up), metres: the default altitude source."""
    return float(state.position_enu_m[2])


def truth_agl(state: FlightState) -> float:
    """Height of the CG above the terrain under it, metres."""
    return state.height_agl_m


AltitudeSource = Callable[[FlightState], float]

ALTITUDE_SOURCES = ("truth", "single", "single_track", "array_track", "baro")
"""What a segment's vertical channel may fly on: the truth, the single antenna (slant corrected), the tracked
single antenna or array, or the barometer."""

COMMIT_HEIGHT_M = 1.0
"""Below this height of the wheels (skids) in a flare, a lost estimate does not make the flight control give
up the landing: the altimeters' minimum range and installation delay blind them near contact, and a climb
away from there would not be safer. m."""


@dataclass(frozen=True)
class HeightReading:
    """What a segment reads from an altitude source other than the truth, at one FDM step.

    Attributes
    ----------
    height_m : float
        The CG's height above the ground (the radar: the ground below; the barometer: the landing site), m;
        the last good value while the estimate is invalid, NaN before the first.
    altitude_m : float
        The scene altitude it stands for: the landing site's ground height plus ``height_m``, m.
    vz_m_s : float
        The source's vertical speed, up positive, m/s (the latest word's: NaN while it is invalid, and for the
        barometer); the control laws do not fly it (the module docstring).
    safe : bool
        No good estimate for the coast time (or none yet): fly the safe behaviour.
    """

    height_m: float
    altitude_m: float
    vz_m_s: float = math.nan
    safe: bool = False


HeightReader = Callable[[object, FlightState], HeightReading]


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


# ---------------------------------------------------------------------------------------------------------
# Segments
# ---------------------------------------------------------------------------------------------------------


SEGMENT_TIMEOUT_S = 600.0
"""How long a segment that ends on an event (an altitude, a touchdown, a target reached) lasts at the most
unless it says otherwise, s."""


@dataclass(frozen=True, kw_only=True)
class _Vertical:
    """What every segment says about its vertical channel's altitude source (keywords, after its own fields)."""

    altitude_source: str = "truth"  # one of ALTITUDE_SOURCES
    baro_bias_m: float = 0.0  # altitude_source "baro": its reference setting's error, reads this much high

    def __post_init__(self):
        if self.altitude_source not in ALTITUDE_SOURCES:
            raise UserError(f"plan.altitude_source: one of {', '.join(ALTITUDE_SOURCES)}, got {self.altitude_source!r}")


@dataclass(frozen=True)
class Cruise(_Vertical):
    """Hold an altitude, an airspeed and a heading for ``duration_s``."""

    duration_s: float
    altitude_m: float  # from the altitude source
    airspeed_m_s: float
    heading_rad: float | None = None  # from north towards east; None: the heading the segment starts with


@dataclass(frozen=True)
class Climb(_Vertical):
    """Climb (or descend) at ``vertical_speed_m_s`` until ``altitude_m`` or for ``duration_s``."""

    vertical_speed_m_s: float  # up positive; with an altitude, the largest rate towards it
    airspeed_m_s: float
    altitude_m: float | None = None  # ends within 1 m of it (from the altitude source); None: at duration_s
    duration_s: float = SEGMENT_TIMEOUT_S
    heading_rad: float | None = None  # from north towards east; None: the heading the segment starts with


@dataclass(frozen=True)
class Glide(_Vertical):
    """Unpowered glide for ``duration_s``: the throttle idles and pitch holds the airspeed (no altitude is read)."""

    duration_s: float
    airspeed_m_s: float  # held with pitch
    heading_rad: float | None = None  # from north towards east; None: the heading the segment starts with


@dataclass(frozen=True)
class PitchStep(_Vertical):
    """Hold a pitch, wings level, for ``duration_s``; the throttle holds the airspeed (no altitude is read)."""

    duration_s: float
    pitch_rad: float  # nose up positive
    airspeed_m_s: float


@dataclass(frozen=True)
class BankStep(_Vertical):
    """Hold a bank for ``duration_s`` while holding an altitude and an airspeed."""

    duration_s: float
    bank_rad: float  # right wing down positive
    altitude_m: float  # from the altitude source
    airspeed_m_s: float


@dataclass(frozen=True)
class Approach(_Vertical):
    """Fly a glide slope to a touchdown point and flare.

    The path passes through ``touchdown_enu_m`` (on the ground) descending at ``slope_rad`` along
    ``heading_rad``; below ``flare_height_m`` (wheels above the ground) the sink rate command becomes
    -min(V sin(slope), h / ``flare_tau_s``) - 0.1 m/s (exponential flare) and the throttle idles.
    Ends at weight on wheels or after ``duration_s``.
    """

    touchdown_enu_m: tuple[float, float, float]  # scene frame
    heading_rad: float  # the approach course, from north towards east
    slope_rad: float  # below the horizontal
    airspeed_m_s: float
    flare_height_m: float = 3.0
    flare_tau_s: float = 1.5
    duration_s: float = SEGMENT_TIMEOUT_S


@dataclass(frozen=True)
class Hover(_Vertical):
    """Multirotor: hold a point and a yaw for ``duration_s``."""

    duration_s: float
    position_enu_m: tuple[float, float, float] | None = None  # None: where the segment starts
    yaw_rad: float = 0.0  # from north towards east


@dataclass(frozen=True)
class Translate(_Vertical):
    """Multirotor: fly to ``target_enu_m`` at up to ``speed_m_s``; ends within ``tolerance_m``."""

    target_enu_m: tuple[float, float, float]  # scene frame
    speed_m_s: float  # the fastest; slower near the target
    tolerance_m: float = 0.5
    duration_s: float = SEGMENT_TIMEOUT_S
    yaw_rad: float = 0.0  # from north towards east


@dataclass(frozen=True)
class VerticalDescent(_Vertical):
    """Multirotor: descend over the point where the segment starts, until touchdown.

    At ``rate_m_s`` to contact; with ``flare_height_m``, below it (the skids' height above the ground) the sink
    rate command becomes min(``rate_m_s``, ``touchdown_rate_m_s`` + h / ``flare_tau_s``) (exponential flare).
    """

    rate_m_s: float  # downwards, > 0
    duration_s: float = SEGMENT_TIMEOUT_S
    yaw_rad: float = 0.0  # from north towards east
    flare_height_m: float | None = None  # skids' height below which the flare starts; None: no flare
    flare_tau_s: float = 1.0
    touchdown_rate_m_s: float = 0.3


Segment = Cruise | Climb | Glide | PitchStep | BankStep | Approach | Hover | Translate | VerticalDescent
FIXED_WING_SEGMENTS = (Cruise, Climb, Glide, PitchStep, BankStep, Approach)
MULTIROTOR_SEGMENTS = (Hover, Translate, VerticalDescent)


class _VerticalChannel:
    """What both autopilots do with a segment's altitude source: the truth from the state, any other from the
    reader."""

    reader: HeightReader | None = None
    _gear_h = 0.0  # the wheels' (skids') depth below the CG, m

    def _vertical(self, seg, s: FlightState, truth_altitude_m: float) -> tuple[float, float, bool]:
        """(scene altitude, the CG's height above the ground, safe) of segment ``seg`` at state ``s``."""
        if seg.altitude_source == "truth":  # no ground under the aircraft (NaN): the safe behaviour
            return truth_altitude_m, s.height_agl_m, not math.isfinite(s.height_agl_m)
        if self.reader is None:
            raise UserError(f"plan: altitude_source {seg.altitude_source!r} needs the estimates of a run "
                            "(flightsim.runner.Simulation); fly() flies the truth")
        r = self.reader(seg, s)
        return r.altitude_m, r.height_m, r.safe

    def _committed(self, height_m: float) -> bool:
        """A flare whose wheels were last seen this low flies its held height to contact (COMMIT_HEIGHT_M)."""
        return height_m - self._gear_h < COMMIT_HEIGHT_M


# ---------------------------------------------------------------------------------------------------------
# Fixed wing
# ---------------------------------------------------------------------------------------------------------


class FixedWingAutopilot(_VerticalChannel):
    """Altitude, vertical-speed, airspeed, heading, attitude and glide-slope control of a fixed wing."""

    def __init__(self, fdm: FDM, altitude_source: AltitudeSource = truth_altitude, reader: HeightReader | None = None):
        if fdm.spec.fixed_wing_gains is None:
            raise UserError(f"aircraft: {fdm.spec.name!r} is not a fixed wing")
        self.fdm = fdm
        self.g = fdm.spec.fixed_wing_gains
        self.altitude_source = altitude_source
        self.reader = reader
        gear = fdm.gear_points_body()
        self._gear_h = float(gear[:, 2].max()) if len(gear) else 0.0
        self.reset(fdm.state())

    def reset(self, s: FlightState) -> None:
        self._i_pitch = 0.0
        self._i_roll = 0.0
        self._v_prev: float | None = None
        self._vdot_lp = 0.0
        self._i_speed = 0.0
        v = max(s.airspeed_m_s, 1.0)
        self._pitch_bias = s.pitch_rad - math.asin(_clip(s.vertical_speed_m_s / v, -0.5, 0.5))
        self._r_lp = s.body_rates_rad_s[2]
        self._thr0 = self.fdm.throttle_command
        self._heading_hold = s.yaw_rad

    def start_segment(self, s: FlightState, seg: Segment | None = None) -> None:
        """A new segment starts: a heading left open is held from here."""
        self._heading_hold = s.yaw_rad

    def _schedule(self, s: FlightState) -> float:
        return self.g.qbar_ref_pa / max(s.qbar_pa, 0.25 * self.g.qbar_ref_pa)

    def control(self, s: FlightState, dt: float, *, pitch_c: float | None = None, vs_c: float | None = None,
                airspeed_c: float | None = None, throttle_c: float | None = None, bank_c: float | None = None,
                heading_c: float | None = None) -> None:
        """One control step: give a pitch or a vertical speed, an airspeed or a throttle, a bank or a
        heading (radians, m/s). Writes the surfaces and throttle to the FDM."""
        g = self.g
        sched = self._schedule(s)
        v = max(s.airspeed_m_s, 1.0)
        self._r_lp += (dt / 2.0) * (s.body_rates_rad_s[2] - self._r_lp)
        # longitudinal
        if pitch_c is None:
            vs_c = 0.0 if vs_c is None else vs_c
            err_vs = vs_c - s.vertical_speed_m_s
            pitch_c = self._pitch_bias + math.asin(_clip(vs_c / v, -0.5, 0.5)) + g.vs_kp * err_vs
            if g.pitch_min_rad < pitch_c < g.pitch_max_rad:
                self._pitch_bias += g.vs_ki * err_vs * dt
            pitch_c = _clip(pitch_c, g.pitch_min_rad, g.pitch_max_rad)
        err_p = pitch_c - s.pitch_rad
        elev = -sched * (g.pitch_kp * err_p + g.pitch_ki * self._i_pitch - g.pitch_kq * s.body_rates_rad_s[1])
        if abs(elev) < 1.0:
            self._i_pitch += err_p * dt
        # lateral
        if bank_c is None:
            hc = self._heading_hold if heading_c is None else heading_c
            bank_c = _clip(g.heading_kp * _wrap(hc - s.yaw_rad), -g.bank_max_rad, g.bank_max_rad)
        err_r = bank_c - s.roll_rad
        ail = sched * (g.roll_kp * (err_r + 0.6 * self._i_roll) - g.roll_kpr * s.body_rates_rad_s[0])
        # the integral carries the aileron trim against the propeller torque; it pauses during large
        # roll-ins so that it does not wind up
        if abs(ail) < 1.0 and abs(err_r) < 0.2:
            self._i_roll += err_r * dt
        # yaw damper on the washed-out yaw rate, and turn coordination: nose into the relative wind
        rud = sched * (g.yaw_damper * (s.body_rates_rad_s[2] - self._r_lp) - 2.0 * s.beta_rad)
        self.fdm.set_surfaces(elev, ail, rud)
        # speed
        if self.fdm.spec.kind == "glider":
            return
        if throttle_c is None:
            err_v = (airspeed_c if airspeed_c is not None else v) - s.airspeed_m_s
            thr = self._thr0 + g.speed_kp * err_v + g.speed_ki * self._i_speed
            if 0.0 < thr < 1.0:
                self._i_speed += err_v * dt
            throttle_c = thr
        self.fdm.set_throttle(throttle_c)

    def _vs_towards(self, altitude_m: float, h: float, vs_max: float) -> float:
        """The vertical speed command from altitude ``h`` towards ``altitude_m``, at most ``vs_max`` either way."""
        return _clip(self.g.alt_to_vs * (altitude_m - h), -vs_max, vs_max)

    def segment_step(self, seg: Segment, s: FlightState, dt: float, t_seg: float) -> bool:
        """Fly one step of a segment; True when the segment is over."""
        g = self.g
        if isinstance(seg, Cruise | Climb | BankStep):
            h, _, safe = self._vertical(seg, s, self.altitude_source(s))
        if isinstance(seg, Cruise):
            vs_c = 0.0 if safe else self._vs_towards(seg.altitude_m, h, g.vs_max_m_s)
            self.control(s, dt, vs_c=vs_c, airspeed_c=seg.airspeed_m_s, heading_c=seg.heading_rad)
            return t_seg >= seg.duration_s
        if isinstance(seg, Climb):
            vs_c = seg.vertical_speed_m_s
            done = False
            if seg.altitude_m is not None:
                vs_c = self._vs_towards(seg.altitude_m, h, abs(vs_c))
                done = abs(seg.altitude_m - h) < 1.0 and not safe
            self.control(s, dt, vs_c=0.0 if safe else vs_c, airspeed_c=seg.airspeed_m_s, heading_c=seg.heading_rad)
            return done or t_seg >= seg.duration_s
        if isinstance(seg, Glide):
            # airspeed by pitch: nose up when too fast; the bias integrates to the trim pitch
            err_v = seg.airspeed_m_s - s.airspeed_m_s
            if self._v_prev is not None:
                self._vdot_lp += (dt / 0.5) * ((s.airspeed_m_s - self._v_prev) / dt - self._vdot_lp)
            self._v_prev = s.airspeed_m_s
            pitch_c = self._pitch_bias - 0.03 * err_v + 0.15 * self._vdot_lp
            self._pitch_bias -= 0.004 * err_v * dt
            pitch_c = _clip(pitch_c, g.pitch_min_rad, g.pitch_max_rad)
            self.control(s, dt, pitch_c=pitch_c, throttle_c=0.0, heading_c=seg.heading_rad)
            return t_seg >= seg.duration_s
        if isinstance(seg, PitchStep):
            self.control(s, dt, pitch_c=seg.pitch_rad, airspeed_c=seg.airspeed_m_s, bank_c=0.0)
            return t_seg >= seg.duration_s
        if isinstance(seg, BankStep):
            vs_c = 0.0 if safe else self._vs_towards(seg.altitude_m, h, g.vs_max_m_s)
            self.control(s, dt, vs_c=vs_c, airspeed_c=seg.airspeed_m_s, bank_c=seg.bank_rad)
            return t_seg >= seg.duration_s
        if isinstance(seg, Approach):
            return self._approach_step(seg, s, dt, t_seg)
        raise UserError(f"plan: segment {type(seg).__name__} is not for a fixed wing")

    def _approach_step(self, seg: Approach, s: FlightState, dt: float, t_seg: float) -> bool:
        g = self.g
        td = np.asarray(seg.touchdown_enu_m, float)
        ch, sh = math.cos(seg.heading_rad), math.sin(seg.heading_rad)
        rel = s.position_enu_m - td
        along = rel[0] * sh + rel[1] * ch  # metres past the touchdown point along the approach course
        cross = rel[0] * ch - rel[1] * sh  # metres right of the course
        alt, height, safe = self._vertical(seg, s, s.position_enu_m[2])
        agl = height - self._gear_h  # height of the wheels
        v = max(s.airspeed_m_s, 1.0)
        if safe and not self._committed(height):  # no altimeter: level off on the airspeed loop
            vs_c, thr = 0.0, None
        elif agl > seg.flare_height_m:
            h_path = td[2] - along * math.tan(seg.slope_rad)
            vs_c = -v * math.sin(seg.slope_rad) + g.alt_to_vs * (h_path - alt)
            thr = None
        else:
            vs_c = -min(v * math.sin(seg.slope_rad), max(agl, 0.0) / seg.flare_tau_s) - 0.1
            thr = 0.0
        heading_c = seg.heading_rad - _clip(0.02 * cross, -0.5, 0.5)
        self.control(s, dt, vs_c=vs_c, airspeed_c=seg.airspeed_m_s, throttle_c=thr, heading_c=heading_c)
        return s.wow or t_seg >= seg.duration_s


# ---------------------------------------------------------------------------------------------------------
# Multirotor
# ---------------------------------------------------------------------------------------------------------


class MultirotorAutopilot(_VerticalChannel):
    """Hover, translate and vertical descent of an X-layout multirotor (rotors 1 front-right, 2 aft-left,
    3 front-left, 4 aft-right; 1 and 2 spin counter-clockwise seen from above)."""

    def __init__(self, fdm: FDM, gravity_m_s2: float | None = None, reader: HeightReader | None = None):
        spec = fdm.spec
        if spec.multirotor_gains is None:
            raise UserError(f"aircraft: {spec.name!r} is not a multirotor")
        self.fdm = fdm
        self.g = spec.multirotor_gains
        self.reader = reader
        gear = fdm.gear_points_body()
        self._gear_h = float(gear[:, 2].max()) if len(gear) else 0.0
        self.gravity = gravity_m_s2 if gravity_m_s2 is not None else fdm.gravity_m_s2()
        a = max(spec.rotor_arm_m, 1e-3) / math.sqrt(2.0)
        kq = max(spec.rotor_yaw_torque_per_n_m, 1e-3)
        # rows: total thrust, roll moment, pitch moment, yaw moment as functions of the 4 rotor thrusts
        # (body x forward, y right, z down; thrust along -z; rotor i at (x_i, y_i))
        xy = np.array([[a, a], [-a, -a], [a, -a], [-a, a]])
        spin = np.array([-1.0, -1.0, 1.0, 1.0])  # yaw reaction torque sign per rotor
        mix = np.vstack([np.ones(4), -xy[:, 1], xy[:, 0], kq * spin])
        self._unmix = np.linalg.inv(mix)
        self._vi = np.zeros(3)
        self._hold: np.ndarray | None = None
        self._hold_from_source = False  # the held point's altitude is still to be read from the segment's source
        self._reached_target = False

    def reset(self, s: FlightState) -> None:
        self._vi = np.zeros(3)
        self._hold = s.position_enu_m.copy()

    def start_segment(self, s: FlightState, seg: Segment | None = None) -> None:
        """A new segment starts: hover and descent hold the point where it starts (the target, right after a
        translation that reached it), at the altitude its source first reads."""
        if self._reached_target:
            self._reached_target = False
        else:
            self._hold = s.position_enu_m.copy()
            self._hold_from_source = seg is not None and seg.altitude_source != "truth"

    def control(self, s: FlightState, dt: float, vel_c: np.ndarray, yaw_c: float) -> None:
        """Track a velocity command (3,) ENU m/s and a yaw (rad, from north towards east)."""
        g, spec = self.g, self.fdm.spec
        err = vel_c - s.velocity_enu_m_s
        self._vi += err * dt
        self._vi = np.clip(self._vi, -2.0, 2.0)
        # horizontal: acceleration command -> tilt (ENU east/north)
        a_e = g.vel_kp * 9.81 * err[0] + g.vel_ki * 9.81 * self._vi[0]
        a_n = g.vel_kp * 9.81 * err[1] + g.vel_ki * 9.81 * self._vi[1]
        a_z = g.vz_kp * err[2] + g.vz_ki * self._vi[2]
        cy, sy = math.cos(s.yaw_rad), math.sin(s.yaw_rad)
        a_fwd = a_n * cy + a_e * sy
        a_right = -a_n * sy + a_e * cy
        tmax = g.tilt_max_rad
        pitch_c = _clip(-math.atan2(a_fwd, self.gravity), -tmax, tmax)  # nose down accelerates forward
        roll_c = _clip(math.atan2(a_right, self.gravity), -tmax, tmax)
        p, q, r = s.body_rates_rad_s
        ixx, iyy, izz = spec.inertia_kg_m2
        m_roll = ixx * (g.att_kp * (roll_c - s.roll_rad) - g.att_kd * p)
        m_pitch = iyy * (g.att_kp * (pitch_c - s.pitch_rad) - g.att_kd * q)
        m_yaw = izz * (g.yaw_kp * _wrap(yaw_c - s.yaw_rad) - g.yaw_kd * r)
        tilt = max(math.cos(s.roll_rad) * math.cos(s.pitch_rad), 0.5)
        if spec.control == "collective_rates":
            # the aircraft's own rate loops: send body-rate commands and a collective throttle
            rates = np.array([
                g.att_kp * (roll_c - s.roll_rad),
                g.att_kp * (pitch_c - s.pitch_rad),
                g.yaw_kp * _wrap(yaw_c - s.yaw_rad),
            ])
            thr = (spec.cruise_throttle + g.vz_kp * err[2] + g.vz_ki * self._vi[2]) / math.sqrt(tilt)
            self.fdm.set_collective_rates(thr, rates)
            return
        thrust = spec.mass_kg * (self.gravity + a_z) / tilt
        f = self._unmix @ np.array([thrust, m_roll, m_pitch, m_yaw])
        self.fdm.set_rotor_commands(f / spec.rotor_max_thrust_n)

    def segment_step(self, seg: Segment, s: FlightState, dt: float, t_seg: float) -> bool:
        g = self.g
        if self._hold is None:
            self._hold = s.position_enu_m.copy()
        alt, height, safe = self._vertical(seg, s, s.position_enu_m[2])
        pos = s.position_enu_m
        if seg.altitude_source != "truth":  # the navigation's position with the source's altitude
            pos = np.array([pos[0], pos[1], pos[2] if safe else alt])
            if self._hold_from_source and not safe:
                self._hold[2], self._hold_from_source = alt, False
        if isinstance(seg, Hover):
            target = self._hold if seg.position_enu_m is None else np.asarray(seg.position_enu_m, float)
            vel_c = g.pos_kp * (target - pos)
            vel_c = np.clip(vel_c, -g.speed_max_m_s, g.speed_max_m_s)
            if safe:
                vel_c[2] = 0.0
            self.control(s, dt, vel_c, seg.yaw_rad)
            return t_seg >= seg.duration_s
        if isinstance(seg, Translate):
            target = np.asarray(seg.target_enu_m, float)
            d = target - pos
            dist = float(np.linalg.norm(d))
            speed = min(seg.speed_m_s, g.pos_kp * dist)
            vel_c = d / max(dist, 1e-9) * speed
            if safe:
                vel_c[2] = 0.0
            self.control(s, dt, vel_c, seg.yaw_rad)
            if dist < seg.tolerance_m and not safe:
                self._hold = target.copy()
                self._reached_target = True
                return True
            return t_seg >= seg.duration_s
        if isinstance(seg, VerticalDescent):
            if seg.rate_m_s <= 0.0:
                raise UserError(f"plan.rate_m_s: vertical descent rate must be > 0, got {seg.rate_m_s}")
            vel_c = g.pos_kp * (self._hold - s.position_enu_m)
            vel_c[2] = -seg.rate_m_s
            if seg.flare_height_m is not None:
                skids = height - self._gear_h
                if safe and not self._committed(height):
                    vel_c[2] = 0.0
                elif skids < seg.flare_height_m:
                    vel_c[2] = -min(seg.rate_m_s, seg.touchdown_rate_m_s + max(skids, 0.0) / seg.flare_tau_s)
            elif safe:
                vel_c[2] = 0.0
            self.control(s, dt, vel_c, seg.yaw_rad)
            return s.wow or t_seg >= seg.duration_s
        raise UserError(f"plan: segment {type(seg).__name__} is not for a multirotor")


def make_autopilot(fdm: FDM, altitude_source: AltitudeSource = truth_altitude, reader: HeightReader | None = None):
    """The autopilot for the FDM's aircraft kind; ``reader`` serves the segments whose altitude source is not the
    truth (HeightReading)."""
    if fdm.spec.kind == "multirotor":
        return MultirotorAutopilot(fdm, reader=reader)
    return FixedWingAutopilot(fdm, altitude_source, reader)
