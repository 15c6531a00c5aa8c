"""Radio materials: complex permittivity and Fresnel reflection (ITU-R P.2040), :class:`RadioMaterial`
(what propagation needs of a surface material), and the per-material lookups the stages make for their
scatterers and reflector planes (sigma0, Gamma, target class)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from radar.errors import ConfigError
from radar.paths import TARGET_CLASSES, target_class_index

EPSILON_0_F_M = 8.854_187_8128e-12


def complex_permittivity(relative_permittivity: float, conductivity_s_m: float, frequency_hz: float) -> complex:
    """eps_r' - j sigma / (omega eps0) (ITU-R P.2040 eq. 9b)."""
    return complex(relative_permittivity, -conductivity_s_m / (2.0 * math.pi * frequency_hz * EPSILON_0_F_M))


def fresnel_coefficients(cos_incidence: np.ndarray, permittivity: complex) -> tuple[np.ndarray, np.ndarray]:
    """Fresnel reflection coefficients of a half space (non-magnetic), ITU-R P.2040 eqs. 31a-b.

    cos_incidence : (n,) float, cosine of the incidence angle from the normal; permittivity : complex
    relative permittivity. Returns (Gamma_TE, Gamma_TM), (n,) complex: E perpendicular and parallel to the
    plane of incidence; both -> -1 at grazing incidence, and Gamma_TE = Gamma_TM at normal incidence up to
    the sign convention (here both equal (1 - sqrt eps) / (1 + sqrt eps) there).
    """
    return _fresnel_one(cos_incidence, permittivity, "te"), _fresnel_one(cos_incidence, permittivity, "tm")


def _fresnel_one(cos_incidence: np.ndarray, permittivity: complex, polarization: str) -> np.ndarray:
    """Gamma_TE or Gamma_TM of :func:`fresnel_coefficients` alone (the propagation uses one polarization)."""
    c = np.clip(np.asarray(cos_incidence, dtype=float), 0.0, 1.0)
    root = np.sqrt(permittivity - (1.0 - c**2) + 0j)
    if polarization == "te":
        return (c - root) / (c + root)
    return -((permittivity * c - root) / (permittivity * c + root))


