"""The antenna's polarization through the coherent (specular) reflections.

A reflection from a plane with unit normal n of a wave travelling along u splits the field into its
component along s = (u x n) / |u x n| (TE, perpendicular to the plane of incidence) and along p = s x u (TM,
in it); the reflected wave travels along u_r = u - 2 (u . n) n with

    E_r = Gamma_TE (E . s) s + r_p (E . p) (s x u_r),

r_p = (eps cos t - sqrt(eps - sin^2 t)) / (eps cos t + sqrt(eps - sin^2 t)) the TM coefficient with its
p-vectors as s x u (Born and Wolf's convention; :func:`radar.propagation.materials.fresnel_coefficients`
returns -r_p as Gamma_TM, so that the two are equal at normal incidence). A perfect conductor gives
E_r = -E + 2 (E . n) n, and at normal incidence E_r = Gamma E: the basis chosen there does not matter.

The antenna transmits and receives the field h = h_x e_x(u) + h_y e_y(u) towards a direction u of the radar
frame, with Ludwig's third definition of the co- and cross-polar unit vectors of a boresight along +z,

    e_x = (1 - u_x^2 / (1 + u_z), -u_x u_y / (1 + u_z), -u_x),
    e_y = (-u_x u_y / (1 + u_z), 1 - u_y^2 / (1 + u_z), -u_y),

transverse to u, orthogonal, radar +x and +y on boresight: (h_x, h_y) = (cos psi, sin psi) for a linear
antenna at psi from radar +x towards +y, (1, j) / sqrt(2) for a circular one (circular off boresight too).
By reciprocity an element receives the voltage h . E (no conjugate), so a circular antenna receives nothing
of its own wave reflected once at normal incidence (the handedness reverses) and all of it after two
reflections in a conducting dihedral.

- ``"te"`` / ``"tm"``: one Fresnel coefficient for every reflection, whatever the geometry (the old model).
- ``"linear"`` / ``"circular"``: the field traced through each reflection as above.
"""

from __future__ import annotations

import math

import numpy as np

from radar.errors import ConfigError

POLARIZATIONS = ("te", "tm", "linear", "circular")


def antenna_field(polarization: str, angle_rad: float = 0.0) -> np.ndarray | None:
    """The antenna's (h_x, h_y), (2,) complex; None for the scalar "te" / "tm" models."""
    if polarization not in POLARIZATIONS:
        raise ConfigError(f"polarization: must be one of {', '.join(POLARIZATIONS)}, got {polarization!r}")
    if polarization == "linear":
        return np.array([math.cos(angle_rad), math.sin(angle_rad)], dtype=complex)
    if polarization == "circular":
        return np.array([1.0, 1j]) / math.sqrt(2.0)
    return None


def field_towards(h: np.ndarray, u_scene: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """The antenna's field h = h_x e_x + h_y e_y (Ludwig 3) towards the scene directions u_scene (n, 3), in the
    scene frame; ``rot`` the radar-to-scene rotation. (n, 3) complex, unit norm, transverse to u."""
    u = u_scene @ rot
    ux, uy, uz = u[:, 0], u[:, 1], u[:, 2]
    w = 1.0 / np.maximum(1.0 + uz, 1e-9)  # the back direction (-z) is Ludwig 3's singular point
    e_x = np.stack([1.0 - ux * ux * w, -ux * uy * w, -ux], axis=1)
    e_y = np.stack([-ux * uy * w, 1.0 - uy * uy * w, -uy], axis=1)
    return (h[0] * e_x + h[1] * e_y) @ rot.T


def _te_axis(u: np.ndarray, n: np.ndarray) -> np.ndarray:
    """s = u x n normalized; at normal incidence (u parallel to n) any unit vector perpendicular to n."""
    s = np.cross(u, n)
    norm = np.linalg.norm(s, axis=1)
    small = norm < 1e-9
    if np.any(small):
        alt = np.cross(n[small], np.where(np.abs(n[small, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]]))
        s[small] = alt
        norm[small] = np.linalg.norm(alt, axis=1)
    return s / norm[:, None]


def reflect_field(e: np.ndarray, u: np.ndarray, n: np.ndarray, gamma_te: np.ndarray,
                  gamma_tm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The field e (n, 3) complex of waves along u (n, 3) reflected by planes of normal n (n, 3), with the
    coefficients Gamma_TE and Gamma_TM (n,) of :func:`radar.propagation.materials.fresnel_coefficients`
    (roughness included). Returns (E_r (n, 3) complex, u_r (n, 3))."""
    s = _te_axis(u, n)
    u_r = u - 2.0 * np.sum(u * n, axis=1)[:, None] * n
    p_i, p_r = np.cross(s, u), np.cross(s, u_r)
    a_s = np.sum(e * s, axis=1)
    a_p = np.sum(e * p_i, axis=1)
    r_p = -np.asarray(gamma_tm)
    return (np.asarray(gamma_te) * a_s)[:, None] * s + (r_p * a_p)[:, None] * p_r, u_r


def copolar_coefficient(h_field: np.ndarray, u: np.ndarray, n: np.ndarray, gamma_te: np.ndarray,
                        gamma_tm: np.ndarray) -> np.ndarray:
    """One reflection's coefficient for the antenna's field ``h_field`` (n, 3) arriving along u (n, 3) at
    planes of normal n: the TE and TM coefficients weighted by the field's power in each, |h . s|^2 and
    |h . p|^2 (their mean for a circular field). For a reflection beside a diffuse scatterer, whose sigma0 law
    is the co-polar one: the scatterer is taken to hand the reflected polarization on."""
    s = _te_axis(u, n)
    w_s = np.abs(np.sum(h_field * s, axis=1)) ** 2
    return w_s * np.asarray(gamma_te) + (1.0 - w_s) * np.asarray(gamma_tm)
