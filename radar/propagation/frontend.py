"""The radar and its pose: transmitter and receive elements (:class:`RadarFrontEnd`), the aircraft's pose at
the frame's reference time (:class:`Pose`), the radar placed at the pose in the scene frame
(:func:`scene_radar`), and the antenna gains towards scene-frame vectors."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError
from radar.frames import NED_TO_ENU
from radar.numeric import matmul_rows
from radar.propagation._vec import _rows

#: (4 pi)^3 of the radar equation for an extended target, (4 pi)^2 of a reflection by the image method.
FOUR_PI_CUBED = (4.0 * math.pi) ** 3

FOUR_PI_SQUARED = (4.0 * math.pi) ** 2


@dataclass(frozen=True)
class RadarFrontEnd:
    """Transmitter and receive elements of the radar.

    Attributes
    ----------
    carrier_hz : float
    tx_power_w : float, W
    tx_pattern : pattern
        Object with ``gain_direction(directions_body (n, 3)) -> (n,)`` linear gain (:mod:`radar.antenna`).
    rx_patterns : pattern or sequence of patterns
        One for all elements, or one per element.
    rx_positions_m : (n_e, 3) float, metres, body frame
    tx_position_m : (3,) float, metres, body frame
    loss_db : float
        Total feeder/system loss L applied to every path, dB.
    """

    carrier_hz: float
    tx_power_w: float
    tx_pattern: object
    rx_patterns: object
    rx_positions_m: np.ndarray = field(default_factory=lambda: np.zeros((1, 3)))
    tx_position_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    loss_db: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.carrier_hz) and self.carrier_hz > 0):
            raise ConfigError(f"carrier_hz: must be positive, got {self.carrier_hz!r}")
        if not (math.isfinite(self.tx_power_w) and self.tx_power_w > 0):
            raise ConfigError(f"tx_power_w: must be positive, got {self.tx_power_w!r}")
        rx = np.atleast_2d(np.asarray(self.rx_positions_m, dtype=float))
        if rx.ndim != 2 or rx.shape[1] != 3 or not np.all(np.isfinite(rx)):
            raise ConfigError(f"rx_positions_m: need finite (n_elements, 3), got shape {rx.shape}")
        tx = np.asarray(self.tx_position_m, dtype=float).reshape(-1)
        if tx.shape != (3,) or not np.all(np.isfinite(tx)):
            raise ConfigError("tx_position_m: need a finite 3-vector")
        pats = self.rx_patterns
        pats = tuple(pats) if isinstance(pats, Sequence) else (pats,) * len(rx)
        if len(pats) != len(rx):
            raise ConfigError(f"rx_patterns: {len(pats)} patterns for {len(rx)} elements")
        for p in (self.tx_pattern, *pats):
            if not hasattr(p, "gain_direction"):
                raise ConfigError("tx_pattern/rx_patterns: need objects with gain_direction(directions)")
        if not math.isfinite(self.loss_db) or self.loss_db < 0:
            raise ConfigError(f"loss_db: must be >= 0, got {self.loss_db!r}")
        object.__setattr__(self, "rx_positions_m", rx)
        object.__setattr__(self, "tx_position_m", tx)
        object.__setattr__(self, "rx_patterns", pats)

    @property
    def n_elements(self) -> int:
        """The number of receive elements."""
        return len(self.rx_positions_m)

    @property
    def wavelength_m(self) -> float:
        """The carrier's wavelength, m."""
        return SPEED_OF_LIGHT_M_S / self.carrier_hz


