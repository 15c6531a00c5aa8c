"""Propagation: from ray hits on a scene to the paths (per receive element) that the beat-signal synthesis
consumes.

The scene arrives through the ray protocol of :mod:`radar.geometry` (``cast``/``occluded``); materials
arrive as plain data, a mapping material id -> :class:`RadioMaterial`. Nothing here knows a mesh library.

One frame, :func:`propagate` (:mod:`radar.propagation.pipeline`), one module per physical step:

1. **Beam rays** (:mod:`radar.propagation.beams`): rays leave the transmit antenna with a density that
   follows the two-way pattern, each carrying its solid angle.
2. **Scatterers belong to the terrain** (:mod:`radar.propagation.scatterers`): the beam rays are cast and
   their hits mapped to the scatterers of cells anchored on the facets, fixed by the scene seed; or, with
   ``scatterers_on_facets``, the footprint's cells are enumerated on the facets whatever the rays do
   (:mod:`radar.propagation.ground_cells`).
3. **Direct paths** (:mod:`radar.propagation.direct`): tx -> scatterer -> element, the bistatic radar
   equation for an extended target.
4. **Reflector planes** (:mod:`radar.propagation.reflectors`): the facet planes the beam lit.
5. **Near-nadir specular paths** (:mod:`radar.propagation.specular`): the coherent Fresnel reflection of
   the materials whose sigma0 does not hold it.
6. **Double bounces** (the landing paper's Fig. 12): a scatterer and a reflector plane
   (:mod:`radar.propagation.double`), and two reflector planes (:mod:`radar.propagation.specular`).

Beside them: :mod:`radar.propagation.materials` (permittivity, Fresnel, :class:`RadioMaterial`),
:mod:`radar.propagation.frontend` (:class:`RadarFrontEnd`, :class:`Pose`, the antenna gains),
:mod:`radar.propagation.occlusion` (which elements see each scatterer: every element's rays, or the array's
corners') and :mod:`radar.propagation.settings` (:class:`PropagationSettings`).

Conventions are those of :mod:`radar.paths`: |a|^2 in W at the receiver input, ``delay_rate`` d(tau)/dt,
``direction`` in the body frame from the element towards the last scattering point.

Callers take :func:`propagate` from this package (``radar.propagation.propagate``), not from
:mod:`radar.propagation.pipeline`: a benchmark replaces the package's attribute at run time.
"""

from radar.propagation.beams import BeamRays, beam_rays
from radar.propagation.frontend import FOUR_PI_CUBED, FOUR_PI_SQUARED, Pose, RadarFrontEnd
from radar.propagation.materials import EPSILON_0_F_M, RadioMaterial, complex_permittivity, fresnel_coefficients
from radar.propagation.pipeline import propagate
from radar.propagation.scatterers import Scatterers, cell_hash, select_scatterers
from radar.propagation.settings import DEFAULT_RAYS, PropagationSettings

__all__ = [
    "DEFAULT_RAYS", "EPSILON_0_F_M", "FOUR_PI_CUBED", "FOUR_PI_SQUARED", "BeamRays", "Pose", "PropagationSettings",
    "RadarFrontEnd", "RadioMaterial", "Scatterers", "beam_rays", "cell_hash", "complex_permittivity",
    "fresnel_coefficients", "propagate", "select_scatterers",
]
