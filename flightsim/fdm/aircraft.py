"""The aircraft flightsim flies, and what the wrapper and autopilot must know about each.

The JSBSim definitions live in ``flightsim/data/aircraft/<name>/``; the numbers here are the ones the
Python side needs (kind, rate limits, divergence bounds, autopilot gains). Sizing and sources of the
aerodynamic tables: docs/aircraft.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from flightsim.errors import UserError


@dataclass(frozen=True)
class FixedWingGains:
    """Gains of the fixed-wing autopilot, at the reference dynamic pressure ``qbar_ref_pa``.

    Surface gains scale with qbar_ref / qbar (a first-order gain schedule), so one set serves the whole
    altitude band. Angles in radians, rates in rad/s, speeds in m/s; surface commands are normalized.
    """

    qbar_ref_pa: float
    pitch_kp: float  # nose-up elevator per rad of pitch error (positive elevator is nose down)
    pitch_kq: float  # nose-down elevator per rad/s of pitch rate
    pitch_ki: float  # nose-up elevator per rad*s of integrated pitch error
    roll_kp: float  # aileron per rad of bank error
    roll_kpr: float  # aileron per rad/s of roll rate
    yaw_damper: float  # rudder per rad/s of washed-out yaw rate (positive rudder yaws left)
    alt_to_vs: float  # commanded vertical speed per metre of altitude error, 1/s
    vs_max_m_s: float
    vs_kp: float  # pitch per m/s of vertical-speed error, rad s/m
    vs_ki: float  # pitch per m of integrated vertical-speed error, rad/m
    speed_kp: float  # throttle per m/s of airspeed error
    speed_ki: float  # throttle per m of integrated airspeed error
    heading_kp: float  # bank per rad of heading error
    bank_max_rad: float
    pitch_min_rad: float
    pitch_max_rad: float


@dataclass(frozen=True)
class MultirotorGains:
    """Gains of the multirotor autopilot (angles rad, rates rad/s, positions m, speeds m/s)."""

    att_kp: float  # angular acceleration per rad of attitude error, 1/s^2
    att_kd: float  # angular acceleration per rad/s of rate error, 1/s
    yaw_kp: float
    yaw_kd: float
    pos_kp: float  # horizontal speed command per metre of position error, 1/s
    vel_kp: float  # tilt per m/s of horizontal speed error, rad s/m
    vel_ki: float
    tilt_max_rad: float
    speed_max_m_s: float
    vz_kp: float  # vertical acceleration per m/s of vertical-speed error, 1/s
    vz_ki: float
    alt_kp: float  # vertical speed command per metre of altitude error, 1/s


@dataclass(frozen=True)
class AircraftSpec:
    """What the Python side knows about one JSBSim aircraft.

    Attributes
    ----------
    name : str
        Directory and file name under ``flightsim/data/aircraft``.
    kind : str
        ``"fixed_wing"``, ``"glider"`` or ``"multirotor"``.
    planet : str
        The planet it is designed for (``"earth"`` or ``"mars"``); flying it elsewhere is allowed.
    mass_kg, wing_area_m2, span_m, chord_m : float
    cruise_airspeed_m_s : float
    throttle_rate_per_s : float
        Largest throttle change per second the wrapper lets through: an electric engine stepped to full
        throttle at low rpm diverges in JSBSim 1.3.3 (explicit integration of P / omega).
    max_body_rate_rad_s : float
        Body rates beyond this are taken as a diverged state.
    rotor_count : int
        Multirotors: number of rotors, commands ``fcs/rotor-<i>-cmd-norm``, i = 1..n.
    rotor_arm_m, rotor_max_thrust_n, rotor_yaw_torque_per_n_m : float
        Multirotor geometry (X layout) and rotor model; the mixer needs them.
    inertia_kg_m2 : tuple of 3 floats
        Ixx, Iyy, Izz (multirotor attitude control).
    cl0, cl_alpha_per_rad : float
        Lift at zero angle of attack and lift slope of the aero tables (initial angle of attack estimate).
    cruise_throttle : float
        Throttle near level cruise, where the autopilot's speed loop starts (multirotors with a collective
        throttle: the hover throttle).
    data : str
        ``"flightsim"``: the aircraft ships in ``flightsim/data``; ``"jsbsim"``: it is loaded at run time from
        the installed jsbsim package's own aircraft data (JSBSim's F450 example), if that is there.
    control : str
        Multirotors: ``"rotors"`` (one thrust command per rotor, ``fcs/rotor-<i>-cmd-norm``) or
        ``"collective_rates"`` (``fcs/throttle-cmd-norm`` and body-rate commands through
        ``fcs/{aileron,elevator,rudder}-cmd-norm``, ``rate_per_cmd_rad_s`` per unit, as the F450's FCS takes).
    """

    name: str
    kind: str
    planet: str
    mass_kg: float
    wing_area_m2: float
    span_m: float
    chord_m: float
    cruise_airspeed_m_s: float
    throttle_rate_per_s: float = 0.5
    max_body_rate_rad_s: float = 20.0
    rotor_count: int = 0
    rotor_arm_m: float = 0.0
    rotor_max_thrust_n: float = 0.0
    rotor_yaw_torque_per_n_m: float = 0.0
    inertia_kg_m2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    cl0: float = 0.0
    cl_alpha_per_rad: float = 0.0
    cruise_throttle: float = 0.0
    data: str = "flightsim"
    control: str = "rotors"
    rate_per_cmd_rad_s: float = 0.0
    fixed_wing_gains: FixedWingGains | None = None
    multirotor_gains: MultirotorGains | None = None
    notes: str = field(default="")


_MARS_GAINS = FixedWingGains(
    qbar_ref_pa=19.5,
    pitch_kp=0.6,
    pitch_kq=0.35,
    pitch_ki=0.3,
    roll_kp=1.0,
    roll_kpr=0.6,
    yaw_damper=0.5,
    alt_to_vs=0.12,
    vs_max_m_s=6.0,
    vs_kp=0.04,
    vs_ki=0.01,
    speed_kp=0.10,
    speed_ki=0.02,
    heading_kp=1.0,
    bank_max_rad=0.52,
    pitch_min_rad=-0.35,
    pitch_max_rad=0.35,
)

_EARTH_UAV_GAINS = FixedWingGains(
    qbar_ref_pa=160.0,
    pitch_kp=0.25,
    pitch_kq=0.04,
    pitch_ki=0.10,
    roll_kp=0.5,
    roll_kpr=0.05,
    yaw_damper=0.05,
    alt_to_vs=0.25,
    vs_max_m_s=3.0,
    vs_kp=0.02,
    vs_ki=0.01,
    speed_kp=0.08,
    speed_ki=0.03,
    heading_kp=0.8,
    bank_max_rad=0.52,
    pitch_min_rad=-0.35,
    pitch_max_rad=0.35,
)

AIRCRAFT: dict[str, AircraftSpec] = {
    "mars_airplane": AircraftSpec(
        name="mars_airplane",
        kind="fixed_wing",
        planet="mars",
        mass_kg=4.2,
        wing_area_m2=1.0,
        span_m=2.4,
        chord_m=0.417,
        cruise_airspeed_m_s=58.0,
        cl0=0.35,
        cl_alpha_per_rad=4.2,
        cruise_throttle=0.41,
        fixed_wing_gains=_MARS_GAINS,
        notes="4.2 kg, 2.4 m span, 300 W electric tractor propeller",
    ),
    "mars_glider": AircraftSpec(
        name="mars_glider",
        kind="glider",
        planet="mars",
        mass_kg=4.0,
        wing_area_m2=1.0,
        span_m=2.4,
        chord_m=0.417,
        cruise_airspeed_m_s=56.0,
        cl0=0.35,
        cl_alpha_per_rad=4.2,
        fixed_wing_gains=_MARS_GAINS,
        notes="the Mars airplane without motor and propeller",
    ),
    "earth_uav": AircraftSpec(
        name="earth_uav",
        kind="fixed_wing",
        planet="earth",
        mass_kg=2.0,
        wing_area_m2=0.40,
        span_m=1.6,
        chord_m=0.25,
        cruise_airspeed_m_s=18.0,
        cl0=0.30,
        cl_alpha_per_rad=4.5,
        cruise_throttle=0.3,
        fixed_wing_gains=_EARTH_UAV_GAINS,
        notes="2 kg electric fixed wing for approaches",
    ),
    "earth_quad": AircraftSpec(
        name="earth_quad",
        kind="multirotor",
        planet="earth",
        mass_kg=1.5,
        wing_area_m2=0.05,
        span_m=0.45,
        chord_m=0.45,
        cruise_airspeed_m_s=0.0,
        max_body_rate_rad_s=30.0,
        rotor_count=4,
        rotor_arm_m=0.225,
        rotor_max_thrust_n=9.0,
        rotor_yaw_torque_per_n_m=0.016,
        inertia_kg_m2=(0.020, 0.020, 0.035),
        multirotor_gains=MultirotorGains(
            att_kp=40.0,
            att_kd=12.0,
            yaw_kp=4.0,
            yaw_kd=3.0,
            pos_kp=0.6,
            vel_kp=0.25,
            vel_ki=0.05,
            tilt_max_rad=0.35,
            speed_max_m_s=8.0,
            vz_kp=3.0,
            vz_ki=1.5,
            alt_kp=0.8,
        ),
        notes="1.5 kg quadrotor, X layout, 4 x 9 N rotors (hover throttle 0.41)",
    ),
    "F450": AircraftSpec(
        name="F450",
        kind="multirotor",
        planet="earth",
        mass_kg=1.4,
        wing_area_m2=0.016,
        span_m=0.47,
        chord_m=0.127,
        cruise_airspeed_m_s=0.0,
        max_body_rate_rad_s=30.0,
        rotor_count=4,
        inertia_kg_m2=(0.019, 0.019, 0.0252),
        cruise_throttle=0.41,
        data="jsbsim",
        control="collective_rates",
        rate_per_cmd_rad_s=0.75,
        multirotor_gains=MultirotorGains(
            att_kp=4.0,  # here: body-rate command per rad of attitude error, 1/s
            att_kd=0.0,
            yaw_kp=1.0,
            yaw_kd=0.0,
            pos_kp=0.6,
            vel_kp=0.25,
            vel_ki=0.05,
            tilt_max_rad=0.3,
            speed_max_m_s=6.0,
            vz_kp=0.08,  # here: throttle per m/s of vertical-speed error
            vz_ki=0.04,
            alt_kp=0.8,
        ),
        notes="JSBSim's own F450 example quadrotor, from the installed jsbsim package (not shipped here)",
    ),
}


def aircraft_spec(name: str) -> AircraftSpec:
    """The spec of a shipped aircraft; ``UserError`` naming ``aircraft`` if there is none."""
    try:
        return AIRCRAFT[name]
    except KeyError:
        raise UserError(f"aircraft: unknown aircraft {name!r}; choose one of {sorted(AIRCRAFT)}") from None
