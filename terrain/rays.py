"""Ray casting against a scene: one interface, backends chosen by name.

- ``"embree"`` (:class:`terrain.ray_embree.EmbreeCaster`, the default): Intel Embree in float32, each hit
  refined in float64 on its triangle.
- ``"fcl"`` (:class:`terrain.ray_fcl.FCLCaster`): python-fcl's BVH collision of ray segments, exact in
  float64; the independent cross-check.

Both are :class:`terrain.ray_base.Caster` subclasses, with the same public methods (``cast``, ``occluded``,
``distance_down``) and attributes; both return :class:`RayHits` and satisfy the radar package's ray
protocol (``radar.geometry``). A terrain Scene has one caster, of its ``ray_backend``
(:attr:`terrain.scene.Scene.caster`), which its truth queries use; :func:`RayCaster` hands that one back
for the scene's own backend instead of building a second acceleration structure.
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


def RayCaster(scene, backend: str | None = None) -> Caster:  # the name callers have always constructed
    """The ray caster of ``backend`` for a terrain Scene or a trimesh.Trimesh.

    For a Scene and its own ``ray_backend`` (``backend`` None or the same name) this is the scene's one
    caster, ``scene.caster``, the one its truth queries use; another backend, or a plain mesh, gets a new
    caster (of ``DEFAULT_BACKEND`` when ``backend`` is None). A plain mesh gets material and object id 0 on
    every triangle.
    """
    own = getattr(scene, "ray_backend", None)
    if own is not None and backend in (None, own):
        return scene.caster
    return new_caster(scene, DEFAULT_BACKEND if backend is None else backend)