@dataclass(frozen=True)
class Pose:
    """Aircraft pose at the frame's reference time.

    Attributes
    ----------
    position_m : (3,) float, metres, scene frame (ENU)
    body_to_scene : (3, 3) float
        Rotation taking body-frame (FRD) vectors to the scene frame; default level, heading north.
    velocity_m_s : (3,) float, m/s, scene frame
    angular_rate_rad_s : (3,) float, rad/s, body frame
    time_s : float
        The frame's time, s: what decorrelating materials' speckle depends on (:mod:`radar.propagation.texture`).
    """

    position_m: np.ndarray
    body_to_scene: np.ndarray = field(default_factory=lambda: NED_TO_ENU.copy())
    velocity_m_s: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_rate_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(3))
    time_s: float = 0.0

    def __post_init__(self) -> None:
        p = np.asarray(self.position_m, dtype=float).reshape(-1)
        r = np.asarray(self.body_to_scene, dtype=float)
        v = np.asarray(self.velocity_m_s, dtype=float).reshape(-1)
        w = np.asarray(self.angular_rate_rad_s, dtype=float).reshape(-1)
        if p.shape != (3,) or v.shape != (3,) or w.shape != (3,) or r.shape != (3, 3):
            raise ConfigError("pose: position, velocity, angular rate need 3 values, rotation 3 x 3")
        if not all(np.all(np.isfinite(a)) for a in (p, r, v, w)) or not math.isfinite(self.time_s):
            raise ConfigError("pose: non-finite values")
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0:
            raise ConfigError("pose.body_to_scene: not a proper rotation")
        for name, value in (("position_m", p), ("body_to_scene", r), ("velocity_m_s", v), ("angular_rate_rad_s", w)):
            object.__setattr__(self, name, value)


class SceneRadar(NamedTuple):
    """The radar of one frame in the scene frame (ENU, metres): what every path stage starts from.

    front : the RadarFrontEnd; tx (3,), rx (n_e, 3): the antennas' positions; v_tx (3,), v_rx (n_e, 3): their
    velocities (the aircraft's plus omega x r), m/s; rot (3, 3): body to scene; lam: the carrier's
    wavelength, m; loss: the linear system loss L.
    """

    front: RadarFrontEnd
    tx: np.ndarray
    rx: np.ndarray
    v_tx: np.ndarray
    v_rx: np.ndarray
    rot: np.ndarray
    lam: float
    loss: float


def scene_radar(front: RadarFrontEnd, pose: Pose) -> SceneRadar:
    """The front end at ``pose``: its antennas' positions and velocities in the scene frame."""
    rot = pose.body_to_scene
    tx = pose.position_m + rot @ front.tx_position_m
    rx = pose.position_m + front.rx_positions_m @ rot.T
    omega = rot @ pose.angular_rate_rad_s
    v_tx = pose.velocity_m_s + np.cross(omega, tx - pose.position_m)
    v_rx = pose.velocity_m_s + np.cross(omega, rx - pose.position_m)
    return SceneRadar(front, tx, rx, v_tx, v_rx, rot, front.wavelength_m, 10.0 ** (front.loss_db / 10.0))


def _gain(pattern, vec_scene, rot):
    """Gain of a pattern towards scene-frame vectors (n, 3): with the pattern's boresight turned into the
    scene frame where it offers that (``gain_rotated``), else the vectors rotated into the body frame."""
    rotated = getattr(pattern, "gain_rotated", None)
    if rotated is not None:
        return np.asarray(rotated(vec_scene, rot), dtype=float)
    return np.asarray(pattern.gain_direction(matmul_rows(vec_scene, rot)), dtype=float)


def _pattern_groups(front: RadarFrontEnd) -> tuple[tuple, np.ndarray]:
    """The distinct receive patterns (by identity) and each element's index among them, (n_e,) int."""
    distinct: list = []
    group = np.empty(front.n_elements, dtype=np.int64)
    for e, pat in enumerate(front.rx_patterns):
        for g, q in enumerate(distinct):
            if q is pat:
                group[e] = g
                break
        else:
            group[e] = len(distinct)
            distinct.append(pat)
    return tuple(distinct), group


def _rx_gain(front: RadarFrontEnd, element: np.ndarray, vec_scene: np.ndarray, rot) -> np.ndarray:
    """Receive gain of each (element, scene-frame vector) pair: one pattern evaluation per distinct
    pattern (an array's elements share one), not one per element."""
    distinct, group = _pattern_groups(front)
    if len(distinct) == 1:
        return _gain(distinct[0], vec_scene, rot)
    out = np.zeros(len(element))
    g_of = group[element]
    for g, pat in enumerate(distinct):
        sel = np.flatnonzero(g_of == g)
        if sel.size:
            out[sel] = _gain(pat, _rows(vec_scene, sel), rot)
    return out
