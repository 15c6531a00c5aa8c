"""Clutter texture and internal motion: what a material does to its scatterers' complex amplitudes.

Each scatterer of the terrain carries a unit phasor e^{j phase} from its cell's hash
(:mod:`radar.propagation.scatterers`). Two options of a material change it:

- **K-distributed texture** (``texture_shape`` nu): the local mean power of vegetation varies over patches
  larger than a resolution cell. A texture tau, Gamma distributed of shape nu and mean 1 (variance 1/nu), is
  drawn per cube of side ``texture_cell_m`` of a lattice fixed in the scene (a hash of the scene seed and
  the cube, like the scatterers' own), and multiplies the power of every scatterer in it. The speckle of
  many scatterers in one patch is exponential in intensity, so a resolution cell's intensity I = tau S is
  K-distributed, with normalized second moment <I^2> / <I>^2 = 2 (1 + 1/nu) (Jakeman and Pusey 1976;
  Ward's compound model of sea and land clutter).
- **Temporal decorrelation** (``correlation_time_s`` T_c): wind-blown vegetation and water move within the
  cell, so the speckle changes while the aircraft hovers. Each scatterer's phasor becomes a sum of K unit
  phasors with Doppler frequencies drawn from a Gaussian spectrum (the classical model of wind-blown
  clutter), a(t) = K^(-1/2) sum_k exp(j (2 pi f_k t + phi_k)), f_k of standard deviation
  1 / (sqrt(2) pi T_c): the field's correlation over the scatterers is exp(-(dt / T_c)^2), 1/e after T_c.
  f_k and phi_k come from the scatterer's cell hash, so the amplitude at a time is fixed by the scene
  seed and that time alone. The internal Doppler (a few hertz) is applied from frame to frame, not
  within a ramp.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import gammaincinv

from radar.numeric import cis
from radar.propagation.scatterers import Scatterers, cell_hash

#: Doppler components per scatterer of a decorrelating material.
DOPPLER_COMPONENTS = 4
_TEXTURE_LEVEL = 1_000_003  # the hash's level slot for the texture lattice (scatterer levels are -30..40)


def gamma_texture(shape: float, u: np.ndarray) -> np.ndarray:
    """Gamma-distributed textures of shape nu and mean 1 from uniform numbers u (inverse CDF)."""
    return gammaincinv(shape, np.clip(u, 1e-300, 1.0 - 1e-16)) / shape


def texture_factor(seed: int, position: np.ndarray, shape: float, cell_m: float, material_id: int) -> np.ndarray:
    """The texture tau (n,) of the points ``position`` (n, 3): one Gamma(nu, 1/nu) draw per lattice cube."""
    idx = np.floor(np.asarray(position, dtype=float) / cell_m).astype(np.int64)
    u = cell_hash(seed, idx[:, 2], np.full(len(idx), _TEXTURE_LEVEL + int(material_id)), idx[:, 0], idx[:, 1], 3)
    return gamma_texture(shape, u)


def decorrelating_phasor(seed: int, sc: Scatterers, sel: np.ndarray, correlation_time_s: float,
                         time_s: float) -> np.ndarray:
    """a(t) of the scatterers ``sel`` (module docstring): (len(sel),) complex of mean power 1."""
    t, lvl = sc.triangle[sel], np.round(np.log2(sc.cell_m[sel])).astype(np.int64)
    ia = np.floor(_dot_e(sc, sel, 0) / sc.cell_m[sel]).astype(np.int64)
    ib = np.floor(_dot_e(sc, sel, 1) / sc.cell_m[sel]).astype(np.int64)
    sigma_f = 1.0 / (math.sqrt(2.0) * math.pi * correlation_time_s)
    out = np.zeros(len(sel), dtype=complex)
    for k in range(DOPPLER_COMPONENTS):  # a handful of components, each vectorized over the scatterers
        u1 = cell_hash(seed, t, lvl, ia, ib, 10 + 3 * k)
        u2 = cell_hash(seed, t, lvl, ia, ib, 11 + 3 * k)
        phi = 2.0 * math.pi * cell_hash(seed, t, lvl, ia, ib, 12 + 3 * k)
        f = sigma_f * np.sqrt(-2.0 * np.log(np.maximum(u1, 1e-300))) * np.cos(2.0 * math.pi * u2)
        out += cis(2.0 * math.pi * f * time_s + phi)
    return out / math.sqrt(DOPPLER_COMPONENTS)


def _dot_e(sc: Scatterers, sel: np.ndarray, axis: int) -> np.ndarray:
    """The scatterers' coordinates along their facet plane's lattice axis ``axis`` (the cell's own)."""
    from radar.propagation.scatterers import _plane_axes

    e = _plane_axes(sc.plane_normal[sel])[axis]
    return np.sum(e * sc.position[sel], axis=1)


def scatterer_phasors(materials, sc: Scatterers, seed: int, time_s: float) -> np.ndarray:
    """Each scatterer's complex amplitude factor (m,): e^{j phase}, times sqrt(tau) for a textured material
    and replaced by a(t) for a decorrelating one (module docstring)."""
    phasor = cis(sc.phase_rad)
    if len(sc.area_m2) == 0:
        return phasor
    for mid in np.unique(sc.material):  # a handful of materials, not scatterers
        mat = materials[int(mid)]
        shape, tc = getattr(mat, "texture_shape", None), getattr(mat, "correlation_time_s", None)
        if shape is None and tc is None:
            continue
        sel = np.flatnonzero(sc.material == mid)
        if tc is not None:
            phasor[sel] = decorrelating_phasor(seed, sc, sel, tc, time_s)
        if shape is not None:
            phasor[sel] *= np.sqrt(texture_factor(seed, sc.position[sel], shape, mat.texture_cell_m, int(mid)))
    return phasor
