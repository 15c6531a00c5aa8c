"""The aircraft flightsim flies, and what the wrapper and autopilot must know about each.

The JSBSim definitions live in ``flightsim/data/aircraft/<name>/``, and beside each its ``spec.toml``: the
numbers the Python side needs (kind, rate limits, divergence bounds, autopilot gains), read here into an
:class:`AircraftSpec`. Sizing and sources of the aerodynamic tables: docs/aircraft.md.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import KW_ONLY, MISSING, dataclass, fields, is_dataclass
from importlib import resources
from pathlib import Path
from types import NoneType, UnionType
from typing import Literal, get_args, get_origin, get_type_hints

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

    The eight fields that say what it is come first and may be given by position; the rest, grouped by what
    they serve, are keywords.

    Attributes
    ----------
    name : str
        Directory and file name under ``flightsim/data/aircraft``.
    kind : {"fixed_wing", "glider", "multirotor"}
    planet : {"earth", "mars"}
        The planet it is designed for; flying it elsewhere is allowed.
    mass_kg, wing_area_m2, span_m, chord_m : float
        kg, m², m, m.
    cruise_airspeed_m_s : float
        m/s (0 for a multirotor).
    data : {"flightsim", "jsbsim"}
        ``"flightsim"``: the aircraft ships in ``flightsim/data``; ``"jsbsim"``: it is loaded at run time from
        the installed jsbsim package's own aircraft data (JSBSim's F450 example), if that is there.
    notes : str
        One line on what it is.
    throttle_rate_per_s : float
        Largest throttle change per second the wrapper lets through, 1/s: an electric engine stepped to full
        throttle at low rpm diverges in JSBSim 1.3.3 (explicit integration of P / omega).
    max_body_rate_rad_s : float
        Body rates beyond this are taken as a diverged state, rad/s.
    landing_sink_limit_m_s : float
        The fastest sink at touchdown the airframe takes, m/s: summary.json's ``landing.hard_landing`` above
        it, and a fixed wing's or a glider's ground contact above it is a crash. The default is the landing
        gear's design limit descent velocity of 10 ft/s (FAR 23.473 / 25.473); a small multirotor's skids
        take about 1.5 m/s.
    baro_noise_m, baro_rate_hz : float
        The barometric altimeter (flightsim.fdm.baro): white noise of each reading (1 sigma), m, and its
        output rate, Hz (a reading is held until the next).
    cl0, cl_alpha_per_rad : float
        Lift at zero angle of attack and lift slope (1/rad) of the aero tables (initial angle of attack
        estimate).
    cruise_throttle : float
        Throttle near level cruise, where the autopilot's speed loop starts (multirotors with a collective
        throttle: the hover throttle).
    fixed_wing_gains : FixedWingGains or None
        Fixed wings and gliders: the autopilot's gains.
    control : {"rotors", "collective_rates"}
        Multirotors: ``"rotors"`` (one thrust command per rotor, ``fcs/rotor-<i>-cmd-norm``) or
        ``"collective_rates"`` (``fcs/throttle-cmd-norm`` and body-rate commands through
        ``fcs/{aileron,elevator,rudder}-cmd-norm``, ``rate_per_cmd_rad_s`` per unit, as the F450's FCS takes).
    rotor_count : int
        Multirotors: number of rotors, commands ``fcs/rotor-<i>-cmd-norm``, i = 1..n.
    rotor_arm_m, rotor_max_thrust_n, rotor_yaw_torque_per_n_m : float
        Multirotor geometry (X layout) and rotor model: arm, m; largest thrust of a rotor, N; yaw reaction
        torque per newton of thrust, N m / N. The mixer needs them.
    inertia_kg_m2 : tuple of 3 floats
        Ixx, Iyy, Izz, kg m² (multirotor attitude control).
    rate_per_cmd_rad_s : float
        ``"collective_rates"``: body rate per unit of rate command, rad/s.
    multirotor_gains : MultirotorGains or None
        Multirotors: the autopilot's gains.
    """

    # what it is
    name: str
    kind: Literal["fixed_wing", "glider", "multirotor"]
    planet: Literal["earth", "mars"]
    mass_kg: float
    wing_area_m2: float
    span_m: float
    chord_m: float
    cruise_airspeed_m_s: float
    _: KW_ONLY
    data: Literal["flightsim", "jsbsim"] = "flightsim"
    notes: str = ""
    # what the wrapper lets through
    throttle_rate_per_s: float = 0.5
    max_body_rate_rad_s: float = 20.0
    # landing and the barometer
    landing_sink_limit_m_s: float = 3.05
    baro_noise_m: float = 0.1
    baro_rate_hz: float = 25.0
    # fixed wings (and a multirotor's collective hover throttle)
    cl0: float = 0.0
    cl_alpha_per_rad: float = 0.0
    cruise_throttle: float = 0.0
    fixed_wing_gains: FixedWingGains | None = None
    # multirotors
    control: Literal["rotors", "collective_rates"] = "rotors"
    rotor_count: int = 0
    rotor_arm_m: float = 0.0
    rotor_max_thrust_n: float = 0.0
    rotor_yaw_torque_per_n_m: float = 0.0
    inertia_kg_m2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rate_per_cmd_rad_s: float = 0.0
    multirotor_gains: MultirotorGains | None = None


