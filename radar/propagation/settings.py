"""The knobs of the propagation stage: :class:`PropagationSettings`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from radar.errors import ConfigError

#: Default number of beam rays: incoherent power converges to well under 0.5 dB at this count
#: (tests/radar/test_propagation.py doubles it).
DEFAULT_RAYS = 4096


@dataclass(frozen=True)
class PropagationSettings:
    """Knobs of the propagation stage.

    Validated at construction: a value out of its range raises :class:`radar.errors.ConfigError`.

    Attributes
    ----------
    n_rays : int
        Beam rays per frame (the converged default :data:`DEFAULT_RAYS`).
    max_bounces : {1, 2}
        2 adds the specular double-bounce paths.
    uniform_fraction : float
        Share of the beam rays spread uniformly over the beam's support (sidelobes, rim).
    support_level : float
        The beam's support ends where the two-way pattern falls below this fraction of its peak.
    max_reflectors : int
        Largest number of reflector planes for multipath (ranked by the direct power their scatterers return).
    polarization : {"linear", "circular", "te", "tm"}
        The antenna's polarization, traced through the coherent reflections
        (:mod:`radar.propagation.polarization`): linear at ``polarization_angle_rad``, or circular; "te" and
        "tm" give every reflection that one Fresnel coefficient whatever its geometry.
    polarization_angle_rad : float
        A linear antenna's E-field direction in the radar frame's x-y plane, from +x towards +y.
    los_range_m : float
        A direct path counts as LOS when it comes from the object directly below the transmitter and is
        at most this much longer (one-way) than the vertical distance to it.
    base_cell_m : float
        Cell side of lattice level 0; level l has side base_cell_m * 2^l.
    scatterers_on_facets : bool
        Enumerate the beam footprint's scatterers on the facets, independent of the rays
        (:mod:`radar.propagation.ground_cells`: every scatterer fixed on the ground, the speckle of a field
        fixed on the ground), on a scene that gives its triangles; default False, the cells the beam rays hit
        (:mod:`radar.propagation.scatterers`).
    corner_law : {"geometric_mean", "bisector"}
        The diffuse leg's bistatic sigma0 in the double bounces (:mod:`radar.propagation.bistatic`): the
        geometric mean of the two monostatic values (default), or the monostatic law at the bisector (the
        forward-specular lobe of the ground-wall corner).
    occlusion : {"per_element", "array_hull"}
        The direct paths' occlusion rays: one per scatterer and element (default), or to the array's corner
        elements only, the others inferred where the corners agree (:mod:`radar.propagation.occlusion`:
        exact for occluders larger than the array's parallax).
    """

    n_rays: int = DEFAULT_RAYS
    max_bounces: int = 2
    uniform_fraction: float = 0.1
    support_level: float = 1e-6
    max_reflectors: int = 8
    polarization: str = "linear"
    polarization_angle_rad: float = 0.0
    los_range_m: float = 0.75
    base_cell_m: float = 1.0
    scatterers_on_facets: bool = False
    corner_law: str = "geometric_mean"
    occlusion: str = "per_element"

    def __post_init__(self) -> None:
        if not (isinstance(self.n_rays, int | np.integer) and 16 <= self.n_rays <= 10_000_000):
            raise ConfigError(f"n_rays: must be an integer in [16, 1e7], got {self.n_rays!r}")
        if self.max_bounces not in (1, 2):
            raise ConfigError(f"max_bounces: must be 1 or 2, got {self.max_bounces!r}")
        if not 0.0 <= self.uniform_fraction < 1.0:
            raise ConfigError(f"uniform_fraction: must lie in [0, 1), got {self.uniform_fraction!r}")
        if not 0.0 < self.support_level < 1.0:
            raise ConfigError(f"support_level: must lie in (0, 1), got {self.support_level!r}")
        if self.polarization not in ("linear", "circular", "te", "tm"):
            raise ConfigError(f"polarization: must be 'linear', 'circular', 'te' or 'tm', got {self.polarization!r}")
        if not np.isfinite(self.polarization_angle_rad):
            raise ConfigError(f"polarization_angle_rad: must be finite, got {self.polarization_angle_rad!r}")
        if self.corner_law not in ("geometric_mean", "bisector"):
            raise ConfigError(f"corner_law: must be 'geometric_mean' or 'bisector', got {self.corner_law!r}")
        if self.occlusion not in ("per_element", "array_hull"):
            raise ConfigError(f"occlusion: must be 'per_element' or 'array_hull', got {self.occlusion!r}")
        if not self.los_range_m >= 0 or not self.base_cell_m > 0 or self.max_reflectors < 0:
            raise ConfigError("los_range_m/base_cell_m/max_reflectors: need >= 0, > 0, >= 0")
