"""Propagation loss in the Martian atmosphere: the clear-air CO2 absorption and a dust storm's attenuation.

Clear air. Mars's thin CO2 atmosphere (about 600 Pa at the surface) absorbs negligibly at the radar bands
of the presets (C to Ka-band): the JPL Mars propagation handbook (C. Ho, N. Golshan, A. Kliore, *Radio
Wave Propagation Handbook for Communication on and Around Mars*, JPL Publication 02-5, 2002) finds the
gaseous absorption far below a tenth of a dB; it is taken as zero (:data:`CLEAR_AIR_DB`).

Dust. The same handbook puts a large dust storm's attenuation at Ka-band (32 GHz) at about 3 dB; dust
particles are small against the wavelength, so the absorption is in the Rayleigh regime, proportional to
the frequency. :class:`DustStorm` spreads a one-way zenith loss ``zenith_db`` at 32 GHz (default 3 dB, a
large storm) uniformly over a dust layer from the ground to ``top_m`` (20 km by default: a stated
assumption; regional and global storms carry dust to tens of kilometres). A path of round-trip length
c tau from an antenna inside the layer loses alpha c tau dB, alpha = zenith_db (f / 32 GHz) / top_m; from
an antenna above it, the share of the path below the top (for a straight path, top / the antenna's height
above the path's scattering point).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError, check_number

#: Clear-air CO2 absorption on Mars, dB: negligible (module docstring).
CLEAR_AIR_DB = 0.0
#: The frequency the storm's zenith loss refers to: Ka-band, Hz.
KA_BAND_HZ = 32e9
#: One-way zenith attenuation of a large dust storm at Ka-band, dB (JPL Publication 02-5).
LARGE_STORM_ZENITH_DB = 3.0


@dataclass(frozen=True)
class DustStorm:
    """A dust layer of uniform loading from the ground to ``top_m``.

    Parameters
    ----------
    zenith_db : float
        One-way attenuation straight up through the whole layer at 32 GHz, dB (> 0).
    top_m : float
        Height of the layer's top above the ground, m (> 0).
    """

    zenith_db: float = LARGE_STORM_ZENITH_DB
    top_m: float = 20_000.0

    def __post_init__(self) -> None:
        check_number("dust_zenith_db", self.zenith_db, positive=True)
        check_number("dust_top_m", self.top_m, positive=True)

    def specific_db_per_m(self, carrier_hz: float) -> float:
        """One-way specific attenuation alpha inside the layer at ``carrier_hz``, dB/m."""
        if not (math.isfinite(carrier_hz) and carrier_hz > 0):
            raise ConfigError(f"carrier_hz: must be a positive frequency, got {carrier_hz!r}")
        return self.zenith_db * (carrier_hz / KA_BAND_HZ) / self.top_m

    def zenith_db_at(self, carrier_hz: float) -> float:
        """One-way zenith loss through the whole layer at ``carrier_hz``, dB."""
        return self.specific_db_per_m(carrier_hz) * self.top_m

    def path_loss_db(self, carrier_hz: float, round_trip_m, height_m=None):
        """Loss of paths of round-trip length ``round_trip_m`` from an antenna ``height_m`` above their
        scattering points (None or NaN: inside the layer), dB; arrays broadcast."""
        length = np.asarray(round_trip_m, dtype=float)
        inside = 1.0
        if height_m is not None:
            h = np.asarray(height_m, dtype=float)
            with np.errstate(divide="ignore", invalid="ignore"):
                inside = np.where(np.isfinite(h) & (h > self.top_m), self.top_m / h, 1.0)
        return self.specific_db_per_m(carrier_hz) * length * inside

    def apply(self, paths, carrier_hz: float, antenna_m):
        """``paths`` (a radar.paths.PathSet) with the storm's two-way loss on their amplitudes: their
        round-trip length c tau from the antenna at ``antenna_m`` (3,) scene frame, the height above each
        path's last scattering point (a path without one counts as inside the layer)."""
        if paths.n_paths == 0:
            return paths
        height = None
        if paths.point is not None:
            height = float(np.asarray(antenna_m, dtype=float)[2]) - paths.point[:, 2]
        loss = self.path_loss_db(carrier_hz, SPEED_OF_LIGHT_M_S * paths.delay_s, height)
        return dataclasses.replace(paths, amplitude=paths.amplitude * 10.0 ** (-loss / 20.0))
