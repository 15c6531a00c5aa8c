"""Surface materials of a scene: electrical constants for specular reflection, a backscatter model by name,
which of the two carries the near-nadir return, and a target class.

Electrical constants follow the frequency laws of ITU-R P.2040 (Table 3 of P.2040-1/-2/-3):

    eps_r'(f) = a * f_GHz**b,        sigma(f) = c * f_GHz**d   [S/m]

with the table's (a, b, c, d). The Mars regolith entry is not an ITU value: it is a bulk relative
permittivity of about 3 with a loss tangent of about 0.01, typical of what orbital radar sounders infer for
the Martian surface layer (e.g. Mouginot et al., Icarus 210, 2010, MARSIS surface echoes), written in the
same form (c = 2 pi 1e9 eps0 eps_r tan_delta, d = 1).

This module holds material *data*; it computes no radio quantity beyond evaluating these frequency laws.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from terrain.errors import TerrainError

EPSILON_0_F_M = 8.854_187_8128e-12

#: Target classes a surface can belong to (the radar package's PathSet uses the same names).
TARGET_CLASSES = ("ground", "building", "rock", "vegetation", "water", "vehicle", "coupling", "other")

#: Which term carries the near-nadir (normal-incidence) return of a material.
NEAR_NADIR_CARRIERS = ("sigma0", "specular")


@dataclass(frozen=True)
class Material:
    """A surface material.

    Attributes
    ----------
    name : str
        Unique name within a scene.
    itu_abcd : (4,) float
        ITU-R P.2040 coefficients (a, b, c, d): eps_r' = a f_GHz^b, sigma = c f_GHz^d S/m.
    frequency_range_hz : (2,) float
        Range over which the coefficients are tabulated (outside it they are extrapolated).
    backscatter : mapping
        Backscatter model by name with its parameters, e.g. ``{"model": "constant", "sigma0_db": -10}``.
        The radar package resolves the name; terrain only carries it.
    near_nadir : str
        ``"sigma0"`` when the backscatter model already holds the near-nadir (quasi-specular) return,
        ``"specular"`` when it is a purely diffuse model and the coherent Fresnel reflection at normal
        incidence must be added as a specular path. Never both: the return would be counted twice.
    target_class : str
        One of :data:`TARGET_CLASSES`.
    rms_height_m : float
        RMS height of the surface's roughness, m (0: smooth); the radar side puts the Ament factor of it on
        the material's coherent reflections.
    texture_shape : float, optional
        Shape nu of a K-distributed clutter texture (vegetation), over patches of ``texture_cell_m``.
    texture_cell_m : float
        Side of the texture's patches, m.
    correlation_time_s : float, optional
        Correlation time of the speckle of a moving surface (wind-blown vegetation, water), s.
    """

    name: str
    itu_abcd: tuple[float, float, float, float]
    frequency_range_hz: tuple[float, float] = (1e9, 100e9)
    backscatter: Mapping = field(default_factory=lambda: MappingProxyType({"model": "constant", "sigma0_db": -10.0}))
    near_nadir: str = "sigma0"
    target_class: str = "ground"
    rms_height_m: float = 0.0
    texture_shape: float | None = None
    texture_cell_m: float = 10.0
    correlation_time_s: float | None = None

    def __post_init__(self) -> None:
        if not self.name:
            raise TerrainError("material.name: must be a non-empty string")
        abcd = tuple(float(v) for v in self.itu_abcd)
        if len(abcd) != 4 or not all(np.isfinite(abcd)) or abcd[0] < 1.0 or abcd[2] < 0.0:
            raise TerrainError(f"material.itu_abcd: {self.name}: need finite (a, b, c, d) with a >= 1, c >= 0")
        object.__setattr__(self, "itu_abcd", abcd)
        if self.near_nadir not in NEAR_NADIR_CARRIERS:
            raise TerrainError(f"material.near_nadir: {self.name}: must be one of {NEAR_NADIR_CARRIERS}")
        if self.target_class not in TARGET_CLASSES:
            raise TerrainError(f"material.target_class: {self.name}: unknown class {self.target_class!r}")
        h = self.rms_height_m
        if isinstance(h, bool) or not isinstance(h, int | float) or not np.isfinite(h) or h < 0:
            raise TerrainError(f"material.rms_height_m: {self.name}: must be a finite number >= 0, got {h!r}")
        for key in ("texture_shape", "texture_cell_m", "correlation_time_s"):
            v = getattr(self, key)
            if v is None and key != "texture_cell_m":
                continue
            if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v) or v <= 0:
                raise TerrainError(f"material.{key}: {self.name}: must be a finite number > 0, got {v!r}")
        bs = dict(self.backscatter)
        if "model" not in bs or not isinstance(bs["model"], str):
            raise TerrainError(f"material.backscatter: {self.name}: needs a 'model' name")
        object.__setattr__(self, "backscatter", MappingProxyType(bs))

    def relative_permittivity(self, frequency_hz: float) -> float:
        """Real relative permittivity eps_r' = a f_GHz^b (ITU-R P.2040 eq. 28)."""
        a, b, _, _ = self.itu_abcd
        return a * (frequency_hz / 1e9) ** b

    def conductivity_s_m(self, frequency_hz: float) -> float:
        """Conductivity sigma = c f_GHz^d in S/m (ITU-R P.2040 eq. 29)."""
        _, _, c, d = self.itu_abcd
        return c * (frequency_hz / 1e9) ** d

    def complex_permittivity(self, frequency_hz: float) -> complex:
        """eps_r' - j sigma / (omega eps0) (ITU-R P.2040 eqs. 9b and 31)."""
        omega = 2.0 * np.pi * frequency_hz
        return complex(self.relative_permittivity(frequency_hz),
                       -self.conductivity_s_m(frequency_hz) / (omega * EPSILON_0_F_M))

    def with_(self, **changes) -> Material:
        """A copy with some fields changed (e.g. another backscatter model)."""
        values = {f: getattr(self, f) for f in self.__dataclass_fields__}
        values.update(changes)
        return Material(**values)


