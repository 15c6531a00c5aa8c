"""The bistatic scattering coefficient of a scatterer seen from one direction and scattering into another: the
law of the double bounces' diffuse leg (:mod:`radar.propagation.double`).

u_in and u_out are the unit vectors from the scatterer towards where the wave comes from (the transmitter, or
the specular point on a wall) and towards where it goes (a wall's specular point, or the receiver); n is the
scatterer's normal on their side. Two laws:

- ``geometric_mean``: sqrt(sigma0(theta_in) sigma0(theta_out)), the monostatic law at the two incidence angles.
  Without the forward-specular lobe it leaves out the ground-wall corner's strong return: the ground scatters
  towards the wall's image of the receiver mostly about the specular direction.
- ``bisector``: sigma0 at the angle between n and the bisector h = (u_in + u_out) / |u_in + u_out|, the
  monostatic law of the facets that reflect u_in into u_out (the geometric-optics limit of the Kirchhoff
  integral, whose bistatic coefficient is the monostatic one of the bisector: Barrick 1968, Ulaby, Moore &
  Fung vol. II ch. 12). It equals sigma0(theta) monostatically and holds the forward-specular lobe: over a
  quasi-specular ground (Hagfors, C = 1000) the corner's ground -> wall -> receiver power integrates to within
  3.5 % of the smooth corner's image-method closed form, where the geometric mean gives 5-41 % of it
  (tests/radar/test_bistatic.py). Grazing pairs (|u_in + u_out| below 1e-6) take the geometric mean.
"""

from __future__ import annotations

import numpy as np

from radar.propagation._vec import _dot
from radar.propagation.materials import _sigma0

CORNER_LAWS = ("geometric_mean", "bisector")


def bistatic_sigma0(materials, mat_ids, normal, u_in, u_out, law: str = "geometric_mean") -> np.ndarray:
    """sigma0 (m,) of scatterers of materials ``mat_ids`` (m,), normals ``normal`` (m, 3), lit along ``u_in``
    (m, 3) and seen along ``u_out`` (m, 3), unit vectors from the scatterer (module docstring)."""
    cos_in = np.clip(_dot(normal, u_in), 0.0, 1.0)
    cos_out = np.clip(_dot(normal, u_out), 0.0, 1.0)
    mean = np.sqrt(_sigma0(materials, mat_ids, cos_in) * _sigma0(materials, mat_ids, cos_out))
    if law == "geometric_mean":
        return mean
    s = u_in + u_out
    ns = np.sqrt(_dot(s, s))
    cos_h = np.clip(_dot(normal, s) / np.where(ns > 1e-6, ns, 1.0), 0.0, 1.0)
    lit = (cos_in > 0) & (cos_out > 0)
    return np.where(lit, np.where(ns > 1e-6, _sigma0(materials, mat_ids, cos_h), mean), 0.0)