@dataclass(frozen=True)
class RadioMaterial:
    """What propagation needs of a surface material.

    Attributes
    ----------
    sigma0 : callable or model
        sigma0(theta_rad) -> linear, vectorized (a model of :mod:`radar.backscatter` or any callable).
    permittivity : complex
        Complex relative permittivity at the carrier (see :func:`complex_permittivity`).
    target_class : str
        One of :data:`radar.paths.TARGET_CLASSES`.
    near_nadir : {"sigma0", "specular"}
        Which term carries the near-nadir return: "specular" adds the coherent Fresnel reflection (the
        sigma0 model must then be purely diffuse); "sigma0" adds none.
    rms_height_m : float
        RMS height of the surface's roughness, m: the coherent (specular) reflections carry the Ament
        (Rayleigh) factor exp(-(2 k sigma_h cos theta)^2) on their power (:func:`roughness_power_factor`).
        0 is a smooth surface.
    texture_shape : float, optional
        Shape nu of a K-distributed clutter texture (vegetation): the power of the scatterers in each cube of
        ``texture_cell_m`` is multiplied by a Gamma(nu, 1/nu) draw (:mod:`radar.propagation.texture`).
    texture_cell_m : float
        Side of the texture's patches, m.
    correlation_time_s : float, optional
        Temporal decorrelation of the speckle (wind-blown vegetation, water): field correlation
        exp(-(dt / T_c)^2) between frames dt apart (:mod:`radar.propagation.texture`).
    """

    sigma0: Callable | object
    permittivity: complex = complex(5.0, -0.5)
    target_class: str = "ground"
    near_nadir: str = "sigma0"
    rms_height_m: float = 0.0
    texture_shape: float | None = None
    texture_cell_m: float = 10.0
    correlation_time_s: float | None = None

    def __post_init__(self) -> None:
        fn = self.sigma0.sigma0 if hasattr(self.sigma0, "sigma0") else self.sigma0
        if not callable(fn):
            raise ConfigError("sigma0: must be a callable sigma0(theta_rad) or a backscatter model")
        if self.target_class not in TARGET_CLASSES:
            raise ConfigError(f"target_class: unknown class {self.target_class!r}")
        if self.near_nadir not in ("sigma0", "specular"):
            raise ConfigError(f"near_nadir: must be 'sigma0' or 'specular', got {self.near_nadir!r}")
        if self.near_nadir == "specular" and getattr(self.sigma0, "includes_quasi_specular", False):
            raise ConfigError("near_nadir: 'specular' with a quasi-specular sigma0 model counts the return twice")
        eps = complex(self.permittivity)
        if not (np.isfinite(eps.real) and np.isfinite(eps.imag)) or eps.real < 1.0 or eps.imag > 0:
            raise ConfigError(f"permittivity: need eps' >= 1 and eps'' <= 0 (eps' - j eps''), got {eps}")
        object.__setattr__(self, "permittivity", eps)
        h = self.rms_height_m
        if isinstance(h, bool) or not isinstance(h, int | float) or not math.isfinite(h) or h < 0:
            raise ConfigError(f"rms_height_m: must be a finite number >= 0, got {h!r}")
        object.__setattr__(self, "rms_height_m", float(h))
        for name, optional in (("texture_shape", True), ("texture_cell_m", False), ("correlation_time_s", True)):
            v = getattr(self, name)
            if v is None and optional:
                continue
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v <= 0:
                raise ConfigError(f"{name}: must be a finite number > 0, got {v!r}")
            object.__setattr__(self, name, float(v))

    @classmethod
    def from_spec(cls, spec: Mapping, frequency_hz: float) -> RadioMaterial:
        """A RadioMaterial from plain data, e.g. a terrain material's fields::

            {"itu_abcd": (a, b, c, d), "backscatter": {"model": "constant", "sigma0_db": -10},
             "near_nadir": "sigma0", "target_class": "ground", "rms_height_m": 0.01}

        eps_r' = a f_GHz^b and sigma = c f_GHz^d (ITU-R P.2040 eqs. 28-29) evaluated at ``frequency_hz``;
        the backscatter model is built by :func:`radar.backscatter.sigma0_model`.
        """
        from radar.backscatter import sigma0_model

        try:
            a, b, c, d = (float(v) for v in spec["itu_abcd"])
            bs = dict(spec["backscatter"])
        except (KeyError, TypeError, ValueError) as err:
            raise ConfigError(f"material: need itu_abcd (4 numbers) and backscatter ({err})") from None
        name = bs.pop("model", None)
        if not isinstance(name, str):
            raise ConfigError("backscatter.model: missing model name")
        f_ghz = frequency_hz / 1e9
        eps = complex_permittivity(a * f_ghz**b, c * f_ghz**d, frequency_hz)
        return cls(sigma0_model(name, **bs), eps, spec.get("target_class", "ground"), spec.get("near_nadir", "sigma0"),
                   spec.get("rms_height_m", 0.0), spec.get("texture_shape"), spec.get("texture_cell_m", 10.0),
                   spec.get("correlation_time_s"))

    def sigma0_of(self, theta_rad: np.ndarray) -> np.ndarray:
        fn = self.sigma0.sigma0 if hasattr(self.sigma0, "sigma0") else self.sigma0
        return np.asarray(fn(np.asarray(theta_rad, dtype=float)), dtype=float)

    def sigma0_of_cos(self, cos_theta: np.ndarray) -> np.ndarray:
        """:meth:`sigma0_of` at the angles whose cosines are ``cos_theta``: the model's closed form in the
        cosine where it has one (:mod:`radar.backscatter`), else its sigma0 of the arccos."""
        fn = getattr(self.sigma0, "sigma0_cos", None)
        if fn is None:
            return self.sigma0_of(np.arccos(np.clip(np.asarray(cos_theta, dtype=float), -1.0, 1.0)))
        return np.asarray(fn(np.asarray(cos_theta, dtype=float)), dtype=float)


def _check_materials(materials: Mapping[int, RadioMaterial], ids: np.ndarray):
    """ConfigError unless every material id in ``ids`` has its RadioMaterial in ``materials``."""
    if len(ids) == 0:
        return
    missing = sorted(set(np.unique(ids).tolist()) - set(materials))
    if missing:
        raise ConfigError(f"materials: no RadioMaterial for material id {missing[0]} hit by the beam")


def _material_ids(mat_ids: np.ndarray) -> np.ndarray:
    """The distinct material ids present, ascending (a bincount: a handful of materials, not a sort)."""
    ids = np.asarray(mat_ids, dtype=np.int64)
    if len(ids) == 0:
        return ids
    lo = int(ids.min())
    return np.flatnonzero(np.bincount(ids - lo)) + lo