SPEC_FILE = "spec.toml"
"""Each aircraft's spec is ``flightsim/data/aircraft/<name>/spec.toml``: a key per field of
:class:`AircraftSpec` (the name is the directory's), the gains a table, ``[fixed_wing_gains]`` or
``[multirotor_gains]``, or the name of another aircraft whose gains it shares."""

SHIPPED = ("mars_airplane", "mars_glider", "earth_uav", "earth_quad", "F450")
"""The aircraft that ship, in the order :data:`AIRCRAFT` lists them."""


def read_spec(path: str | Path) -> AircraftSpec:
    """The :class:`AircraftSpec` of a ``spec.toml`` (see :data:`SPEC_FILE`); ``UserError`` naming the file and
    the field on a missing, unknown or bad value."""
    path = Path(path)
    table = _read_table(path)
    if "name" in table:
        raise UserError(f"{path}: name: the aircraft's name is its directory's, {path.parent.name!r}")
    return _record(AircraftSpec, {"name": path.parent.name, **table}, path, "")


def _read_table(path: Path) -> dict:
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise UserError(f"{path}: cannot read the aircraft spec: {e.strerror or e}") from None
    except tomllib.TOMLDecodeError as e:
        raise UserError(f"{path}: not valid TOML: {e}") from None


def _record(cls, table: dict, path: Path, prefix: str):
    """``cls`` (a dataclass) from a TOML table, each value checked against its field's type."""
    known = {f.name: f for f in fields(cls)}
    for key in table:
        if key not in known:
            raise UserError(f"{path}: {prefix}{key}: not a field of {cls.__name__}; one of {sorted(known)}")
    for name, f in known.items():
        if name not in table and f.default is MISSING and f.default_factory is MISSING:
            raise UserError(f"{path}: {prefix}{name}: missing")
    hints = get_type_hints(cls)
    return cls(**{key: _value(hints[key], v, path, prefix + key) for key, v in table.items()})


def _value(tp, v, path: Path, where: str):
    """A TOML value as the field type ``tp`` wants it: whole numbers become floats where a float is due, lists
    tuples; a gains field may name another aircraft whose table it takes."""

    def bad(what: str) -> UserError:
        return UserError(f"{path}: {where}: {what}, got {v!r}")

    if tp is float:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise bad("must be a finite number")
        return float(v)
    if tp is int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise bad("must be a whole number")
        return v
    if tp is str:
        if not isinstance(v, str):
            raise bad("must be a string")
        return v
    if get_origin(tp) is Literal:
        if v not in get_args(tp):
            raise bad(f"must be one of {list(get_args(tp))}")
        return v
    if get_origin(tp) is tuple:
        items = get_args(tp)
        if not isinstance(v, list) or len(v) != len(items):
            raise bad(f"must be a list of {len(items)} numbers")
        return tuple(_value(t, x, path, f"{where}[{i}]") for i, (t, x) in enumerate(zip(items, v)))
    if get_origin(tp) is UnionType:  # an optional table: TOML has no None, the field is left out instead
        (tp,) = (t for t in get_args(tp) if t is not NoneType)
    if is_dataclass(tp):
        if isinstance(v, str):
            other = path.parent.parent / v / SPEC_FILE
            shared = _read_table(other).get(where) if other.is_file() else None
            if not isinstance(shared, dict):
                raise bad(f"names no aircraft with a [{where}] table of its own")
            return _record(tp, shared, other, where + ".")
        if not isinstance(v, dict):
            raise bad("must be a table or the name of another aircraft")
        return _record(tp, v, path, where + ".")
    raise TypeError(f"{where}: no TOML form for the type {tp!r}")  # pragma: no cover - a new field's type


def _data_dir() -> Path:
    return Path(str(resources.files("flightsim") / "data" / "aircraft"))


AIRCRAFT: dict[str, AircraftSpec] = {name: read_spec(_data_dir() / name / SPEC_FILE) for name in SHIPPED}
"""The shipped aircraft by name, read from their ``spec.toml``."""


def aircraft_spec(name: str) -> AircraftSpec:
    """The spec of a shipped aircraft; ``UserError`` naming ``aircraft`` if there is none."""
    try:
        return AIRCRAFT[name]
    except KeyError:
        raise UserError(f"aircraft: unknown aircraft {name!r}; choose one of {sorted(AIRCRAFT)}") from None
