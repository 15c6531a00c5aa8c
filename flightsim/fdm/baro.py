"""A barometric altimeter: the height above a landing site from the static pressure at the aircraft.

The reading is a pressure-altitude difference in the planet's standard atmosphere,
h = H(p) - H(p_ref) + bias + noise, where H inverts the standard pressure profile and p_ref is the pressure
at the landing site's ground (the QFE an airfield would give):

- Earth: the ISA troposphere JSBSim flies in, p = p0 (1 - L h' / T0)^(g0 / (R L)) with h' the geopotential
  altitude R_E h / (R_E + h) (p0 = 101 325 Pa, T0 = 288.15 K, L = 0.0065 K/m, g0 = 9.80665 m/s^2,
  R = 287.053 J/(kg K), R_E = 6 356 766 m);
- Mars: the NASA Glenn fit the FDM reports (flightsim.fdm.planet.mars_glenn_atmosphere),
  p = 699 exp(-0.00009 h) Pa.

The site's pressure altitude is set once, from the first pressure the barometer sees and the height the
aircraft then is above the site's level (geodetic heights: the setting a ground station radios up): the
reading is exact at that moment and off elsewhere by the difference between this standard profile and the
FDM's (below a millimetre over the first hundred metres on Earth; none on Mars). It measures height above
the level surface through the site: over the scene's flat tangent plane, which rises above that surface by
d^2 / 2R at distance d from it, it reads that much above the scene height (0.08 m 1 km away on Earth, 1.7 m
3.4 km away on Mars). ``bias_m`` is an error of that setting (the
weather's drift since, a wrong QFE): the barometer reads that much high. Each reading adds white noise of
``noise_m`` (1 sigma) drawn from the barometer's own seeded generator, and is held for ``1 / rate_hz``.
"""

from __future__ import annotations

import math

import numpy as np

ISA_P0_PA = 101_325.0
ISA_T0_K = 288.15
ISA_LAPSE_K_M = 0.0065
ISA_G0_M_S2 = 9.80665
ISA_R_J_KG_K = 287.053
EARTH_GEOPOTENTIAL_RADIUS_M = 6_356_766.0
MARS_P0_PA = 699.0
MARS_PRESSURE_PER_M = 0.00009


def pressure_altitude_m(planet: str, pressure_pa):
    """The geometric altitude (m) at which the planet's standard atmosphere has ``pressure_pa`` (Pa); arrays too."""
    p = np.asarray(pressure_pa, float)
    if planet == "mars":
        h = -np.log(p / MARS_P0_PA) / MARS_PRESSURE_PER_M
    elif planet == "earth":
        n = ISA_R_J_KG_K * ISA_LAPSE_K_M / ISA_G0_M_S2
        h_gp = ISA_T0_K / ISA_LAPSE_K_M * (1.0 - (p / ISA_P0_PA) ** n)
        h = EARTH_GEOPOTENTIAL_RADIUS_M * h_gp / (EARTH_GEOPOTENTIAL_RADIUS_M - h_gp)
    else:
        raise ValueError(f"planet: earth or mars, got {planet!r}")
    return float(h) if h.ndim == 0 else h


def standard_pressure_pa(planet: str, altitude_m):
    """The planet's standard-atmosphere pressure (Pa) at a geometric altitude (m): the inverse of
    :func:`pressure_altitude_m`."""
    h = np.asarray(altitude_m, float)
    if planet == "mars":
        p = MARS_P0_PA * np.exp(-MARS_PRESSURE_PER_M * h)
    elif planet == "earth":
        h_gp = EARTH_GEOPOTENTIAL_RADIUS_M * h / (EARTH_GEOPOTENTIAL_RADIUS_M + h)
        p = ISA_P0_PA * (1.0 - ISA_LAPSE_K_M * h_gp / ISA_T0_K) ** (ISA_G0_M_S2 / (ISA_R_J_KG_K * ISA_LAPSE_K_M))
    else:
        raise ValueError(f"planet: earth or mars, got {planet!r}")
    return float(p) if p.ndim == 0 else p


class Barometer:
    """One barometric altimeter over one flight.

    Parameters
    ----------
    planet : {"earth", "mars"}
    noise_m : float
        White noise of each reading, 1 sigma, m.
    rate_hz : float
        Output rate; a reading is held until the next is due.
    rng : numpy.random.Generator
        The barometer's own stream (one standard normal per reading).
    """

    def __init__(self, planet: str, noise_m: float, rate_hz: float, rng: np.random.Generator):
        pressure_altitude_m(planet, ISA_P0_PA if planet == "earth" else MARS_P0_PA)  # checks the planet
        self.planet = planet
        self.noise_m = float(noise_m)
        self.period_s = 1.0 / float(rate_hz)
        self.rng = rng
        self.site_pressure_altitude_m = math.nan
        self._next_s = -math.inf
        self._h = math.nan  # the held reading without its bias

    def set_site(self, pressure_pa: float, height_above_site_m: float) -> None:
        """Set the landing site's reference from a pressure the aircraft sees ``height_above_site_m`` above it."""
        self.site_pressure_altitude_m = pressure_altitude_m(self.planet, pressure_pa) - float(height_above_site_m)

    @property
    def reference_pressure_pa(self) -> float:
        """p_ref: the standard atmosphere's pressure at the landing site's ground, Pa."""
        return standard_pressure_pa(self.planet, self.site_pressure_altitude_m)

    def height_m(self, time_s: float, pressure_pa: float, bias_m: float = 0.0) -> float:
        """The reading at ``time_s`` (a new one when the last is ``1 / rate_hz`` old, else the last held): height
        above the landing site, m, reading ``bias_m`` high."""
        if time_s + 1e-9 >= self._next_s:
            noise = self.noise_m * float(self.rng.standard_normal())
            self._h = pressure_altitude_m(self.planet, pressure_pa) - self.site_pressure_altitude_m + noise
            self._next_s = time_s + self.period_s if math.isinf(self._next_s) else self._next_s + self.period_s
            if self._next_s <= time_s:  # a reader that skipped readings starts a new schedule
                self._next_s = time_s + self.period_s
        return self._h + float(bias_m)
