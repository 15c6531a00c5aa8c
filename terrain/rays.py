"""Ray casting against a scene: one interface, backends chosen by name.

- ``"embree"`` (:class:`terrain.ray_embree.EmbreeCaster`, the default): Intel Embree in float32, each hit
  refined in float64 on its triangle.
- ``"fcl"`` (:class:`terrain.ray_fcl.FCLCaster`): python-fcl's BVH collision of ray segments, exact in
  float64; the independent cross-check.

Both are :class:`terrain.ray_base.Caster` subclasses, with the same public methods (``cast``, ``occluded``,
``distance_down``) and attributes; both return :class:`RayHits` and satisfy the radar package's ray
protocol (``radar.geometry``).
"""

from __future__ import annotations

from terrain.errors import TerrainError
from terrain.ray_base import Caster, RayHits, moller_trumbore
from terrain.ray_embree import EmbreeCaster
from terrain.ray_fcl import FCLCaster

__all__ = ["BACKENDS", "CASTERS", "DEFAULT_BACKEND", "Caster", "EmbreeCaster", "FCLCaster", "RayCaster", "RayHits",
           "check_backend", "moller_trumbore", "new_caster"]

#: backend name -> caster class
CASTERS: dict[str, type[Caster]] = {"embree": EmbreeCaster, "fcl": FCLCaster}
BACKENDS = tuple(CASTERS)
DEFAULT_BACKEND = "embree"


def check_backend(name, field: str = "backend") -> str:
    """``name`` when it names a backend; otherwise a :class:`TerrainError` naming ``field``."""
    if not isinstance(name, str) or name not in CASTERS:
        raise TerrainError(f"{field}: must be one of {BACKENDS}, got {name!r}")
    return name


def new_caster(scene, backend: str = DEFAULT_BACKEND) -> Caster:
    """A new caster of ``backend`` on a terrain Scene or a trimesh.Trimesh, with its own acceleration
    structure (what a Scene builds its one caster with)."""
    return CASTERS[check_backend(backend)](scene)


def RayCaster(scene, backend: str = DEFAULT_BACKEND) -> Caster:  # the name callers have always constructed
    """A ray caster of ``backend`` for a terrain Scene or a trimesh.Trimesh (a plain mesh gets material and
    object id 0 on every triangle)."""
    return new_caster(scene, backend)
