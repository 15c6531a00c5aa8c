"""Antenna power patterns: a Gaussian pencil beam, a cos^n pattern and an isotropic element.

Every pattern is a frozen dataclass with

- ``gain(off_boresight_rad)``: linear power gain (not dB) at the angle psi from boresight, vectorized over
  any array shape;
- ``gain_direction(directions)``: the same for direction vectors in the body frame (x forward, y right,
  z down, docs/conventions.md); the boresight is body +z (nadir in level flight) unless the pattern says
  otherwise;
- ``peak_gain`` (linear) and ``half_power_beamwidth_rad`` (the full -3 dB one-way beamwidth).

Helpers give the half-power (-3 dB one-way) beamwidth and the -3 dB *two-way* beam half-angle of any
pattern (where G_t G_r = G^2 falls to half its peak, i.e. G to -1.5 dB): the latter defines the beam of the
``nearest_in_beam_m`` truth (docs/conventions.md).

Gain and beamwidth. A pattern of solid angle Omega_A has directivity D = 4 pi / Omega_A. For a Gaussian
beam G0 exp(-4 ln 2 psi^2 / Phi^2) (small angles) Omega_A = pi Phi^2 / (4 ln 2), so D = 16 ln 2 / Phi^2
(:func:`gaussian_gain_from_beamwidth`); Kraus's approximation D = 4 pi / (Phi_E Phi_H) (= 41 253 / Phi_deg^2
for a circular beam, :func:`kraus_gain_from_beamwidth`) is 0.57 dB higher. For the Mars paper's Table II,
a 5.1 deg beam gives 32.0 dBi by Kraus and 31.5 dBi as a Gaussian beam, so the printed 32 dBi and 5.1 deg
are consistent in Kraus's sense. The presets use the papers' gain and beamwidth as printed (the peak gain
of :class:`GaussianBeam` is a free parameter, not tied to its beamwidth); the 0.5 dB is a stated modelling
choice, not an error of the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from radar.errors import ConfigError
from radar.numeric import matmul_rows

_FOUR_LN2 = 4.0 * math.log(2.0)
NADIR_BODY = (0.0, 0.0, 1.0)


def _unit(name: str, v) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) == 0:
        raise ConfigError(f"{name}: must be a finite non-zero 3-vector, got {v!r}")
    return a / np.linalg.norm(a)


def off_boresight_rad(directions, boresight=NADIR_BODY) -> np.ndarray:
    """Angle between direction vectors and the boresight.

    Parameters
    ----------
    directions : (..., 3) float
        Direction vectors in the body frame (any length but zero).
    boresight : (3,) float
        Boresight direction in the body frame; default body +z (nadir in level flight).

    Returns
    -------
    (...,) float, radians in [0, pi]
    """
    d = np.asarray(directions, dtype=float)
    b = np.asarray(boresight, dtype=float)
    b = b / np.linalg.norm(b)
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    # arctan2 of |d x b| and d.b keeps precision near boresight (arccos loses it); written out per
    # component, which is several times faster than np.cross and np.linalg.norm on (n, 3) rows
    dot = x * b[0] + y * b[1] + z * b[2]
    cx = y * b[2] - z * b[1]
    cy = z * b[0] - x * b[2]
    cz = x * b[1] - y * b[0]
    return np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz), dot)


class _Pattern:
    """Shared methods; subclasses define ``gain(psi)``, ``peak_gain`` and ``boresight``."""

    boresight: tuple[float, float, float]

    def gain_direction(self, directions) -> np.ndarray:
        """Linear power gain towards body-frame directions ``(..., 3)``; returns ``(...,)`` float."""
        return self.gain(off_boresight_rad(directions, self.boresight))

    def gain_rotated(self, directions, body_to_scene) -> np.ndarray:
        """``gain_direction(directions @ body_to_scene)`` for scene-frame ``directions`` (..., 3): the gain
        depends on the angle to the boresight only, so the boresight is turned into the scene frame
        instead of every direction into the body frame. A subclass with a gain_direction of its own (a
        pattern that is not circular) gets its directions rotated."""
        rot = np.asarray(body_to_scene, dtype=float)
        if type(self).gain_direction is not _Pattern.gain_direction:
            return self.gain_direction(matmul_rows(directions, rot))
        return self.gain(off_boresight_rad(directions, rot @ self.boresight))

    def gain_db(self, off_boresight):
        return 10.0 * np.log10(np.maximum(self.gain(off_boresight), 1e-300))

    @property
    def half_power_beamwidth_rad(self) -> float:
        return half_power_beamwidth_rad(self)

    @property
    def two_way_half_angle_rad(self) -> float:
        return two_way_half_angle_rad(self)


@dataclass(frozen=True)
class GaussianBeam(_Pattern):
    """Gaussian pencil beam G(psi) = G0 exp(-4 ln 2 psi^2 / Phi^2), zero behind the antenna (psi > pi/2).

    Parameters
    ----------
    peak_gain_dbi : float
        Boresight gain G0, dBi (free: not derived from the beamwidth, see the module docstring).
    beamwidth_rad : float
        Full half-power (-3 dB one-way) beamwidth Phi, radians: G(Phi/2) = G0/2.
    boresight : (3,) float
        Boresight in the body frame; default body +z.
    """

    peak_gain_dbi: float
    beamwidth_rad: float
    boresight: tuple[float, float, float] = NADIR_BODY

    def __post_init__(self) -> None:
        if not math.isfinite(self.peak_gain_dbi):
            raise ConfigError(f"peak_gain_dbi: must be finite, got {self.peak_gain_dbi!r}")
        if not (math.isfinite(self.beamwidth_rad) and 0 < self.beamwidth_rad < math.pi):
            raise ConfigError(f"beamwidth_rad: must be in (0, pi), got {self.beamwidth_rad!r}")
        object.__setattr__(self, "boresight", tuple(_unit("boresight", self.boresight)))

    @property
    def peak_gain(self) -> float:
        return 10.0 ** (self.peak_gain_dbi / 10.0)

    def gain(self, off_boresight) -> np.ndarray:
        """Linear power gain at ``off_boresight`` (any shape, radians); same shape, float."""
        psi = np.abs(np.asarray(off_boresight, dtype=float))
        g = self.peak_gain * np.exp(-_FOUR_LN2 * (psi / self.beamwidth_rad) ** 2)
        return np.where(psi <= math.pi / 2, g, 0.0)

    @property
    def half_power_beamwidth_rad(self) -> float:
        return self.beamwidth_rad

    @property
    def two_way_half_angle_rad(self) -> float:
        """G(psi)^2 = G0^2/2 at psi = Phi / (2 sqrt 2)."""
        return self.beamwidth_rad / (2.0 * math.sqrt(2.0))

    @classmethod
    def from_beamwidth(cls, beamwidth_rad: float, boresight=NADIR_BODY) -> GaussianBeam:
        """The Gaussian beam whose peak gain is its directivity 16 ln 2 / Phi^2."""
        g = gaussian_gain_from_beamwidth(beamwidth_rad)
        return cls(10.0 * math.log10(g), beamwidth_rad, boresight)


@dataclass(frozen=True)
class CosinePowerPattern(_Pattern):
    """G(psi) = G0 cos^n(psi) in front of the antenna (psi < pi/2), zero behind.

    Parameters
    ----------
    exponent : float
        n > 0. The half-power half-angle is arccos(2^(-1/n)).
    peak_gain_dbi : float, optional
        G0, dBi. Default: the directivity 2 (n + 1) of a pattern radiating into the front hemisphere only.
    boresight : (3,) float
        Boresight in the body frame; default body +z.
    """

    exponent: float
    peak_gain_dbi: float | None = None
    boresight: tuple[float, float, float] = NADIR_BODY

    def __post_init__(self) -> None:
        if not (math.isfinite(self.exponent) and self.exponent > 0):
            raise ConfigError(f"exponent: must be a finite positive number, got {self.exponent!r}")
        if self.peak_gain_dbi is not None and not math.isfinite(self.peak_gain_dbi):
            raise ConfigError(f"peak_gain_dbi: must be finite, got {self.peak_gain_dbi!r}")
        object.__setattr__(self, "boresight", tuple(_unit("boresight", self.boresight)))

    @property
    def peak_gain(self) -> float:
        if self.peak_gain_dbi is None:
            return 2.0 * (self.exponent + 1.0)
        return 10.0 ** (self.peak_gain_dbi / 10.0)

    def gain(self, off_boresight) -> np.ndarray:
        psi = np.abs(np.asarray(off_boresight, dtype=float))
        c = np.clip(np.cos(psi), 0.0, None)
        return np.where(psi < math.pi / 2, self.peak_gain * c**self.exponent, 0.0)

    def _gain_towards(self, directions, boresight) -> np.ndarray:
        # cos(psi) is d . b / |d| itself: no angle to take and no cosine of it
        d = np.asarray(directions, dtype=float)
        b = np.asarray(boresight, dtype=float)
        x, y, z = d[..., 0], d[..., 1], d[..., 2]
        c = x * b[0] + y * b[1] + z * b[2]
        c /= np.sqrt(x * x + y * y + z * z)
        front = c > 0.0
        return np.where(front, self.peak_gain * np.where(front, c, 0.0) ** self.exponent, 0.0)

    def gain_direction(self, directions) -> np.ndarray:
        return self._gain_towards(directions, self.boresight)

    def gain_rotated(self, directions, body_to_scene) -> np.ndarray:
        return self._gain_towards(directions, np.asarray(body_to_scene, dtype=float) @ self.boresight)

    @property
    def half_power_beamwidth_rad(self) -> float:
        return 2.0 * math.acos(2.0 ** (-1.0 / self.exponent))

    @property
    def two_way_half_angle_rad(self) -> float:
        return math.acos(2.0 ** (-0.5 / self.exponent))

    @classmethod
    def from_beamwidth(cls, beamwidth_rad: float, peak_gain_dbi: float | None = None, boresight=NADIR_BODY):
        """The cos^n pattern with full half-power beamwidth ``beamwidth_rad``: n = -ln 2 / ln cos(Phi/2)."""
        if not (0 < beamwidth_rad < math.pi):
            raise ConfigError(f"beamwidth_rad: must be in (0, pi), got {beamwidth_rad!r}")
        n = -math.log(2.0) / math.log(math.cos(beamwidth_rad / 2))
        return cls(n, peak_gain_dbi, boresight)


@dataclass(frozen=True)
class IsotropicElement(_Pattern):
    """Constant gain in every direction (default 0 dBi). It has no half-power beamwidth (returns 2 pi)."""

    peak_gain_dbi: float = 0.0
    boresight: tuple[float, float, float] = NADIR_BODY

    @property
    def peak_gain(self) -> float:
        return 10.0 ** (self.peak_gain_dbi / 10.0)

    def gain(self, off_boresight) -> np.ndarray:
        return np.full(np.shape(off_boresight), self.peak_gain, dtype=float)

    @property
    def half_power_beamwidth_rad(self) -> float:
        return 2.0 * math.pi

    @property
    def two_way_half_angle_rad(self) -> float:
        return math.pi


def level_angle_rad(pattern, fraction: float) -> float:
    """Smallest off-boresight angle psi in (0, pi] where ``pattern.gain(psi) = fraction * pattern.gain(0)``.

    Found on a 4097-point grid, then refined by Brent's method; pi if the gain never falls that low (an
    isotropic element). Any object with a vectorized ``gain(psi)`` will do.
    """
    g0 = float(pattern.gain(0.0))
    f = lambda psi: float(pattern.gain(psi)) - fraction * g0  # noqa: E731
    grid = np.linspace(0.0, math.pi, 4097)
    vals = pattern.gain(grid) - fraction * g0
    below = np.nonzero(vals < 0)[0]
    if below.size == 0:
        return math.pi
    i = int(below[0])
    return brentq(f, grid[i - 1], grid[i], xtol=1e-13)


def half_power_beamwidth_rad(pattern) -> float:
    """Full -3 dB one-way beamwidth of a rotationally symmetric pattern, radians (2 pi if none)."""
    return 2.0 * level_angle_rad(pattern, 0.5)


def two_way_half_angle_rad(pattern, rx_pattern=None, level_db: float | None = None) -> float:
    """Half-angle psi where the two-way gain G_t G_r falls ``level_db`` below its boresight value, radians
    (default None: to exactly half).

    With ``rx_pattern`` None the same pattern transmits and receives: G(psi) = G0 10^(-level_db / 20)
    (-1.5 dB one way for the default). The -3 dB cone is the beam of the ``nearest_in_beam_m`` truth
    (docs/conventions.md); a scenario may widen it to the reach of its detector.
    """
    if level_db is None:
        fraction = 0.5
    elif not (isinstance(level_db, (int, float)) and math.isfinite(level_db) and level_db > 0):
        raise ConfigError(f"level_db: must be a positive number of dB, got {level_db!r}")
    else:
        fraction = 10.0 ** (-level_db / 10.0)
    if rx_pattern is None:
        return level_angle_rad(pattern, math.sqrt(fraction))

    class _Product:
        def gain(self, psi):
            return pattern.gain(psi) * rx_pattern.gain(psi)

    return level_angle_rad(_Product(), fraction)


def gaussian_gain_from_beamwidth(beamwidth_rad: float) -> float:
    """Directivity of a Gaussian beam of full half-power width Phi: 16 ln 2 / Phi^2 (small-angle), linear."""
    return 4.0 * _FOUR_LN2 / beamwidth_rad**2


def gaussian_beamwidth_from_gain(gain: float) -> float:
    """Inverse of :func:`gaussian_gain_from_beamwidth`: Phi = sqrt(16 ln 2 / G), radians (G linear)."""
    return math.sqrt(4.0 * _FOUR_LN2 / gain)


def kraus_gain_from_beamwidth(beamwidth_e_rad: float, beamwidth_h_rad: float | None = None) -> float:
    """Kraus's approximation D = 4 pi / (Phi_E Phi_H), linear (41 253 / Phi_deg^2 for a circular beam)."""
    h = beamwidth_e_rad if beamwidth_h_rad is None else beamwidth_h_rad
    return 4.0 * math.pi / (beamwidth_e_rad * h)
