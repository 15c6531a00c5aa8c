"""The project's rotations, once: body (FRD), local North-East-Down and the East-North-Up scene.

Aerospace z-y-x Euler angles (docs/conventions.md): yaw from North towards East, pitch nose-up positive,
roll right-wing-down positive. ``body_to_ned`` is Rz(yaw) Ry(pitch) Rx(roll); the scene is ENU, so
``body_to_scene`` is ``NED_TO_ENU @ body_to_ned``. ``NED_TO_ENU`` is its own inverse (x and y swapped, z
negated). The radar frame is the body frame turned by the radar's mount; an altimeter looks along +z.

Every package may import this module (it depends on numpy alone); terrain takes rotation matrices, never
angles.
"""

from __future__ import annotations

import math

import numpy as np

#: (3, 3) rotation from NED to ENU axes (x_enu = y_ned, y_enu = x_ned, z_enu = -z_ned); it is also ENU -> NED.
NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
NED_TO_ENU.setflags(write=False)


def body_to_ned(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """(3, 3) rotation taking body (FRD) vectors to local NED: Rz(yaw) Ry(pitch) Rx(roll), in closed form."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def body_to_scene(roll_rad: float = 0.0, pitch_rad: float = 0.0, yaw_rad: float = 0.0) -> np.ndarray:
    """(3, 3) rotation taking body (FRD) vectors to the ENU scene: ``NED_TO_ENU @ body_to_ned``.

    Level flight heading North (all angles 0) gives ``NED_TO_ENU`` itself: body +x North, +z down."""
    return NED_TO_ENU @ body_to_ned(roll_rad, pitch_rad, yaw_rad)


def euler_from_body_to_ned(r: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) in radians of a body-to-NED rotation, the inverse of :func:`body_to_ned`; yaw in
    (-pi, pi], pitch in [-pi/2, pi/2]."""
    pitch = -math.asin(max(-1.0, min(1.0, r[2, 0])))
    roll = math.atan2(r[2, 1], r[2, 2])
    yaw = math.atan2(r[1, 0], r[0, 0])
    return roll, pitch, yaw


def true_nadir_body(rotation: np.ndarray) -> np.ndarray:
    """(3,) unit vector in the body (or radar) frame of ``rotation`` (that frame -> scene) pointing straight
    down in the scene."""
    return np.asarray(rotation, dtype=float).T @ np.array([0.0, 0.0, -1.0])
