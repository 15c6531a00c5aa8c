"""The aircraft's body in the recording: a mesh of boxes in the body frame (FRD: x forward, y right, z down) sized
from the airframe's box (length, span, height; the collision box of flightsim.runner), a multirotor as a hub,
two crossed arms and four rotor discs, a fixed wing or glider as a fuselage, a wing, a tail plane and a fin."""

from __future__ import annotations

import numpy as np

# the 8 corners of the unit cube (-1..1) and its 12 outward triangles
_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
_FACES = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7],
                   [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]], dtype=np.uint32)


def _boxes(centres: np.ndarray, halves: np.ndarray, yaw_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(8 B, 3) vertices and (12 B, 3) faces of B boxes, each turned by its yaw about body z."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    rot = np.zeros((len(yaw_rad), 3, 3))
    rot[:, 0, 0], rot[:, 0, 1], rot[:, 1, 0], rot[:, 1, 1], rot[:, 2, 2] = c, -s, s, c, 1.0
    local = _CORNERS[None] * halves[:, None, :]  # (B, 8, 3)
    verts = np.einsum("bij,bkj->bki", rot, local) + centres[:, None, :]
    faces = _FACES[None] + (8 * np.arange(len(centres), dtype=np.uint32))[:, None, None]
    return verts.reshape(-1, 3), faces.reshape(-1, 3)


def body_mesh(kind: str, box_m) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) float32 body frame, triangles (m, 3) uint32) of an airframe of ``kind`` ("multirotor",
    "fixed_wing", "glider") whose box is ``box_m`` (length, span, height) metres."""
    length, span, height = (float(v) for v in box_m)
    if kind == "multirotor":
        size = max(length, span)
        arm = 0.5 * size / np.sqrt(2.0)  # rotor centres on the diagonals, at the box's corners
        rotors = np.array([[arm, arm], [-arm, -arm], [arm, -arm], [-arm, arm]])
        centres = np.vstack([np.zeros((3, 3)), np.column_stack([rotors, np.full(4, -0.3 * height)])])
        halves = np.array([[0.15 * size, 0.15 * size, 0.4 * height], [0.5 * size, 0.02 * size, 0.1 * height],
                           [0.5 * size, 0.02 * size, 0.1 * height]] + [[0.14 * size, 0.14 * size, 0.03 * height]] * 4)
        yaw = np.array([0.0, np.pi / 4, -np.pi / 4, 0.0, np.pi / 4, 0.0, np.pi / 4])
    else:
        chord = 0.2 * length
        centres = np.array([[0.0, 0.0, 0.0], [0.1 * length, 0.0, -0.2 * height], [-0.42 * length, 0.0, -0.2 * height],
                            [-0.42 * length, 0.0, -0.9 * height]])
        halves = np.array([[0.5 * length, 0.05 * length, 0.5 * height], [0.5 * chord, 0.5 * span, 0.06 * height],
                           [0.4 * chord, 0.18 * span, 0.04 * height], [0.4 * chord, 0.01 * span, 0.5 * height]])
        yaw = np.zeros(4)
    verts, faces = _boxes(centres, halves, yaw)
    return verts.astype(np.float32), faces
