"""Wind: steady wind, JSBSim's one-minus-cosine gust, and MIL-F-8785C turbulence.

All directions are in the scene frame (ENU); the wrapper turns them into JSBSim's local NED frame at the
aircraft when they are applied (the two differ by d/R, 0.8 deg 50 km away on Mars, for a steady wind set
at the start).

Turbulence uses JSBSim's Dryden (MIL-F-8785C) spectra with the Tustin discretization: these are Earth
spectra (scale lengths and intensities from Earth's boundary layer); on Mars they are a placeholder, and
:func:`turbulence_warning` says so.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from flightsim.errors import UserError
from flightsim.fdm.jsbsim_fdm import FDM, FT_M

SEVERITY = {"none": 0, "light": 3, "moderate": 4, "severe": 6}
"""MIL-F-8785C probability-of-exceedance curves (JSBSim's ``turbulence/milspec/severity``)."""

WIND_AT_20FT_M_S = {"none": 0.0, "light": 7.7, "moderate": 15.4, "severe": 23.1}
"""Wind at 20 ft that goes with each severity (15, 30, 45 kt, MIL-F-8785C fig. 9)."""


@dataclass(frozen=True)
class SteadyWind:
    """Wind velocity (where the air moves to) in the scene frame, (3,) ENU m/s."""

    velocity_enu_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class CosineGust:
    """JSBSim's one-minus-cosine gust.

    The gust velocity rises as (1 - cos(pi t / ramp)) / 2 over ``ramp_s``, holds for ``steady_s``, and
    falls over ``end_s`` (``ramp_s`` when None). ``direction_enu`` is where the air moves to (an upward
    gust is (0, 0, 1)); it is fixed in the local frame when the gust starts.
    """

    start_s: float
    magnitude_m_s: float
    direction_enu: tuple[float, float, float]
    ramp_s: float
    steady_s: float
    end_s: float | None = None


@dataclass(frozen=True)
class Turbulence:
    """MIL-F-8785C turbulence by severity (``"light"``, ``"moderate"``, ``"severe"``) and a seed."""

    severity: str
    seed: int = 0
    wind_at_20ft_m_s: float | None = None


def turbulence_warning(planet_name: str) -> str | None:
    """The warning to show when Earth turbulence spectra are used on another planet (None on Earth)."""
    if planet_name == "earth":
        return None
    return (
        f"turbulence on {planet_name}: JSBSim's MIL-F-8785C Dryden spectra are Earth's boundary-layer "
        "spectra; on Mars they only stand in for a measured turbulence model"
    )


@dataclass
class WindModel:
    """A steady wind, gusts and turbulence, applied to an FDM at the start and as time passes."""

    steady: SteadyWind = field(default_factory=SteadyWind)
    gusts: tuple[CosineGust, ...] = ()
    turbulence: Turbulence | None = None

    def __post_init__(self):
        for i, g in enumerate(self.gusts):
            if g.ramp_s <= 0.0 or g.steady_s < 0.0 or (g.end_s is not None and g.end_s <= 0.0):
                raise UserError(f"wind.gusts[{i}]: ramp_s and end_s must be > 0 and steady_s >= 0")
            if np.linalg.norm(g.direction_enu) == 0.0:
                raise UserError(f"wind.gusts[{i}].direction_enu: must not be the zero vector")
        if self.turbulence is not None and self.turbulence.severity not in SEVERITY:
            raise UserError(f"wind.turbulence.severity: one of {sorted(SEVERITY)}, got {self.turbulence.severity!r}")
        self._fired = [False] * len(self.gusts)

    def _to_local_ned(self, fdm: FDM, v_enu) -> np.ndarray:
        s = fdm.state()
        m = fdm.frame.local_ned_to_scene_ned(s.lat_rad, s.lon_rad)
        v = np.asarray(v_enu, float)
        return m.T @ np.array([v[1], v[0], -v[2]])

    def apply_initial(self, fdm: FDM) -> None:
        """Set the steady wind and the turbulence model."""
        w = self._to_local_ned(fdm, self.steady.velocity_enu_m_s) / FT_M
        fdm["atmosphere/wind-north-fps"] = w[0]
        fdm["atmosphere/wind-east-fps"] = w[1]
        fdm["atmosphere/wind-down-fps"] = w[2]
        t = self.turbulence
        if t is not None and t.severity != "none":
            msg = turbulence_warning(fdm.frame.planet.name)
            if msg:
                warnings.warn(msg, stacklevel=2)
            w20 = WIND_AT_20FT_M_S[t.severity] if t.wind_at_20ft_m_s is None else t.wind_at_20ft_m_s
            fdm["atmosphere/randomseed"] = int(t.seed)
            fdm["atmosphere/turb-type"] = 4  # ttTustin: MIL-F-8785C Dryden spectra
            fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = w20 / FT_M
            fdm["atmosphere/turbulence/milspec/severity"] = SEVERITY[t.severity]
        self._fired = [False] * len(self.gusts)

    def update(self, fdm: FDM, time_s: float) -> None:
        """Start the gusts whose time has come (call before each step)."""
        for i, g in enumerate(self.gusts):
            if not self._fired[i] and time_s >= g.start_s:
                self._fired[i] = True
                d = self._to_local_ned(fdm, g.direction_enu)
                d = d / np.linalg.norm(d)
                fdm["atmosphere/cosine-gust/startup-duration-sec"] = g.ramp_s
                fdm["atmosphere/cosine-gust/steady-duration-sec"] = g.steady_s
                fdm["atmosphere/cosine-gust/end-duration-sec"] = g.ramp_s if g.end_s is None else g.end_s
                fdm["atmosphere/cosine-gust/magnitude-ft_sec"] = g.magnitude_m_s / FT_M
                fdm["atmosphere/cosine-gust/frame"] = 3  # local NED
                fdm["atmosphere/cosine-gust/X-velocity-ft_sec"] = d[0]
                fdm["atmosphere/cosine-gust/Y-velocity-ft_sec"] = d[1]
                fdm["atmosphere/cosine-gust/Z-velocity-ft_sec"] = d[2]
                fdm["atmosphere/cosine-gust/start"] = 1


def gust_profile(t_s, ramp_s: float, steady_s: float, end_s: float) -> np.ndarray:
    """The one-minus-cosine gust factor (0..1) at times since the gust start, (n,) like ``t_s``."""
    t = np.asarray(t_s, float)
    up = (1.0 - np.cos(math.pi * np.clip(t / ramp_s, 0.0, 1.0))) / 2.0
    down = (1.0 - np.cos(math.pi * (1.0 - np.clip((t - ramp_s - steady_s) / end_s, 0.0, 1.0)))) / 2.0
    return np.where(t < 0.0, 0.0, np.where(t <= ramp_s + steady_s, up, down))
