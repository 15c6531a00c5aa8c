"""Antenna patterns with sidelobes and a back lobe: a circular aperture and a tabulated pattern.

The patterns of :mod:`radar.antenna` (Gaussian, cos^n) fall monotonically to zero off boresight. A real
antenna has sidelobes and a back lobe, and at low altitude with a tilted boresight the nadir echo, entering
through a sidelobe, is strong enough to compete with the slant echo through the main lobe (it is what
defeats a slant correction). These patterns follow the interface of :mod:`radar.antenna` (``gain(psi)``,
``gain_direction``, ``gain_rotated``, ``peak_gain``, ``half_power_beamwidth_rad``,
``two_way_half_angle_rad``) and add ``support_half_angle_rad``, the angle beyond which the two-way gain is
negligible, for the footprint integral (a level search would stop at the first null).

Circular aperture of radius a, wavenumber k, u = k a sin(psi) (Silver, *Microwave Antenna Theory and
Design*, ch. 6; Balanis, *Antenna Theory*, sec. 12.8):

- ``uniform`` illumination: E(u) = 2 J1(u) / u; first sidelobe -17.6 dB, half power at u = 1.6163;
- ``tapered`` (parabolic, 1 - r^2): E(u) = 8 J2(u) / u^2; first sidelobe -24.6 dB, half power at u = 1.9944.

The radius is chosen so the full half-power beamwidth is the stated one: k a = u_half / sin(Phi / 2). The
gain is normalized so its peak is the stated gain G0 (the budget's tx/rx gain, its directivity): with the
stated gain and beamwidth of a Gaussian beam, the flat-plane echo integral of either aperture is within
0.3 dB of the Gaussian closed form (the Mars paper's eq. 10), while the sidelobes add the far-off echoes.
Behind the antenna (psi > pi/2) the gain is the back lobe, ``back_lobe_db`` below the peak.

A tabulated pattern (:func:`read_pattern_file`) is a CSV of ``off_boresight_deg, gain_db`` rows (a
measured or vendor pattern, circularly symmetric), interpolated linearly in dB, its maximum shifted to G0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import brentq
from scipy.special import jv

from radar.antenna import NADIR_BODY, _Pattern, _unit
from radar.errors import ConfigError

TAPERS = ("uniform", "tapered")


def _field(taper: str, u):
    """Normalized far field E(u) (E(0) = 1) of a circular aperture's illumination."""
    u = np.asarray(u, dtype=float)
    small = np.abs(u) < 1e-6
    us = np.where(small, 1.0, u)
    if taper == "uniform":
        e = 2.0 * jv(1, us) / us
    else:
        e = 8.0 * jv(2, us) / us**2
    return np.where(small, 1.0, e)


def _half_power_u(taper: str) -> float:
    return brentq(lambda u: float(_field(taper, u)) ** 2 - 0.5, 0.5, 3.5, xtol=1e-14)


_U_HALF = {t: _half_power_u(t) for t in TAPERS}


@dataclass(frozen=True)
class CircularAperture(_Pattern):
    """Far-field power pattern of a circular aperture with sidelobes and a back lobe.

    Parameters
    ----------
    peak_gain_dbi : float
        Boresight gain G0, dBi.
    beamwidth_rad : float
        Full half-power (-3 dB one-way) beamwidth Phi, radians, in (0, pi/2).
    taper : {"uniform", "tapered"}
        Illumination: uniform (sidelobes -17.6 dB) or parabolic 1 - r^2 (sidelobes -24.6 dB).
    back_lobe_db : float
        Gain behind the antenna (psi > pi/2) relative to the peak, dB (negative).
    boresight : (3,) float
        Boresight in the body frame; default body +z.
    """

    peak_gain_dbi: float
    beamwidth_rad: float
    taper: str = "uniform"
    back_lobe_db: float = -30.0
    boresight: tuple[float, float, float] = NADIR_BODY

    def __post_init__(self) -> None:
        if not math.isfinite(self.peak_gain_dbi):
            raise ConfigError(f"peak_gain_dbi: must be finite, got {self.peak_gain_dbi!r}")
        if not (math.isfinite(self.beamwidth_rad) and 0 < self.beamwidth_rad < math.pi / 2):
            raise ConfigError(f"beamwidth_rad: must be in (0, pi/2) for an aperture, got {self.beamwidth_rad!r}")
        if self.taper not in TAPERS:
            raise ConfigError(f"taper: must be one of {', '.join(TAPERS)}, got {self.taper!r}")
        if not (math.isfinite(self.back_lobe_db) and self.back_lobe_db < 0):
            raise ConfigError(f"back_lobe_db: must be a negative number of dB, got {self.back_lobe_db!r}")
        object.__setattr__(self, "boresight", tuple(_unit("boresight", self.boresight)))

    @property
    def peak_gain(self) -> float:
        return 10.0 ** (self.peak_gain_dbi / 10.0)

    @property
    def ka(self) -> float:
        """k a of the aperture whose half-power beamwidth is ``beamwidth_rad``."""
        return _U_HALF[self.taper] / math.sin(self.beamwidth_rad / 2.0)

    def gain(self, off_boresight) -> np.ndarray:
        """Linear power gain at ``off_boresight`` (any shape, radians); same shape, float."""
        psi = np.abs(np.asarray(off_boresight, dtype=float))
        e = _field(self.taper, self.ka * np.sin(np.minimum(psi, math.pi / 2)))
        back = 10.0 ** (self.back_lobe_db / 10.0)
        return self.peak_gain * np.where(psi <= math.pi / 2, e * e, back)

    @property
    def half_power_beamwidth_rad(self) -> float:
        return self.beamwidth_rad

    @property
    def support_half_angle_rad(self) -> float:
        """The whole front hemisphere: the sidelobes reach it."""
        return math.pi / 2

    @property
    def directivity(self) -> float:
        """4 pi / integral of the normalized power pattern over the sphere (linear): what the aperture's
        shape alone gives, about (k a)^2 times the taper efficiency."""
        psi = np.linspace(0.0, math.pi, 200_001)
        g = self.gain(psi) / self.peak_gain
        return 4.0 * math.pi / (2.0 * math.pi * np.trapezoid(g * np.sin(psi), psi))


