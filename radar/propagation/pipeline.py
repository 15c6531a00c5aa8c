"""One frame of the propagation stage, :func:`propagate`: the physical steps one after the other, each a
function of its own module (:mod:`radar.propagation`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from radar.errors import ConfigError
from radar.paths import PathSet
from radar.propagation._parts import assemble
from radar.propagation.beams import beam_rays
from radar.propagation.direct import direct_paths, los_reference
from radar.propagation.double import double_bounces
from radar.propagation.frontend import Pose, RadarFrontEnd, scene_radar
from radar.propagation.ground_cells import ground_scatterers, triangles_of
from radar.propagation.materials import RadioMaterial, _check_materials
from radar.propagation.reflectors import _Reflectors, reflector_planes
from radar.propagation.scatterers import Scatterers, cast_beam, scatterers_of_hits
from radar.propagation.settings import PropagationSettings
from radar.propagation.specular import double_specular, specular_paths, specular_planes


def propagate(scene, materials: Mapping[int, RadioMaterial], front: RadarFrontEnd, pose: Pose, seed: int,
              settings: PropagationSettings | None = None, return_stats: bool = False):
    """Paths of one radar frame.

    Parameters
    ----------
    scene : object with ``cast`` and ``occluded`` (:mod:`radar.geometry`)
        Hits may carry ``object`` (scene object ids); otherwise object ids are -1.
    materials : mapping int -> RadioMaterial
        Material of every material id the beam can hit.
    front : RadarFrontEnd
    pose : Pose
    seed : int
        The scene's seed: fixes the scatterers (positions and phases per facet).
    settings : PropagationSettings
    return_stats : bool
        Also return a dict of ray counts (beam, check, occlusion) and scatterer/path counts.

    Returns
    -------
    PathSet (and the stats dict when asked).
    """
    settings = _checked(seed, settings)
    scene = _Counter(scene)  # counts the rays handed to the scene
    radar = scene_radar(front, pose)  # the antennas' positions and velocities in the scene frame
    beam = beam_rays(front.tx_pattern, front.rx_patterns[0], int(settings.n_rays), settings.uniform_fraction,
                     settings.support_level)
    # a BLAS product kept (one thread in every frame, flightsim.allocator): its fused multiply-adds round the
    # rays' directions as the recorded telemetry has them, which a column-by-column product does not
    dirs = beam.directions @ radar.rot.T
    sc = _scatterers(scene, front, radar, beam, dirs, int(seed), settings)
    _check_materials(materials, sc.material)
    below = los_reference(scene, radar.tx)
    direct = direct_paths(scene, materials, radar, sc, settings, below, int(seed), pose.time_s)
    parts = [direct.paths]
    refl = reflector_planes(materials, sc, direct, settings)
    spec = specular_planes(materials, refl)
    if np.any(spec):  # the near-nadir Fresnel reflections
        parts.append(specular_paths(scene, materials, radar, refl, spec, settings, below))
    if settings.max_bounces >= 2 and len(refl.offset) and len(sc.area_m2):  # a scatterer and a reflector plane
        parts.extend(double_bounces(scene, materials, radar, sc, refl, settings, direct))
    if settings.max_bounces >= 2 and int(spec.sum()) >= 2:  # two reflector planes
        parts.append(double_specular(scene, materials, radar, refl, spec, settings))
    paths = assemble(parts, front.n_elements)
    if not return_stats:
        return paths
    return paths, _stats(scene, settings, sc, refl, paths)


def _scatterers(scene, front: RadarFrontEnd, radar, beam, dirs, seed: int, settings: PropagationSettings
                ) -> Scatterers:
    """The frame's scatterers: enumerated on the facets (:mod:`radar.propagation.ground_cells`) with
    ``scatterers_on_facets`` on a scene that gives its triangles, otherwise mapped from the beam rays' hits."""
    if settings.scatterers_on_facets and triangles_of(scene) is not None:
        axis = np.asarray(getattr(front.tx_pattern, "boresight", (0.0, 0.0, 1.0)), dtype=float)
        axis = axis / np.linalg.norm(axis)
        psi = np.arccos(np.clip(beam.directions @ axis, -1.0, 1.0))
        return ground_scatterers(scene, radar.tx, radar.rot @ axis, psi, beam.solid_angle_sr, seed,
                                 settings.base_cell_m)
    hits = cast_beam(scene, radar.tx, dirs)
    return scatterers_of_hits(scene, hits, radar.tx, dirs, beam.solid_angle_sr, seed, settings.base_cell_m)


def _checked(seed, settings: PropagationSettings | None) -> PropagationSettings:
    """The settings (the defaults for None), once the seed is known to be a non-negative integer."""
    settings = settings or PropagationSettings()
    if not isinstance(seed, int | np.integer) or seed < 0:
        raise ConfigError(f"seed: must be a non-negative integer, got {seed!r}")
    return settings


@dataclass
class _Counter:
    """Wraps a ray scene and counts the rays handed to it."""

    scene: object
    cast_rays: int = 0
    occlusion_rays: int = 0

    def cast(self, origins, directions):
        self.cast_rays += len(origins)
        return self.scene.cast(origins, directions)

    def occluded(self, origins, targets):
        self.occlusion_rays += len(origins)
        return self.scene.occluded(origins, targets)


def _stats(counter: _Counter, settings: PropagationSettings, sc: Scatterers, refl: _Reflectors, paths: PathSet) -> dict:
    """The frame's ray counts (beam, cast, occlusion) and scatterer, reflector and path counts."""
    return {"beam_rays": int(settings.n_rays), "cast_rays": counter.cast_rays,
            "occlusion_rays": counter.occlusion_rays, "rays": counter.cast_rays + counter.occlusion_rays,
            "scatterers": len(sc.area_m2), "reflectors": len(refl.offset), "paths": paths.n_paths}
