"""The geometry protocol: how the radar package sees a scene without depending on a mesh library.

Any object with these two methods will do: the ray casters of ``terrain.rays`` or an analytic test scene.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np


class RayHits(Protocol):
    """First hits of a batch of n rays.

    Attributes
    ----------
    distance : (n,) float, metres
        Distance along the (unit) ray direction to the first hit; ``inf`` on a miss.
    point : (n, 3) float, metres
        Hit point in the scene frame (NaN on a miss).
    normal : (n, 3) float
        Unit surface normal at the hit, facing the ray's origin (NaN on a miss).
    triangle : (n,) int
        Index of the hit triangle; -1 on a miss.
    material : (n,) int
        Material id of the hit triangle; -1 on a miss.

    A scene may also give ``object`` : (n,) int, the scene object of the hit (-1 on a miss); propagation
    copies it into ``PathSet.object_id`` when present (``terrain.rays`` does), -1 otherwise.
    """

    distance: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    triangle: np.ndarray
    material: np.ndarray


class RayScene(Protocol):
    """What the radar package needs of a scene."""

    def cast(self, origins: np.ndarray, directions: np.ndarray) -> RayHits:
        """First hit of each ray. origins : (n, 3) float, metres; directions : (n, 3) float, unit."""
        ...

    def occluded(self, origins: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """(n,) bool: True where the open segment origin -> target crosses a surface."""
        ...