def _sigma0(materials, mat_ids: np.ndarray, cos_theta: np.ndarray) -> np.ndarray:
    """sigma0 of each scatterer's material at the incidence whose cosine is ``cos_theta``."""
    present = _material_ids(mat_ids)
    out = np.zeros(len(mat_ids))
    if len(present) == 1:
        out[:] = materials[int(present[0])].sigma0_of_cos(cos_theta)
        return out
    for mid in present:  # a handful of materials, not scatterers
        sel = mat_ids == mid
        out[sel] = materials[int(mid)].sigma0_of_cos(cos_theta[sel])
    return out


def _gamma(materials, mat_ids, cos_inc, polarization):
    present = _material_ids(mat_ids)
    if len(present) == 1:
        return np.asarray(_fresnel_one(cos_inc, materials[int(present[0])].permittivity, polarization), dtype=complex)
    out = np.zeros(len(mat_ids), dtype=complex)
    for mid in present:
        sel = mat_ids == mid
        out[sel] = _fresnel_one(cos_inc[sel], materials[int(mid)].permittivity, polarization)
    return out


def roughness_power_factor(rms_height_m, cos_incidence, wavelength_m: float) -> np.ndarray:
    """The Ament (Rayleigh) factor on the power of a coherent reflection from a rough surface,
    exp(-(2 k sigma_h cos theta)^2) = exp(-(4 pi sigma_h cos theta / lambda)^2), k = 2 pi / lambda
    (Gaussian height distribution of RMS ``rms_height_m``): 1 for a smooth surface, -14.1 dB at 4.3 GHz for
    1 cm at normal incidence."""
    g = 4.0 * math.pi * np.asarray(rms_height_m, dtype=float) * np.asarray(cos_incidence, dtype=float) / wavelength_m
    return np.exp(-(g**2))


def _coherent(materials, mat_ids, cos_inc, polarization, wavelength_m):
    """The coherent reflection coefficient of each reflection: Gamma of ``polarization`` ("te" or "tm") times
    the square root of the roughness factor (:func:`roughness_power_factor`) of its material."""
    gam = _gamma(materials, mat_ids, cos_inc, polarization)
    heights = _rms_heights(materials, mat_ids)
    if np.any(heights > 0):
        gam = gam * np.sqrt(roughness_power_factor(heights, cos_inc, wavelength_m))
    return gam


def _coherent_pair(materials, mat_ids, cos_inc, wavelength_m):
    """(Gamma_TE, Gamma_TM) of each reflection, roughness included (:func:`_coherent`)."""
    return (_coherent(materials, mat_ids, cos_inc, "te", wavelength_m),
            _coherent(materials, mat_ids, cos_inc, "tm", wavelength_m))


def _copolar(materials, mat_ids, cos_inc, settings, wavelength_m, h, rot, u, n):
    """A reflection's coefficient beside a diffuse scatterer: the scalar model's ("te", "tm"; ``h`` None) or
    that of the antenna's field (h_x, h_y) sent along u (:mod:`radar.propagation.polarization`)."""
    from radar.propagation.polarization import copolar_coefficient, field_towards

    if h is None:
        return _coherent(materials, mat_ids, cos_inc, settings.polarization, wavelength_m)
    te, tm = _coherent_pair(materials, mat_ids, cos_inc, wavelength_m)
    return copolar_coefficient(field_towards(h, u, rot), u, n, te, tm)


def _rms_heights(materials, mat_ids):
    mat_ids = np.asarray(mat_ids, dtype=np.int64)
    if len(mat_ids) == 0:
        return np.zeros(0)
    lut = np.zeros(max(max(materials), int(mat_ids.max())) + 1)
    for k, mat in materials.items():
        lut[int(k)] = mat.rms_height_m
    return lut[mat_ids]


def _class_of(materials, mat_ids):
    mat_ids = np.asarray(mat_ids, dtype=np.int64)
    if len(mat_ids) == 0:
        return np.zeros(0, np.int64)
    lut = np.full(max(max(materials), int(mat_ids.max())) + 1, target_class_index("other"), dtype=np.int64)
    for k, mat in materials.items():
        lut[int(k)] = target_class_index(mat.target_class)
    return lut[mat_ids]
