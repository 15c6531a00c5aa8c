"""Planets: reference ellipsoids, gravity, the Mars atmosphere, and the scene frame on a curved planet.

The scene is a flat East-North-Up (ENU) tangent patch at a reference point (geodetic latitude, longitude,
height) of the planet's ellipsoid. These functions map between that patch, Earth/Mars-centred
Earth/Mars-fixed coordinates (ECEF) and geodetic coordinates. All in SI units and radians.

Sources
-------
- Earth: WGS-84 (NIMA TR8350.2, 3rd ed., 2000): a = 6378137 m, f = 1/298.257223563,
  GM = 3.986004418e14 m^3/s^2, J2 = 1.08262998905e-3, omega = 7.292115e-5 rad/s.
- Mars: IAU 2015 reference ellipsoid a = 3396.19 km, b = 3376.20 km (Archinal et al. 2018,
  Celest. Mech. Dyn. Astr. 130:22), a rounded to 3396.2 km; GM = 4.2828372e13 m^3/s^2 and J2 = 1.9605e-3,
  rounded from JPL's Mars gravity-field solutions; sidereal rotation 7.0882181e-5 rad/s (88642.66 s).
- Mars atmosphere: the NASA Glenn Research Center curve fit ("Mars Atmosphere Model - Metric Units",
  Beginner's Guide to Aeronautics), from Mars Global Surveyor data (April 1996).
- Mars gas: mean molecular weight 43.34 g/mol (NASA Mars fact sheet) so R = 8.31446 / 0.04334
  = 191.8 J/(kg K); ratio of specific heats gamma = 1.29 for the CO2-rich mix near 220-240 K.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from radar.frames import NED_TO_ENU


@dataclass(frozen=True)
class Planet:
    """A planet for the flight dynamics.

    Attributes
    ----------
    name : str
        ``"earth"`` or ``"mars"``.
    equatorial_radius_m, polar_radius_m : float, metres
        Semi-axes of the reference ellipsoid.
    gm_m3_s2 : float, m^3/s^2
        Gravitational parameter.
    j2 : float
        Second zonal harmonic (dimensionless).
    rotation_rad_s : float, rad/s
        Sidereal rotation rate.
    gas_constant_j_kg_k : float, J/(kg K)
        Specific gas constant of the atmosphere.
    gamma : float
        Ratio of specific heats of the atmosphere.
    planet_file : str or None
        JSBSim ``<planet>`` file under ``flightsim/data/planets`` (None: JSBSim's built-in Earth).
    """

    name: str
    equatorial_radius_m: float
    polar_radius_m: float
    gm_m3_s2: float
    j2: float
    rotation_rad_s: float
    gas_constant_j_kg_k: float
    gamma: float
    planet_file: str | None

    @property
    def flattening(self) -> float:
        return 1.0 - self.polar_radius_m / self.equatorial_radius_m

    @property
    def e2(self) -> float:
        """First eccentricity squared."""
        f = self.flattening
        return f * (2.0 - f)


EARTH = Planet(
    name="earth",
    equatorial_radius_m=6378137.0,
    polar_radius_m=6378137.0 * (1.0 - 1.0 / 298.257223563),
    gm_m3_s2=3.986004418e14,
    j2=1.08262998905e-3,
    rotation_rad_s=7.292115e-5,
    gas_constant_j_kg_k=287.05,
    gamma=1.4,
    planet_file=None,
)

MARS = Planet(
    name="mars",
    equatorial_radius_m=3396.2e3,
    polar_radius_m=3376.2e3,
    gm_m3_s2=4.2828372e13,
    j2=1.9605e-3,
    rotation_rad_s=7.0882181e-5,
    gas_constant_j_kg_k=191.8,
    gamma=1.29,
    planet_file="planets/mars.xml",
)

PLANETS = {"earth": EARTH, "mars": MARS}


# ---------------------------------------------------------------------------------------------------------
# Geodesy
# ---------------------------------------------------------------------------------------------------------


def geodetic_to_ecef(planet: Planet, lat_rad, lon_rad, h_m) -> np.ndarray:
    """Geodetic latitude, longitude and height above the ellipsoid to ECEF.

    Parameters
    ----------
    lat_rad, lon_rad : (...) float, radians
    h_m : (...) float, metres

    Returns
    -------
    (..., 3) float, metres
        x = (N + h) cos(lat) cos(lon), y = (N + h) cos(lat) sin(lon), z = (N (1 - e^2) + h) sin(lat),
        N = a / sqrt(1 - e^2 sin^2(lat)) (prime-vertical radius of curvature).
    """
    lat, lon, h = np.broadcast_arrays(np.asarray(lat_rad, float), np.asarray(lon_rad, float), np.asarray(h_m, float))
    a, e2 = planet.equatorial_radius_m, planet.e2
    s = np.sin(lat)
    n = a / np.sqrt(1.0 - e2 * s * s)
    return np.stack(
        [(n + h) * np.cos(lat) * np.cos(lon), (n + h) * np.cos(lat) * np.sin(lon), (n * (1.0 - e2) + h) * s],
        axis=-1,
    )


def ecef_to_geodetic(planet: Planet, xyz_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ECEF to geodetic latitude, longitude and height (Bowring's start, then Newton on latitude).

    Parameters
    ----------
    xyz_m : (..., 3) float, metres

    Returns
    -------
    lat_rad, lon_rad, h_m : (...) float
        Converged to better than 1e-12 rad / 1e-6 m for points within 100 km of the surface.
    """
    xyz = np.asarray(xyz_m, float)
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    a, b, e2 = planet.equatorial_radius_m, planet.polar_radius_m, planet.e2
    p = np.hypot(x, y)
    lon = np.arctan2(y, x)
    ep2 = (a * a - b * b) / (b * b)
    th = np.arctan2(z * a, p * b)
    lat = np.arctan2(z + ep2 * b * np.sin(th) ** 3, p - e2 * a * np.cos(th) ** 3)
    for _ in range(3):
        s = np.sin(lat)
        n = a / np.sqrt(1.0 - e2 * s * s)
        h = p / np.cos(lat) - n
        lat = np.arctan2(z, p * (1.0 - e2 * n / (n + h)))
    s = np.sin(lat)
    n = a / np.sqrt(1.0 - e2 * s * s)
    h = p * np.cos(lat) + z * s - a * a / n
    return lat, lon, h


def enu_to_ecef_rotation(lat_rad: float, lon_rad: float) -> np.ndarray:
    """Rotation whose columns are the East, North and Up unit vectors at (lat, lon), in ECEF.

    Returns
    -------
    (3, 3) float
        ``ecef = R @ enu``.
    """
    sl, cl = np.sin(lat_rad), np.cos(lat_rad)
    so, co = np.sin(lon_rad), np.cos(lon_rad)
    return np.array([[-so, -sl * co, cl * co], [co, -sl * so, cl * so], [0.0, cl, sl]])


#: The scene's North-East-Down axes from its East-North-Up axes (radar.frames.NED_TO_ENU: its own inverse).
ENU_TO_NED = NED_TO_ENU


@dataclass(frozen=True)
class SceneFrame:
    """The scene's flat ENU patch at a reference point of a planet.

    Attributes
    ----------
    planet : Planet
    lat_rad, lon_rad : float, radians
        Geodetic latitude and longitude of the scene origin.
    height_m : float, metres
        Height of the scene origin above the ellipsoid (scene z = 0 is there).
    """

    planet: Planet
    lat_rad: float
    lon_rad: float
    height_m: float = 0.0

    @property
    def origin_ecef_m(self) -> np.ndarray:
        return geodetic_to_ecef(self.planet, self.lat_rad, self.lon_rad, self.height_m)

    @property
    def r_enu_to_ecef(self) -> np.ndarray:
        return enu_to_ecef_rotation(self.lat_rad, self.lon_rad)

    def enu_to_ecef(self, enu_m) -> np.ndarray:
        """(..., 3) scene ENU metres to (..., 3) ECEF metres."""
        return self.origin_ecef_m + np.asarray(enu_m, float) @ self.r_enu_to_ecef.T

    def ecef_to_enu(self, ecef_m) -> np.ndarray:
        """(..., 3) ECEF metres to (..., 3) scene ENU metres."""
        return (np.asarray(ecef_m, float) - self.origin_ecef_m) @ self.r_enu_to_ecef

    def enu_to_geodetic(self, enu_m):
        """(..., 3) scene ENU metres to geodetic (lat_rad, lon_rad, h_m), each (...)."""
        return ecef_to_geodetic(self.planet, self.enu_to_ecef(enu_m))

    def geodetic_to_enu(self, lat_rad, lon_rad, h_m) -> np.ndarray:
        """Geodetic coordinates, each (...), to (..., 3) scene ENU metres."""
        return self.ecef_to_enu(geodetic_to_ecef(self.planet, lat_rad, lon_rad, h_m))

    def local_ned_to_scene_ned(self, lat_rad: float, lon_rad: float) -> np.ndarray:
        """Rotation from the local NED frame at (lat, lon) to the scene's NED axes.

        The local vertical at the aircraft tilts from the scene's up by about d/R (0.8 deg 50 km away on
        Mars): attitudes and velocities JSBSim gives in its local frame go through this rotation.

        Returns
        -------
        (3, 3) float
            ``v_scene_ned = R @ v_local_ned``.
        """
        r_local = enu_to_ecef_rotation(lat_rad, lon_rad) @ ENU_TO_NED  # local NED -> ECEF
        return ENU_TO_NED @ self.r_enu_to_ecef.T @ r_local


# ---------------------------------------------------------------------------------------------------------
# Gravity
# ---------------------------------------------------------------------------------------------------------


def j2_gravity_m_s2(planet: Planet, lat_rad: float, h_m: float) -> float:
    """Magnitude of the gravitation of a J2 planet, radial-term approximation.

    g = GM / r^2 (1 - 1.5 J2 (a/r)^2 (3 sin^2 phi - 1)), phi the geocentric latitude, r the distance to
    the planet's centre (the issue's formula; the J2 tangential term is second order in the magnitude).
    Centrifugal acceleration is not included: see :func:`centrifugal_m_s2`.
    """
    xyz = geodetic_to_ecef(planet, lat_rad, 0.0, h_m)
    r = float(np.linalg.norm(xyz))
    sphi = xyz[2] / r
    a = planet.equatorial_radius_m
    return planet.gm_m3_s2 / r**2 * (1.0 - 1.5 * planet.j2 * (a / r) ** 2 * (3.0 * sphi**2 - 1.0))


def centrifugal_m_s2(planet: Planet, lat_rad: float, h_m: float) -> float:
    """Centrifugal acceleration omega^2 * (distance to the spin axis), metres per second squared."""
    xyz = geodetic_to_ecef(planet, lat_rad, 0.0, h_m)
    return planet.rotation_rad_s**2 * float(np.hypot(xyz[0], xyz[1]))


def effective_gravity_m_s2(planet: Planet, lat_rad: float, h_m: float) -> float:
    """Gravity a plumb line feels: gravitation minus the centrifugal acceleration's vertical component.

    g_eff = g_J2 - omega^2 rho cos(lat), rho the distance to the spin axis (the small horizontal part of the
    centrifugal term tilts the plumb line and changes the magnitude only to second order).
    """
    return j2_gravity_m_s2(planet, lat_rad, h_m) - centrifugal_m_s2(planet, lat_rad, h_m) * np.cos(lat_rad)


# ---------------------------------------------------------------------------------------------------------
# Mars atmosphere (NASA Glenn curve fit)
# ---------------------------------------------------------------------------------------------------------


def mars_glenn_atmosphere(h_m):
    """The NASA Glenn Mars atmosphere model.

    T = -31 - 0.000998 h (deg C) for h < 7000 m, T = -23.4 - 0.00222 h above;
    p = 0.699 exp(-0.00009 h) kPa; rho = p / (0.1921 (T + 273.1)) kg/m^3.

    Parameters
    ----------
    h_m : (...) float, metres above the areoid

    Returns
    -------
    temperature_k, pressure_pa, density_kg_m3 : (...) float
    """
    if isinstance(h_m, float | int):  # one altitude (the FDM's two calls a step): without numpy's set-up
        h = float(h_m)
        t_c = -31.0 - 0.000998 * h if h < 7000.0 else -23.4 - 0.00222 * h
        p_kpa = 0.699 * math.exp(-0.00009 * h)
        return t_c + 273.15, p_kpa * 1000.0, p_kpa / (0.1921 * (t_c + 273.1))
    h = np.asarray(h_m, float)
    t_c = np.where(h < 7000.0, -31.0 - 0.000998 * h, -23.4 - 0.00222 * h)
    p_kpa = 0.699 * np.exp(-0.00009 * h)
    rho = p_kpa / (0.1921 * (t_c + 273.1))
    return t_c + 273.15, p_kpa * 1000.0, rho


def speed_of_sound_m_s(planet: Planet, temperature_k):
    """a = sqrt(gamma R T), metres per second, (...) like ``temperature_k``."""
    if isinstance(temperature_k, float | int):
        return math.sqrt(planet.gamma * planet.gas_constant_j_kg_k * float(temperature_k))
    return np.sqrt(planet.gamma * planet.gas_constant_j_kg_k * np.asarray(temperature_k, float))


def co2_viscosity_pa_s(temperature_k):
    """Dynamic viscosity of CO2 by Sutherland's law: mu0 = 1.370e-5 Pa s at 273 K, C = 222 K
    (White, Viscous Fluid Flow, 3rd ed., table 1-2). (...) like ``temperature_k``, Pa s."""
    t = np.asarray(temperature_k, float)
    return 1.370e-5 * (t / 273.0) ** 1.5 * (273.0 + 222.0) / (t + 222.0)


def air_viscosity_pa_s(temperature_k):
    """Dynamic viscosity of air by Sutherland's law: mu0 = 1.716e-5 Pa s at 273 K, C = 111 K (White,
    table 1-2). (...) like ``temperature_k``, Pa s."""
    t = np.asarray(temperature_k, float)
    return 1.716e-5 * (t / 273.0) ** 1.5 * (273.0 + 111.0) / (t + 111.0)