@dataclass(frozen=True)
class TabulatedPattern(_Pattern):
    """A circularly symmetric pattern from a table of (off-boresight angle, relative gain in dB).

    Linear interpolation in dB between the rows; beyond the last angle, the last row's gain. The table's
    maximum is shifted to ``peak_gain_dbi``.

    Parameters
    ----------
    angles_rad : tuple of float
        Off-boresight angles, radians, strictly increasing from 0 to at most pi.
    gains_db : tuple of float
        Gain at those angles, dB (any reference: only the differences matter).
    peak_gain_dbi : float
        The table's maximum becomes this gain, dBi.
    boresight : (3,) float
        Boresight in the body frame; default body +z.
    """

    angles_rad: tuple[float, ...]
    gains_db: tuple[float, ...]
    peak_gain_dbi: float
    boresight: tuple[float, float, float] = NADIR_BODY

    def __post_init__(self) -> None:
        a = np.asarray(self.angles_rad, dtype=float)
        g = np.asarray(self.gains_db, dtype=float)
        if a.ndim != 1 or a.size < 2 or a.shape != g.shape:
            raise ConfigError("angles_rad, gains_db: need two or more rows of the same length")
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(g))):
            raise ConfigError("angles_rad, gains_db: must be finite")
        if a[0] != 0.0 or a[-1] > math.pi + 1e-12 or np.any(np.diff(a) <= 0):
            raise ConfigError("angles_rad: must start at 0 (boresight), increase strictly and stay within 180 deg")
        if not math.isfinite(self.peak_gain_dbi):
            raise ConfigError(f"peak_gain_dbi: must be finite, got {self.peak_gain_dbi!r}")
        object.__setattr__(self, "angles_rad", tuple(float(x) for x in a))
        object.__setattr__(self, "gains_db", tuple(float(x - g.max()) for x in g))
        object.__setattr__(self, "boresight", tuple(_unit("boresight", self.boresight)))

    @property
    def peak_gain(self) -> float:
        return 10.0 ** (self.peak_gain_dbi / 10.0)

    def gain(self, off_boresight) -> np.ndarray:
        psi = np.abs(np.asarray(off_boresight, dtype=float))
        db = np.interp(psi, self.angles_rad, self.gains_db)
        return self.peak_gain * 10.0 ** (db / 10.0)

    @property
    def support_half_angle_rad(self) -> float:
        return math.pi / 2


def read_pattern_file(path, peak_gain_dbi: float, boresight=NADIR_BODY) -> TabulatedPattern:
    """A :class:`TabulatedPattern` from a CSV file of ``off_boresight_deg, gain_db`` rows (a header line and
    ``#`` comments allowed). Raises ConfigError naming the file, the line and the reason."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as err:
        raise ConfigError(f"pattern_file: cannot read {p.name}: {err.strerror}") from None
    angles, gains, header = [], [], False
    for n, line in enumerate(text.splitlines(), start=1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        cells = [c.strip() for c in line.split(",")]
        try:
            a, g = float(cells[0]), float(cells[1])
        except (ValueError, IndexError):
            if not angles and not header:
                header = True  # a header line before the first row
                continue
            raise ConfigError(f"pattern_file: {p.name} line {n}: need 'off_boresight_deg, gain_db', "
                              f"got {line!r}") from None
        angles.append(math.radians(a))
        gains.append(g)
    try:
        return TabulatedPattern(tuple(angles), tuple(gains), peak_gain_dbi, boresight)
    except ConfigError as err:
        raise ConfigError(f"pattern_file: {p.name}: {err}") from None