def _mars_regolith_abcd(eps_r: float = 3.0, loss_tangent: float = 0.01) -> tuple[float, float, float, float]:
    return (eps_r, 0.0, 2.0 * np.pi * 1e9 * EPSILON_0_F_M * eps_r * loss_tangent, 1.0)


#: ITU-R P.2040 Table 3 values (a, b, c, d) and their frequency ranges, plus a Mars regolith entry.
MATERIALS: Mapping[str, Material] = MappingProxyType({
    m.name: m for m in (
        Material("concrete", (5.24, 0.0, 0.0462, 0.7822), (1e9, 100e9), target_class="building"),
        Material("brick", (3.91, 0.0, 0.0238, 0.16), (1e9, 40e9), target_class="building"),
        Material("glass", (6.31, 0.0, 0.0036, 1.3394), (0.1e9, 100e9), target_class="building"),
        Material("wood", (1.99, 0.0, 0.0047, 1.0718), (0.001e9, 100e9), target_class="building"),
        Material("metal", (1.0, 0.0, 1e7, 0.0), (1e9, 100e9), target_class="building"),
        Material("very_dry_ground", (3.0, 0.0, 0.00015, 2.52), (1e9, 10e9), target_class="ground"),
        Material("medium_dry_ground", (15.0, -0.1, 0.035, 1.63), (1e9, 10e9), target_class="ground"),
        Material("wet_ground", (30.0, -0.4, 0.15, 1.30), (1e9, 10e9), target_class="ground"),
        Material("mars_regolith", _mars_regolith_abcd(), (1e6, 100e9), target_class="ground"),
        Material("mars_rock", _mars_regolith_abcd(eps_r=8.0, loss_tangent=0.01), (1e6, 100e9),
                 target_class="rock"),
    )
})


def material(name: str, **changes) -> Material:
    """A library material by name, optionally with fields changed."""
    try:
        base = MATERIALS[name]
    except KeyError:
        raise TerrainError(f"material: unknown name {name!r}; known: {', '.join(MATERIALS)}") from None
    return base.with_(**changes) if changes else base
