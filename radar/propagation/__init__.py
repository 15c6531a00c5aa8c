"""Propagation: from ray hits on a scene to the paths (per receive element) that the beat-signal synthesis
consumes.

The scene arrives through the ray protocol of :mod:`radar.geometry` (``cast``/``occluded``); materials
arrive as plain data, a mapping material id -> :class:`RadioMaterial`. Nothing here knows a mesh library.

One frame
---------
1. **Beam rays.** ``n_rays`` rays leave the transmit antenna, distributed over the front hemisphere with a
   density q(psi) per steradian proportional to the two-way pattern G_t G_r (azimuth-averaged), mixed with
   a uniform share (``uniform_fraction``) so the sidelobes and the rim are sampled too; psi is stratified
   through the inverse CDF and azimuth follows the golden angle (a deterministic spiral). Ray i carries
   the solid angle dOmega_i = 1 / (n q(psi_i)) and, where it hits, the surface patch
   dA_i = R_i^2 dOmega_i / cos(theta_i) (a ray tube).
2. **Scatterers belong to the terrain.** Every facet (triangle) plane carries a lattice of square cells
   anchored in scene coordinates (axes fixed by the facet's normal), one lattice per level, cell side
   2^level metres. The ray picks the cell containing its hit at the level whose side is closest to
   sqrt(dA_i). A cell's scatterer has a position (a jitter inside the cell) and a phase drawn from a hash of
   (scene seed, triangle, level, cell): the same scene seed and geometry give the same scatterers, bit for
   bit, so speckle is frozen while the aircraft hovers and decorrelates only as the geometry changes
   (levels and cells change). Rays falling in the same cell add their areas to that scatterer. The cell
   holding the foot of the perpendicular from the transmitter onto its facet plane puts its scatterer on
   that foot point, the stationary point of the path length, so the nearest path is exact (2h/c over flat
   ground). A jittered position that is not visible from the transmitter (off the facet, or hidden) falls
   back to the cell's first ray hit.
3. **Per scatterer and element.** An occlusion ray from the scatterer to each element; the path length
   R_t + R_r; delay (R_t + R_r)/c; delay rate from the velocities of the antennas (aircraft velocity
   plus omega x r); and the power of the bistatic radar equation for an extended target (e.g. Ulaby,
   Moore & Fung, Microwave Remote Sensing, vol. II, eq. 7.41, or the Mars paper's eq. 9 with sigma =
   sigma0 dA):

       |a|^2 = P_t lambda^2 G_t(tx -> s) G_r(rx -> s) sigma0(theta) dA / ((4 pi)^3 R_t^2 R_r^2 L)

   with theta the incidence angle at the transmitter side. The incoherent sum of |a|^2 over scatterers is
   a quadrature of the extended-target radar equation; the coherent sum, with the random phases, is speckle.
4. **Specular multipath, two bounces** (the landing paper's Fig. 12): reflector planes are the facet planes
   the beam hit (coplanar facets grouped, the ``max_reflectors`` largest kept). For each scatterer s and
   reflector P (image method, one Fresnel reflection on P):

   - ground -> wall -> receiver: tx -> s (diffuse) -> P (specular) -> element; length R_t + |s - E'|, E' the
     element mirrored in P;
   - wall -> ground -> receiver: tx -> P (specular) -> s (diffuse) -> element; length |T' - s| + R_r, T' the
     transmitter mirrored in P.

   The reflection point is checked by casting a ray to it (it must land on P) and both legs by occlusion.
   Power: the bistatic equation with the unfolded leg length, the geometric mean of sigma0 at the incoming
   and at the outgoing incidence angle, and |Gamma|^2 (Fresnel, ITU-R P.2040 eqs. 31-32) of P's material.
5. **Near-nadir specular return.** For a material whose sigma0 model does not carry the near-nadir return
   (``near_nadir == "specular"``), the coherent Fresnel reflection from each reflector plane is one more
   single-bounce path: |a|^2 = P_t G_t G_r lambda^2 |Gamma|^2 / ((4 pi)^2 (R_1 + R_2)^2 L) (image method).
   A quasi-specular sigma0 (``near_nadir == "sigma0"``) already holds it: never both.

Conventions are those of :mod:`radar.paths`: |a|^2 in W at the receiver input, ``delay_rate`` d(tau)/dt,
``direction`` in the body frame from the element towards the last scattering point.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError
from radar.frames import NED_TO_ENU
from radar.numeric import cis
from radar.paths import TARGET_CLASSES, PathSet, target_class_index

EPSILON_0_F_M = 8.854_187_8128e-12
FOUR_PI_CUBED = (4.0 * math.pi) ** 3
FOUR_PI_SQUARED = (4.0 * math.pi) ** 2
#: Default number of beam rays: incoherent power converges to well under 0.5 dB at this count
#: (tests/radar/test_propagation.py doubles it).
DEFAULT_RAYS = 4096
_GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))


# ------------------------------------------------------------------------------------------ materials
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
    """

    sigma0: Callable | object
    permittivity: complex = complex(5.0, -0.5)
    target_class: str = "ground"
    near_nadir: str = "sigma0"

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

    @classmethod
    def from_spec(cls, spec: Mapping, frequency_hz: float) -> RadioMaterial:
        """A RadioMaterial from plain data, e.g. a terrain material's fields::

            {"itu_abcd": (a, b, c, d), "backscatter": {"model": "constant", "sigma0_db": -10},
             "near_nadir": "sigma0", "target_class": "ground"}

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
        return cls(sigma0_model(name, **bs), eps, spec.get("target_class", "ground"), spec.get("near_nadir", "sigma0"))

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


# ------------------------------------------------------------------------------------- radar and pose
@dataclass(frozen=True)
class RadarFrontEnd:
    """Transmitter and receive elements of the radar.

    Attributes
    ----------
    carrier_hz : float
    tx_power_w : float, W
    tx_pattern : pattern
        Object with ``gain_direction(directions_body (n, 3)) -> (n,)`` linear gain (:mod:`radar.antenna`).
    rx_patterns : pattern or sequence of patterns
        One for all elements, or one per element.
    rx_positions_m : (n_e, 3) float, metres, body frame
    tx_position_m : (3,) float, metres, body frame
    loss_db : float
        Total feeder/system loss L applied to every path, dB.
    """

    carrier_hz: float
    tx_power_w: float
    tx_pattern: object
    rx_patterns: object
    rx_positions_m: np.ndarray = field(default_factory=lambda: np.zeros((1, 3)))
    tx_position_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    loss_db: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.carrier_hz) and self.carrier_hz > 0):
            raise ConfigError(f"carrier_hz: must be positive, got {self.carrier_hz!r}")
        if not (math.isfinite(self.tx_power_w) and self.tx_power_w > 0):
            raise ConfigError(f"tx_power_w: must be positive, got {self.tx_power_w!r}")
        rx = np.atleast_2d(np.asarray(self.rx_positions_m, dtype=float))
        if rx.ndim != 2 or rx.shape[1] != 3 or not np.all(np.isfinite(rx)):
            raise ConfigError(f"rx_positions_m: need finite (n_elements, 3), got shape {rx.shape}")
        tx = np.asarray(self.tx_position_m, dtype=float).reshape(-1)
        if tx.shape != (3,) or not np.all(np.isfinite(tx)):
            raise ConfigError("tx_position_m: need a finite 3-vector")
        pats = self.rx_patterns
        pats = tuple(pats) if isinstance(pats, Sequence) else (pats,) * len(rx)
        if len(pats) != len(rx):
            raise ConfigError(f"rx_patterns: {len(pats)} patterns for {len(rx)} elements")
        for p in (self.tx_pattern, *pats):
            if not hasattr(p, "gain_direction"):
                raise ConfigError("tx_pattern/rx_patterns: need objects with gain_direction(directions)")
        if not math.isfinite(self.loss_db) or self.loss_db < 0:
            raise ConfigError(f"loss_db: must be >= 0, got {self.loss_db!r}")
        object.__setattr__(self, "rx_positions_m", rx)
        object.__setattr__(self, "tx_position_m", tx)
        object.__setattr__(self, "rx_patterns", pats)

    @property
    def n_elements(self) -> int:
        return int(self.rx_positions_m.shape[0])

    @property
    def wavelength_m(self) -> float:
        return SPEED_OF_LIGHT_M_S / self.carrier_hz


@dataclass(frozen=True)
class Pose:
    """Aircraft pose at the frame's reference time.

    Attributes
    ----------
    position_m : (3,) float, metres, scene frame (ENU)
    body_to_scene : (3, 3) float
        Rotation taking body-frame (FRD) vectors to the scene frame; default level, heading north.
    velocity_m_s : (3,) float, m/s, scene frame
    angular_rate_rad_s : (3,) float, rad/s, body frame
    """

    position_m: np.ndarray
    body_to_scene: np.ndarray = field(default_factory=lambda: NED_TO_ENU.copy())
    velocity_m_s: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_rate_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        p = np.asarray(self.position_m, dtype=float).reshape(-1)
        r = np.asarray(self.body_to_scene, dtype=float)
        v = np.asarray(self.velocity_m_s, dtype=float).reshape(-1)
        w = np.asarray(self.angular_rate_rad_s, dtype=float).reshape(-1)
        if p.shape != (3,) or v.shape != (3,) or w.shape != (3,) or r.shape != (3, 3):
            raise ConfigError("pose: position, velocity, angular rate need 3 values, rotation 3 x 3")
        if not all(np.all(np.isfinite(a)) for a in (p, r, v, w)):
            raise ConfigError("pose: non-finite values")
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0:
            raise ConfigError("pose.body_to_scene: not a proper rotation")
        for name, value in (("position_m", p), ("body_to_scene", r), ("velocity_m_s", v), ("angular_rate_rad_s", w)):
            object.__setattr__(self, name, value)


@dataclass(frozen=True)
class PropagationSettings:
    """Knobs of the propagation stage.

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
        Largest number of reflector planes for multipath (ranked by beam-hit area).
    polarization : {"te", "tm"}
        Which Fresnel coefficient the specular reflections use.
    los_range_m : float
        A direct path counts as LOS when it comes from the object directly below the transmitter and is
        at most this much longer (one-way) than the vertical distance to it.
    base_cell_m : float
        Cell side of lattice level 0; level l has side base_cell_m * 2^l.
    """

    n_rays: int = DEFAULT_RAYS
    max_bounces: int = 2
    uniform_fraction: float = 0.1
    support_level: float = 1e-6
    max_reflectors: int = 8
    polarization: str = "te"
    los_range_m: float = 0.75
    base_cell_m: float = 1.0

    def __post_init__(self) -> None:
        if not (isinstance(self.n_rays, int | np.integer) and 16 <= self.n_rays <= 10_000_000):
            raise ConfigError(f"n_rays: must be an integer in [16, 1e7], got {self.n_rays!r}")
        if self.max_bounces not in (1, 2):
            raise ConfigError(f"max_bounces: must be 1 or 2, got {self.max_bounces!r}")
        if not 0.0 <= self.uniform_fraction < 1.0:
            raise ConfigError(f"uniform_fraction: must lie in [0, 1), got {self.uniform_fraction!r}")
        if not 0.0 < self.support_level < 1.0:
            raise ConfigError(f"support_level: must lie in (0, 1), got {self.support_level!r}")
        if self.polarization not in ("te", "tm"):
            raise ConfigError(f"polarization: must be 'te' or 'tm', got {self.polarization!r}")
        if not self.los_range_m >= 0 or not self.base_cell_m > 0 or self.max_reflectors < 0:
            raise ConfigError("los_range_m/base_cell_m/max_reflectors: need >= 0, > 0, >= 0")


# --------------------------------------------------------------------------------------- beam sampling
@dataclass(frozen=True)
class BeamRays:
    """Beam rays in the body frame: directions (n, 3) unit, solid angle per ray (n,) sr, density q (n,)."""

    directions: np.ndarray
    solid_angle_sr: np.ndarray


def _frame(axis: np.ndarray) -> np.ndarray:
    z = axis / np.linalg.norm(axis)
    ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(ref, z)
    x /= np.linalg.norm(x)
    return np.vstack([x, np.cross(z, x), z])


_BEAM_CACHE: dict = {}


def beam_rays(tx_pattern, rx_pattern, n_rays: int, uniform_fraction: float = 0.1, support_level: float = 1e-6,
              n_grid: int = 2048, n_azimuth: int = 8) -> BeamRays:
    """Deterministic beam rays with density proportional to the two-way pattern (see the module docstring).

    The pdf per steradian is q(psi) = (1 - f) g2(psi) / int g2 dOmega + f / Omega_s over the support
    psi <= psi_s (g2 the azimuth-averaged G_t G_r, f = ``uniform_fraction``, Omega_s = 2 pi (1 - cos psi_s));
    ray i sits at psi_i = CDF^-1((i + 1/2) / n), azimuth i times the golden angle, and carries
    dOmega_i = 1 / (n q(psi_i)), so sum_i f(dir_i) dOmega_i estimates int f dOmega.

    Results are memoised per (patterns, settings) when the patterns are hashable (frozen dataclasses): a
    pure function of its arguments, so the cache changes no number.
    """
    try:
        key = (tx_pattern, rx_pattern, int(n_rays), float(uniform_fraction), float(support_level), n_grid, n_azimuth)
        hit = _BEAM_CACHE.get(key)
    except TypeError:
        key, hit = None, None
    if hit is not None:
        return hit
    rays = _beam_rays(tx_pattern, rx_pattern, n_rays, uniform_fraction, support_level, n_grid, n_azimuth)
    if key is not None:
        if len(_BEAM_CACHE) > 64:
            _BEAM_CACHE.clear()
        _BEAM_CACHE[key] = rays
    return rays


def _beam_rays(tx_pattern, rx_pattern, n_rays, uniform_fraction, support_level, n_grid, n_azimuth) -> BeamRays:
    axis = np.asarray(getattr(tx_pattern, "boresight", (0.0, 0.0, 1.0)), dtype=float)
    frame = _frame(axis)
    psi = np.linspace(0.0, 0.5 * math.pi, n_grid)
    az = (np.arange(n_azimuth) + 0.5) * 2.0 * math.pi / n_azimuth
    local = np.stack([np.sin(psi)[:, None] * np.cos(az)[None, :], np.sin(psi)[:, None] * np.sin(az)[None, :],
                      np.broadcast_to(np.cos(psi)[:, None], (n_grid, n_azimuth))], axis=-1)
    dirs = local.reshape(-1, 3) @ frame
    g2 = (tx_pattern.gain_direction(dirs) * rx_pattern.gain_direction(dirs)).reshape(n_grid, n_azimuth).mean(axis=1)
    if not np.all(np.isfinite(g2)) or g2.max() <= 0:
        raise ConfigError("tx_pattern/rx_pattern: two-way gain must be finite and positive somewhere in front")
    above = np.flatnonzero(g2 >= support_level * g2.max())
    i_max = min(int(above[-1]) + 1, n_grid - 1)
    psi_s = psi[i_max]
    psi, g2 = psi[: i_max + 1], g2[: i_max + 1]
    omega_s = 2.0 * math.pi * (1.0 - math.cos(psi_s))
    s = np.sin(psi)
    norm = np.sum(0.5 * (g2[1:] * s[1:] + g2[:-1] * s[:-1]) * np.diff(psi)) * 2.0 * math.pi
    q = (1.0 - uniform_fraction) * g2 / norm + uniform_fraction / omega_s
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] * s[1:] + q[:-1] * s[:-1]) * np.diff(psi))]) * 2 * math.pi
    cdf /= cdf[-1]
    u = (np.arange(n_rays) + 0.5) / n_rays
    psi_i = np.interp(u, cdf, psi)
    q_i = np.interp(psi_i, psi, q)
    phi_i = np.arange(n_rays) * _GOLDEN_ANGLE
    loc = np.column_stack([np.sin(psi_i) * np.cos(phi_i), np.sin(psi_i) * np.sin(phi_i), np.cos(psi_i)])
    weights = 1.0 / (n_rays * q_i)
    return BeamRays(loc @ frame, weights)


# -------------------------------------------------------------------------------------------- hashing
def _mix64(x: np.ndarray) -> np.ndarray:
    """SplitMix64 finaliser (Steele, Lea & Flood 2014) on uint64 arrays: a bijective avalanche hash."""
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


def cell_hash(seed: int, triangle: np.ndarray, level: np.ndarray, ia: np.ndarray, ib: np.ndarray, stream: int
              ) -> np.ndarray:
    """Uniform [0, 1) numbers fixed by (scene seed, triangle, level, cell (ia, ib), stream): (n,) float."""
    with np.errstate(over="ignore"):
        h = _mix64(np.full(np.shape(triangle), np.uint64(seed & 0xFFFFFFFFFFFFFFFF)) + np.uint64(0x9E3779B97F4A7C15))
        for part in (triangle, level, ia, ib, np.full(np.shape(triangle), stream)):
            h = _mix64(h ^ np.asarray(part).astype(np.int64).view(np.uint64))
    return (h >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)


def _canonical_normals(normal: np.ndarray) -> np.ndarray:
    """Flip normals so the first non-zero of (z, y, x) is positive: a sign fixed by the facet, not the viewer."""
    key = np.where(np.abs(normal[:, 2]) > 1e-12, normal[:, 2], np.where(np.abs(normal[:, 1]) > 1e-12,
                                                                         normal[:, 1], normal[:, 0]))
    return np.where((key < 0)[:, None], -normal, normal)


def _plane_axes(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ref = np.where((np.abs(n[:, 0]) < 0.9)[:, None], [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = np.cross(ref, n)
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    return e1, np.cross(n, e1)


def _dot(a, b):
    """Dot products of 3-vectors along the last axis (broadcast), component by component: 1.5 to 3 times
    faster than ``np.einsum("...i,...i->...")`` for rows of three, whose inner loop is a general sum of
    products per row (and than ``(a * b).sum(-1)``, whose loops run three elements at a time); within a
    rounding of it."""
    s = a[..., 0] * b[..., 0]
    s += a[..., 1] * b[..., 1]
    s += a[..., 2] * b[..., 2]
    return s


def _rows(a: np.ndarray, index: np.ndarray) -> np.ndarray:
    """a[index] along the first axis for an integer index array or a boolean mask: np.take / np.compress,
    several times faster than fancy indexing for rows of three (same values)."""
    index = np.asarray(index)
    return np.compress(index, a, axis=0) if index.dtype == bool else np.take(a, index, axis=0)


def _unit(v):
    """Unit vectors and norms of v (..., 3), normalised in place: pass a temporary (every caller here does;
    a fresh large temporary costs its page faults, about as much as the arithmetic). Each component times
    the reciprocal norm: a (..., 3) by (..., 1) broadcast runs its loops three elements at a time, 1.5 times
    slower for these rows."""
    norm = np.sqrt(_dot(v, v))
    inv = 1.0 / np.where(norm > 0, norm, 1.0)
    for k in range(3):
        v[..., k] *= inv
    return v, norm


# ------------------------------------------------------------------------------------------ the stage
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


@dataclass(frozen=True)
class Scatterers:
    """The scatterers a frame evaluates (flat arrays over scatterers, scene frame).

    position (m, 3) metres; normal (m, 3) unit, facing the transmitter; area_m2 (m,); phase_rad (m,);
    material (m,) int; object (m,) int; triangle (m,) int; foot (m,) bool: on the foot point of its plane;
    plane_normal (m, 3), plane_offset (m,): the facet plane n . x = offset (canonical sign); cell_m (m,) metres.
    """

    position: np.ndarray
    normal: np.ndarray
    area_m2: np.ndarray
    phase_rad: np.ndarray
    material: np.ndarray
    object: np.ndarray
    triangle: np.ndarray
    foot: np.ndarray
    plane_normal: np.ndarray
    plane_offset: np.ndarray
    cell_m: np.ndarray


def _hits_object(hits, n):
    obj = getattr(hits, "object", None)
    return np.full(n, -1, dtype=np.int64) if obj is None else np.asarray(obj, dtype=np.int64)


def select_scatterers(scene, tx_world: np.ndarray, dirs_world: np.ndarray, solid_angle: np.ndarray, seed: int,
                      base_cell_m: float = 1.0) -> tuple[Scatterers, object]:
    """Cast the beam rays and map them to the terrain's scatterers (steps 1-2 of the module docstring).

    Returns the scatterers and the beam-ray hits.
    """
    n = len(dirs_world)
    origins = np.broadcast_to(tx_world, (n, 3))
    hits = scene.cast(np.ascontiguousarray(origins), dirs_world)
    dist = np.asarray(hits.distance, dtype=float)
    ok = np.isfinite(dist) & (np.asarray(hits.triangle) >= 0)
    if not np.any(ok):
        return _empty_scatterers(), hits
    idx = np.flatnonzero(ok)
    point = np.asarray(hits.point, dtype=float)[idx]
    normal_view = np.asarray(hits.normal, dtype=float)[idx]
    tri = np.asarray(hits.triangle, dtype=np.int64)[idx]
    mat = np.asarray(hits.material, dtype=np.int64)[idx]
    obj = _hits_object(hits, n)[idx]
    cos_i = np.abs(_dot(normal_view, dirs_world[idx]))
    keep = cos_i > 1e-9
    idx, point, normal_view, tri, mat, obj, cos_i = (
        _rows(a, keep) for a in (idx, point, normal_view, tri, mat, obj, cos_i))
    area = dist[idx] ** 2 * solid_angle[idx] / cos_i
    omega = solid_angle[idx].copy()

    nc = _canonical_normals(normal_view)
    offset = _dot(nc, point)
    # foot rays: the foot of the perpendicular from the transmitter onto each facet plane the beam hit is
    # the stationary point of the path length; a ray to it shares the area of the nearest beam ray there
    scale = float(np.max(dist[idx])) + 1.0
    g_first, g_inv = _plane_groups(nc, offset, scale)
    gn, gd = nc[g_first], offset[g_first]
    foot = tx_world[None, :] - (_dot(gn, tx_world[None, :]) - gd)[:, None] * gn
    fdir, fr = _unit(foot - tx_world[None, :])
    dots = _dot(dirs_world[idx], fdir[g_inv])
    order = np.lexsort((-dots, g_inv))
    head = np.ones(len(order), dtype=bool)
    head[1:] = g_inv[order][1:] != g_inv[order][:-1]
    nearest = order[head]  # per group (groups are sorted 0..G-1), the beam hit closest in angle to the foot
    near_enough = (1.0 - dots[nearest] <= solid_angle[idx][nearest]) & (fr > 0)
    if np.any(near_enough):
        gi = np.flatnonzero(near_enough)
        fh = scene.cast(np.ascontiguousarray(np.broadcast_to(tx_world, (len(gi), 3))), fdir[gi])
        fd = np.asarray(fh.distance, dtype=float)
        landed = np.isfinite(fd) & (np.abs(fd - fr[gi]) <= 1e-9 * fr[gi] + 1e-9)
        gi, sel = gi[landed], np.flatnonzero(landed)
        if len(gi):
            src = nearest[gi]
            share = 0.5 * area[src]
            area[src] = share
            omega[src] *= 0.5
            omega = np.concatenate([omega, omega[src]])
            f_norm = np.asarray(fh.normal, dtype=float)[sel]
            point = np.concatenate([point, foot[gi]])
            normal_view = np.concatenate([normal_view, f_norm])
            tri = np.concatenate([tri, np.asarray(fh.triangle, dtype=np.int64)[sel]])
            mat = np.concatenate([mat, np.asarray(fh.material, dtype=np.int64)[sel]])
            obj = np.concatenate([obj, _hits_object(fh, len(fd))[sel]])
            area = np.concatenate([area, share])
            nc_f = _canonical_normals(f_norm)
            nc = np.concatenate([nc, nc_f])
            offset = np.concatenate([offset, _dot(nc_f, foot[gi])])
    e1, e2 = _plane_axes(nc)
    # cell side from the ray tube's cross-section R sqrt(dOmega), not from the (elongated) inclined patch:
    # a cell never reaches far from the hits that select it
    tube = np.linalg.norm(point - tx_world[None, :], axis=1) * np.sqrt(omega)
    level = np.clip(np.rint(np.log2(np.maximum(tube, 1e-9) / base_cell_m)), -30, 40).astype(np.int64)
    cell = base_cell_m * np.exp2(level.astype(float))
    a, b = _dot(e1, point), _dot(e2, point)
    ia, ib = np.floor(a / cell).astype(np.int64), np.floor(b / cell).astype(np.int64)

    first, inverse = _unique_rows(tri, level, ia, ib)
    m = len(first)
    area_s = np.bincount(inverse, weights=area, minlength=m)
    t_s, l_s, ia_s, ib_s = tri[first], level[first], ia[first], ib[first]
    cell_s = cell[first]
    ju = cell_hash(seed, t_s, l_s, ia_s, ib_s, 0)
    jv = cell_hash(seed, t_s, l_s, ia_s, ib_s, 1)
    phase = 2.0 * math.pi * cell_hash(seed, t_s, l_s, ia_s, ib_s, 2)
    n_s, e1_s, e2_s, d_s = nc[first], e1[first], e2[first], offset[first]
    pos = d_s[:, None] * n_s + ((ia_s + ju) * cell_s)[:, None] * e1_s + ((ib_s + jv) * cell_s)[:, None] * e2_s
    # the cell holding the foot of the perpendicular from the transmitter carries its scatterer there
    foot = tx_world[None, :] - (_dot(n_s, tx_world[None, :]) - d_s)[:, None] * n_s
    on_foot = (np.floor(_dot(e1_s, foot) / cell_s).astype(np.int64) == ia_s) & (
        np.floor(_dot(e2_s, foot) / cell_s).astype(np.int64) == ib_s)
    pos = np.where(on_foot[:, None], foot, pos)
    # visible from the transmitter, on a surface: a ray towards it must land on it
    u, r = _unit(pos - tx_world[None, :])
    check = scene.cast(np.ascontiguousarray(np.broadcast_to(tx_world, pos.shape)), u)
    good = np.abs(np.asarray(check.distance) - r) <= 1e-9 * r + 1e-9
    pos = np.where(good[:, None], pos, point[first])
    on_foot &= good
    normal_s = normal_view[first]
    return Scatterers(pos, normal_s, area_s, phase, mat[first], obj[first], t_s, on_foot, n_s, d_s, cell_s), hits


def _plane_groups(normal: np.ndarray, offset: np.ndarray, scale_m: float):
    """Group coplanar facets: (first index, inverse) over planes quantized to 1e-9 in normal and
    1e-9 * scale in offset."""
    qn = np.rint(normal * 1e9).astype(np.int64)
    qd = np.rint(offset / (1e-9 * scale_m + 1e-12)).astype(np.int64)
    return _unique_rows(qn[:, 0], qn[:, 1], qn[:, 2], qd)


def _unique_rows(*columns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique rows of int64 columns through a 64-bit hash (SplitMix64 chain; a collision among 10^5 rows has
    probability ~1e-10): (index of the first row of each group, group of every row), groups in hash order."""
    with np.errstate(over="ignore"):
        h = np.full(len(columns[0]), np.uint64(0x243F6A8885A308D3))
        for col in columns:
            h = _mix64(h ^ np.asarray(col, dtype=np.int64).view(np.uint64))
    _, first, inverse = np.unique(h, return_index=True, return_inverse=True)
    return first, inverse.reshape(-1)


def _empty_scatterers() -> Scatterers:
    z3, z = np.zeros((0, 3)), np.zeros(0)
    zi = np.zeros(0, dtype=np.int64)
    return Scatterers(z3, z3, z, z, zi, zi, zi, np.zeros(0, dtype=bool), z3, z, z)


@dataclass(frozen=True)
class _Reflectors:
    normal: np.ndarray  # (p, 3) canonical
    offset: np.ndarray  # (p,)
    material: np.ndarray
    object: np.ndarray
    lo: np.ndarray  # (p, 3) bounding box of the beam hits on the plane, with a margin
    hi: np.ndarray


def _reflectors(sc: Scatterers, max_reflectors: int, scale_m: float, weight: np.ndarray) -> _Reflectors:
    """Reflector planes: coplanar scatterer facets grouped, ranked by the direct power they return
    (``weight`` per scatterer), the ``max_reflectors`` strongest kept."""
    if len(sc.area_m2) == 0 or max_reflectors == 0:
        z = np.zeros((0, 3))
        return _Reflectors(z, np.zeros(0), np.zeros(0, np.int64), np.zeros(0, np.int64), z, z)
    qn = np.rint(sc.plane_normal * 1e9).astype(np.int64)
    qd = np.rint(sc.plane_offset / (1e-9 * scale_m + 1e-9)).astype(np.int64)
    first, inverse = _unique_rows(qn[:, 0], qn[:, 1], qn[:, 2], qd, sc.material)
    n_groups = len(first)
    total = np.bincount(inverse, weights=weight)
    order = np.argsort(-total, kind="stable")[:max_reflectors]
    # box of the kept groups' scatterers: their members sorted by rank, then one reduceat per quantity
    rank = np.full(n_groups, -1)
    rank[order] = np.arange(len(order))
    r = rank[inverse]
    members = np.flatnonzero(r >= 0)
    members = members[np.argsort(r[members], kind="stable")]
    starts = np.flatnonzero(np.diff(r[members], prepend=-1))
    pos = np.take(sc.position, members, axis=0)
    lo = np.minimum.reduceat(pos, starts, axis=0)
    hi = np.maximum.reduceat(pos, starts, axis=0)
    # reflection points are searched within the beam-lit part of the plane, grown by two of its largest cells
    largest = np.maximum.reduceat(sc.cell_m[members], starts)
    margin = 2.0 * largest + 1e-9 * scale_m
    f = first[order]
    return _Reflectors(sc.plane_normal[f], sc.plane_offset[f], sc.material[f], sc.object[f],
                       lo - margin[:, None], hi + margin[:, None])


def _material_table(materials: Mapping[int, RadioMaterial], ids: np.ndarray):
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


def _fresnel_one(cos_incidence: np.ndarray, permittivity: complex, polarization: str) -> np.ndarray:
    """Gamma_TE or Gamma_TM of :func:`fresnel_coefficients` alone (the propagation uses one polarization)."""
    c = np.clip(np.asarray(cos_incidence, dtype=float), 0.0, 1.0)
    root = np.sqrt(permittivity - (1.0 - c**2) + 0j)
    if polarization == "te":
        return (c - root) / (c + root)
    return -((permittivity * c - root) / (permittivity * c + root))


def _gamma(materials, mat_ids, cos_inc, polarization):
    present = _material_ids(mat_ids)
    if len(present) == 1:
        return np.asarray(_fresnel_one(cos_inc, materials[int(present[0])].permittivity, polarization), dtype=complex)
    out = np.zeros(len(mat_ids), dtype=complex)
    for mid in present:
        sel = mat_ids == mid
        out[sel] = _fresnel_one(cos_inc[sel], materials[int(mid)].permittivity, polarization)
    return out


def _class_of(materials, mat_ids):
    mat_ids = np.asarray(mat_ids, dtype=np.int64)
    if len(mat_ids) == 0:
        return np.zeros(0, np.int64)
    lut = np.full(max(max(materials), int(mat_ids.max())) + 1, target_class_index("other"), dtype=np.int64)
    for k, mat in materials.items():
        lut[int(k)] = target_class_index(mat.target_class)
    return lut[mat_ids]


def _gain(pattern, vec_scene, rot):
    """Gain of a pattern towards scene-frame vectors (n, 3): with the pattern's boresight turned into the
    scene frame where it offers that (``gain_rotated``), else the vectors rotated into the body frame."""
    rotated = getattr(pattern, "gain_rotated", None)
    if rotated is not None:
        return np.asarray(rotated(vec_scene, rot), dtype=float)
    return np.asarray(pattern.gain_direction(vec_scene @ rot), dtype=float)


def _pattern_groups(front: RadarFrontEnd) -> tuple[tuple, np.ndarray]:
    """The distinct receive patterns (by identity) and each element's index among them, (n_e,) int."""
    distinct: list = []
    group = np.empty(front.n_elements, dtype=np.int64)
    for e, pat in enumerate(front.rx_patterns):
        for g, q in enumerate(distinct):
            if q is pat:
                group[e] = g
                break
        else:
            group[e] = len(distinct)
            distinct.append(pat)
    return tuple(distinct), group


def _rx_gain(front: RadarFrontEnd, element: np.ndarray, vec_scene: np.ndarray, rot) -> np.ndarray:
    """Receive gain of each (element, scene-frame vector) pair: one pattern evaluation per distinct
    pattern (an array's elements share one), not one per element."""
    distinct, group = _pattern_groups(front)
    if len(distinct) == 1:
        return _gain(distinct[0], vec_scene, rot)
    out = np.zeros(len(element))
    g_of = group[element]
    for g, pat in enumerate(distinct):
        sel = np.flatnonzero(g_of == g)
        if sel.size:
            out[sel] = _gain(pat, _rows(vec_scene, sel), rot)
    return out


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
    settings = settings or PropagationSettings()
    if not isinstance(seed, int | np.integer) or seed < 0:
        raise ConfigError(f"seed: must be a non-negative integer, got {seed!r}")
    counter = _Counter(scene)
    rot = pose.body_to_scene
    tx = pose.position_m + rot @ front.tx_position_m
    rx = pose.position_m + front.rx_positions_m @ rot.T
    omega = rot @ pose.angular_rate_rad_s
    v_tx = pose.velocity_m_s + np.cross(omega, tx - pose.position_m)
    v_rx = pose.velocity_m_s + np.cross(omega, rx - pose.position_m)
    lam = front.wavelength_m
    loss = 10.0 ** (front.loss_db / 10.0)
    c = SPEED_OF_LIGHT_M_S
    n_e = front.n_elements

    beam = beam_rays(front.tx_pattern, front.rx_patterns[0], int(settings.n_rays), settings.uniform_fraction,
                     settings.support_level)
    dirs = beam.directions @ rot.T
    sc, _ = select_scatterers(counter, tx, dirs, beam.solid_angle_sr, int(seed), settings.base_cell_m)
    _material_table(materials, sc.material)
    m = len(sc.area_m2)

    # the object directly below the transmitter (the landing paper's LOS) and its vertical distance
    below = counter.cast(tx[None, :], np.array([[0.0, 0.0, -1.0]]))
    below_obj = int(_hits_object(below, 1)[0]) if np.isfinite(below.distance[0]) else -2
    below_h = float(below.distance[0])

    parts = []
    # ---------------------------------------------------------------------- direct backscatter
    vt, rt = _unit(sc.position - tx[None, :])  # tx -> scatterer
    cos_t = np.clip(-_dot(sc.normal, vt), 0.0, 1.0)
    sig = _sigma0(materials, sc.material, cos_t) if m else np.zeros(0)
    g_t = _gain(front.tx_pattern, vt, rot) if m else np.zeros(0)
    # every scatterer against every element, flat in (scatterer, element) order; occlusion rays for the pairs
    # on the scatterer's front side, the rest of the path only for the visible ones
    # element -> scatterer unit vectors in column layout (coordinate, element, scatterer), so the broadcasts
    # run along the scatterers: pair s * n_e + e is column e * m + s
    vr_c = (np.ascontiguousarray(sc.position.T)[:, None, :] - rx.T[:, :, None]).reshape(3, -1)
    rr_c = np.sqrt(vr_c[0] * vr_c[0] + vr_c[1] * vr_c[1] + vr_c[2] * vr_c[2])
    vr_c /= np.where(rr_c > 0, rr_c, 1.0)
    nrm_c = np.ascontiguousarray(sc.normal.T)[:, None, :]
    v3 = vr_c.reshape(3, n_e, m)
    facing = nrm_c[0] * v3[0] + nrm_c[1] * v3[1] + nrm_c[2] * v3[2]  # (n_e, m)
    front_side = np.flatnonzero((facing < 0).T)
    vis = np.zeros(m * n_e, dtype=bool)
    if len(front_side):
        s_f, e_f = np.divmod(front_side, n_e)
        vis[front_side] = ~np.asarray(counter.occluded(_rows(sc.position, s_f), _rows(rx, e_f)))
    pair = np.flatnonzero(vis)
    s_idx, e_idx = np.divmod(pair, n_e)
    col = e_idx * m + s_idx
    vr, rr = np.take(vr_c, col, axis=1).T, rr_c[col]
    g_r = _rx_gain(front, e_idx, vr, rot)
    g_r_all = np.zeros(m * n_e)  # receive gain towards each visible scatterer (the double bounces reuse it)
    g_r_all[pair] = g_r
    power = (front.tx_power_w * lam**2 * g_t[s_idx] * g_r * sig[s_idx] * sc.area_m2[s_idx]
             / (FOUR_PI_CUBED * rt[s_idx] ** 2 * rr**2 * loss))
    keep = np.flatnonzero(power > 0)
    s_idx, e_idx, vr, rr, power = s_idx[keep], e_idx[keep], _rows(vr, keep), rr[keep], power[keep]
    rt_k = rt[s_idx]
    vt_vtx = _dot(vt, v_tx[None, :])  # per scatterer, shared by its elements
    v3 = vr_c.reshape(3, n_e, m)
    vr_vrx = (v3[0] * v_rx[:, 0, None] + v3[1] * v_rx[:, 1, None] + v3[2] * v_rx[:, 2, None]).reshape(-1)
    rate = (-vt_vtx[s_idx] - vr_vrx[e_idx * m + s_idx]) / c
    cls = _class_of(materials, sc.material)
    obj_k = sc.object[s_idx]
    phasor = cis(sc.phase_rad)  # each scatterer's e^{j phase}, shared by all its paths
    parts.append(dict(element=e_idx, delay_s=(rt_k + rr) / c, delay_rate=rate,
                      amplitude=np.sqrt(power) * phasor[s_idx], direction=vr @ rot,
                      bounces=np.ones(len(s_idx), np.int64), target_class=cls[s_idx], object_id=obj_k,
                      point=_rows(sc.position, s_idx),
                      is_los=(obj_k == below_obj) & (rt_k - below_h <= settings.los_range_m)))
    vis_se = vis.reshape(m, n_e) if m else np.zeros((0, n_e), dtype=bool)

    refl = _reflectors(sc, settings.max_reflectors, float(np.max(rt, initial=1.0)), g_t * sig * sc.area_m2 / rt**4)
    if len(refl.offset):
        _material_table(materials, refl.material)
    # ------------------------------------------------------------------ near-nadir specular paths
    spec = np.array([materials[int(k)].near_nadir == "specular" for k in refl.material], dtype=bool)
    if np.any(spec):
        parts.append(_specular_single(counter, materials, front, refl, spec, tx, rx, v_tx, v_rx, rot, lam, loss,
                                      settings, below_obj, below_h))
    # ---------------------------------------------------------------------- double bounces
    if settings.max_bounces >= 2 and len(refl.offset) and m:
        parts.extend(_double_bounces(counter, materials, front, sc, refl, tx, rx, v_tx, v_rx, rot, lam, loss,
                                     settings, sig, g_t, rt, vt_vtx, vis_se, (vr_c, rr_c, g_r_all, vr_vrx),
                                     phasor))
    if settings.max_bounces >= 2 and int(spec.sum()) >= 2:
        parts.append(_double_specular(counter, materials, front, refl, spec, tx, rx, v_tx, v_rx, rot, lam, loss,
                                      settings))

    cat = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    paths = PathSet(n_elements=n_e, **cat)
    if not return_stats:
        return paths
    stats = {"beam_rays": int(settings.n_rays), "cast_rays": counter.cast_rays,
             "occlusion_rays": counter.occlusion_rays, "rays": counter.cast_rays + counter.occlusion_rays,
             "scatterers": m, "reflectors": len(refl.offset), "paths": paths.n_paths}
    return paths, stats


def _on_plane(hits, refl: _Reflectors, j: np.ndarray, expected: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Whether the hits land at the expected distance on reflector plane j."""
    d = np.asarray(hits.distance, dtype=float)
    ok = np.isfinite(d) & (np.abs(d - expected) <= 1e-7 * scale + 1e-7)
    at = np.flatnonzero(ok)  # the normal test only where the distance matched
    nh = _rows(np.asarray(hits.normal, dtype=float), at)
    ok[at] = np.abs(np.abs(_dot(nh, _rows(refl.normal, j[at]))) - 1.0) < 1e-9
    return ok


def _specular_single(counter, materials, front, refl, spec, tx, rx, v_tx, v_rx, rot, lam, loss, settings,
                     below_obj, below_h):
    """Coherent Fresnel reflection tx -> plane -> element for 'specular' materials (image method)."""
    j_all = np.flatnonzero(spec)
    n_e = front.n_elements
    jj = np.repeat(j_all, n_e)
    ee = np.tile(np.arange(n_e), len(j_all))
    n, d = refl.normal[jj], refl.offset[jj]
    s_t = _dot(n, tx[None, :]) - d
    s_e = _dot(n, rx[ee]) - d
    ok = s_t * s_e > 0
    t_img = tx[None, :] - 2.0 * s_t[:, None] * n
    frac = s_e / (s_e + s_t)
    q = rx[ee] + frac[:, None] * (t_img - rx[ee])
    ok &= np.all((q >= refl.lo[jj]) & (q <= refl.hi[jj]), axis=1)
    u_eq, r_eq = _unit(q - rx[ee])
    res = _empty_parts()
    if not np.any(ok):
        return res
    hits = counter.cast(rx[ee][ok], u_eq[ok])
    good = np.zeros(len(jj), dtype=bool)
    good[ok] = _on_plane(hits, refl, jj[ok], r_eq[ok], r_eq[ok])
    if np.any(good):
        good[good] = ~np.asarray(counter.occluded(np.broadcast_to(tx, (good.sum(), 3)).copy(), q[good]))
    u_tq, r_tq = _unit(q - tx[None, :])
    cos_inc = np.abs(_dot(n, u_tq))
    gam = _gamma(materials, refl.material[jj], cos_inc, settings.polarization)
    length = r_tq + r_eq
    power = (front.tx_power_w * _gain(front.tx_pattern, u_tq, rot) * _rx_gain(front, ee, u_eq, rot) * lam**2
             * np.abs(gam) ** 2 / (FOUR_PI_SQUARED * length**2 * loss))
    good &= power > 0
    t_img_v = v_tx[None, :] - 2.0 * _dot(v_tx[None, :], n)[:, None] * n
    u_img, _ = _unit(t_img - rx[ee])
    rate = (_dot(u_img, t_img_v) - _dot(u_img, v_rx[ee])) / SPEED_OF_LIGHT_M_S
    los = (refl.object[jj] == below_obj) & (r_tq - below_h <= settings.los_range_m)
    return dict(element=ee[good], delay_s=length[good] / SPEED_OF_LIGHT_M_S, delay_rate=rate[good],
                amplitude=np.sqrt(power[good]) * cis(np.angle(gam[good])), direction=u_eq[good] @ rot,
                bounces=np.ones(good.sum(), np.int64), target_class=_class_of(materials, refl.material[jj][good]),
                object_id=refl.object[jj][good], point=q[good], is_los=los[good])


def _mirror(points: np.ndarray, normal: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """Points (n, 3) mirrored in planes n . x = offset (n, 3), (n,)."""
    return points - 2.0 * (_dot(normal, points) - offset)[:, None] * normal


def _mirror_vec(vectors: np.ndarray, normal: np.ndarray) -> np.ndarray:
    return vectors - 2.0 * _dot(normal, vectors)[:, None] * normal


def _double_specular(counter, materials, front, refl, spec, tx, rx, v_tx, v_rx, rot, lam, loss, settings):
    """Two Fresnel reflections tx -> A -> B -> element between 'specular' reflector planes (image method).

    E_B is the element mirrored in B, E_BA that image mirrored in A; the path is the straight line
    tx -> E_BA unfolded: Q1 where it crosses A, Q2 where Q1 -> E_B crosses B, length |tx - E_BA|, power
    P_t G_t G_r lambda^2 |Gamma_A Gamma_B|^2 / ((4 pi)^2 L^2 L_s). For a dihedral (ground and wall) seen by a
    monostatic radar, Q1 = Q2 = the corner and L = twice the distance to the corner line.
    """
    c = SPEED_OF_LIGHT_M_S
    ids = np.flatnonzero(spec)
    a_idx, b_idx = np.meshgrid(ids, ids, indexing="ij")
    a_idx, b_idx = a_idx.ravel(), b_idx.ravel()
    distinct = np.abs(_dot(refl.normal[a_idx], refl.normal[b_idx])) < 1.0 - 1e-9
    a_idx, b_idx = a_idx[distinct], b_idx[distinct]
    n_e = front.n_elements
    ja, jb = np.repeat(a_idx, n_e), np.repeat(b_idx, n_e)
    ee = np.tile(np.arange(n_e), len(a_idx))
    na, da, nb, db = refl.normal[ja], refl.offset[ja], refl.normal[jb], refl.offset[jb]
    e = rx[ee]
    e_b = _mirror(e, nb, db)
    e_ba = _mirror(e_b, na, da)
    t = np.broadcast_to(tx, e.shape)
    s_t, s_img = _dot(na, t) - da, _dot(na, e_ba) - da
    ok = (s_t * s_img < 0) & (np.abs(s_t) > 1e-9)
    with np.errstate(divide="ignore", invalid="ignore"):
        q1 = t + (s_t / (s_t - s_img))[:, None] * (e_ba - t)
        s_q1, s_eb = _dot(nb, q1) - db, _dot(nb, e_b) - db
        frac = np.where(np.abs(s_q1 - s_eb) > 0, s_q1 / (s_q1 - s_eb), 0.0)
    ok &= (s_q1 * s_eb <= 0) & np.isfinite(frac)
    q2 = q1 + np.clip(frac, 0.0, 1.0)[:, None] * (e_b - q1)
    ok &= np.all((q1 >= refl.lo[ja]) & (q1 <= refl.hi[ja]) & (q2 >= refl.lo[jb]) & (q2 <= refl.hi[jb]), axis=1)
    res = _empty_parts()
    if not np.any(ok):
        return res
    idx = np.flatnonzero(ok)
    u1, r1 = _unit(q1[idx] - tx[None, :])
    h1 = counter.cast(np.broadcast_to(tx, (len(idx), 3)).copy(), u1)
    good = np.abs(np.asarray(h1.distance, dtype=float) - r1) <= 1e-7 * r1 + 1e-7
    u12, r12 = _unit(q2[idx] - q1[idx])
    leg = good & (r12 > 1e-6 * (1.0 + r1))
    if np.any(leg):
        step = 1e-9 * r12[leg] + 1e-9
        h2 = counter.cast(q1[idx][leg] + u12[leg] * step[:, None], u12[leg])
        good[leg] = np.abs(np.asarray(h2.distance, dtype=float) - (r12[leg] - step)) <= 1e-7 * r12[leg] + 1e-7
    if np.any(good):
        good[good] = ~np.asarray(counter.occluded(q2[idx][good], e[idx][good]))
    idx = idx[good]
    if len(idx) == 0:
        return res
    u_t1, _ = _unit(q1[idx] - tx[None, :])
    u_e2, _ = _unit(q2[idx] - e[idx])
    length = np.linalg.norm(e_ba[idx] - tx[None, :], axis=1)
    gam_a = _gamma(materials, refl.material[ja[idx]], np.abs(_dot(na[idx], u_t1)), settings.polarization)
    gam_b = _gamma(materials, refl.material[jb[idx]], np.abs(_dot(nb[idx], u_e2)), settings.polarization)
    power = (front.tx_power_w * _gain(front.tx_pattern, u_t1, rot) * _rx_gain(front, ee[idx], u_e2, rot) * lam**2
             * np.abs(gam_a * gam_b) ** 2 / (FOUR_PI_SQUARED * length**2 * loss))
    v_img = _mirror_vec(_mirror_vec(v_rx[ee[idx]], nb[idx]), na[idx])
    u_l, _ = _unit(e_ba[idx] - tx[None, :])
    rate = (-_dot(u_l, v_tx[None, :]) + _dot(u_l, v_img)) / c
    live = power > 0
    return dict(element=ee[idx][live], delay_s=(length / c)[live], delay_rate=rate[live],
                amplitude=(np.sqrt(power) * cis(np.angle(gam_a * gam_b)))[live], direction=(u_e2 @ rot)[live],
                bounces=np.full(int(live.sum()), 2, np.int64),
                target_class=_class_of(materials, refl.material[jb[idx]][live]),
                object_id=refl.object[jb[idx]][live], point=q2[idx][live], is_los=np.zeros(int(live.sum()), bool))


def _unit_phase(gam: np.ndarray, abs_gam: np.ndarray) -> np.ndarray:
    """Gamma / |Gamma| (0 where Gamma is): e^{j arg Gamma} without the arctangent."""
    return gam / np.where(abs_gam > 0, abs_gam, 1.0)


def _empty_parts():
    z = np.zeros(0)
    zi = np.zeros(0, dtype=np.int64)
    return dict(element=zi, delay_s=z, delay_rate=z, amplitude=z.astype(complex), direction=np.zeros((0, 3)),
                bounces=zi, target_class=zi, object_id=zi, point=np.zeros((0, 3)), is_los=np.zeros(0, bool))


def _plane_screen(sc: Scatterers, refl: _Reflectors, s_sp: np.ndarray, s_xp: np.ndarray, img: np.ndarray,
                  cond: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(scatterer, plane) pairs whose specular point towards an image lies on the plane's beam-lit box.

    The point is q = s + f (X' - s), f = s_s / (s_s + s_x), on the segment from scatterer s to the image
    X' of a point X in plane P (X' = img[P], s_s and s_x the signed distances of s and X to P). Kept: the
    pairs with ``cond`` (m, p), q inside P's box grown by ``margin`` and q in front of the scatterer's facet.
    Evaluated on (coordinate, plane, scatterer) columns. Returns si, j (scatterer-major order) and q (K, 3).
    """
    pos_c = np.ascontiguousarray(sc.position.T)[:, None, :]  # (3, 1, m)
    lo, hi = (refl.lo - margin).T[:, :, None], (refl.hi + margin).T[:, :, None]  # (3, p, 1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s_ps = s_sp.T
        frac = s_ps / (s_ps + s_xp[:, None])  # (p, m)
        q = img.T[:, :, None] - pos_c
        q *= frac
        q += pos_c  # (3, p, m)
        # inside the box, coordinate by coordinate in place (an all() over the leading axis of a (3, p, m)
        # array is a slow strided reduction)
        keep = cond.T.copy()
        for k in range(3):
            keep &= q[k] >= lo[k]
            keep &= q[k] <= hi[k]
        nrm = np.ascontiguousarray(sc.normal.T)[:, None, :]
        facing = (q[0] - pos_c[0]) * nrm[0]
        facing += (q[1] - pos_c[1]) * nrm[1]
        facing += (q[2] - pos_c[2]) * nrm[2]
        keep &= facing > 0
    si, j = np.nonzero(keep.T)
    # the kept points by a flat gather (q[:, j, si], two index arrays after a slice, is several times slower)
    return si, j, np.take(q.reshape(3, -1), j * q.shape[2] + si, axis=1).T


def _double_bounces(counter, materials, front, sc, refl, tx, rx, v_tx, v_rx, rot, lam, loss, settings, sig, g_t,
                    rt, vt_vtx, vis_se, element_rays, phasor):
    """Diffuse + specular double bounces (module docstring, step 4): a list of path-array dicts.

    Candidates are screened on the (scatterer, reflector) matrix first (sides of the plane, reflection point
    inside the reflector's beam-hit box, facing the scatterer's normal); only survivors get rays.

    A path's phasor is the scatterer's e^{j phase} (``phasor``) times Gamma / |Gamma|: the phase
    phase + arg Gamma without an arctangent, a cosine and a sine per path.
    """
    c = SPEED_OF_LIGHT_M_S
    n_e = front.n_elements
    big_n, big_d = refl.normal, refl.offset
    s_sp = sc.position @ big_n.T - big_d[None, :]  # (m, p) signed distance of scatterers to the planes
    off_plane = np.abs(s_sp) > 1e-6 * (1.0 + rt[:, None])  # not on the reflector plane itself
    s_tp = big_n @ tx - big_d  # (p,)
    centre = rx.mean(axis=0)
    s_cp = big_n @ centre - big_d
    spread = float(np.max(np.linalg.norm(rx - centre, axis=1), initial=0.0))
    out = []

    # ---- wall -> ground -> receiver: tx -> Q on P -> s -> element ---------------------------------
    t_img_p = tx[None, :] - 2.0 * s_tp[:, None] * big_n  # (p, 3) transmitter mirrored in each plane
    si, j, q = _plane_screen(sc, refl, s_sp, s_tp, t_img_p,
                             off_plane & (s_sp * s_tp[None, :] > 0) & (np.abs(s_tp) > 1e-9)[None, :], 0.0)
    if len(si):
        n, pos, t_img = _rows(big_n, j), _rows(sc.position, si), _rows(t_img_p, j)
        u_sq, r_sq = _unit(q - pos)
        step = 1e-9 * r_sq + 1e-9
        hits = counter.cast(pos + u_sq * step[:, None], u_sq)
        good = _on_plane(hits, refl, j, r_sq - step, r_sq)
        if np.any(good):
            good[good] = ~np.asarray(counter.occluded(np.broadcast_to(tx, (int(good.sum()), 3)).copy(), _rows(q, good)))
        g_idx = np.flatnonzero(good)
        # per reflection (tx -> Q -> s) first, then per visible element: the element -> scatterer legs and
        # receive gains are the direct paths' own
        gs = np.take(si, g_idx)
        seen = np.take(vis_se, gs, axis=0)  # (G, n_e): rows by np.take, not fancy indexing
        flat = np.flatnonzero(seen)
        gk, ee = np.divmod(flat, n_e)
        if len(flat):
            gj = j[g_idx]
            gn, gu_sq = _rows(n, g_idx), _rows(u_sq, g_idx)
            u_tq, _ = _unit(_rows(q, g_idx) - tx[None, :])
            u_img, r_img = _unit(_rows(t_img, g_idx) - _rows(sc.position, gs))
            gam = _gamma(materials, refl.material[gj], np.abs(_dot(gn, gu_sq)), settings.polarization)
            sig_in = _sigma0(materials, sc.material[gs], np.clip(_dot(_rows(sc.normal, gs), gu_sq), 0.0, 1.0))
            g_tq = _gain(front.tx_pattern, u_tq, rot)
            # u . (v mirrored in the plane), v - 2 (v . n) n, without the mirrored (G, 3) rows
            rate_in = _dot(u_img, v_tx) - 2.0 * _dot(gn, v_tx) * _dot(u_img, gn)
            ss = gs[gk]
            se = ss * n_e + ee
            vr_c, rr_c, g_r_all, vr_vrx = element_rays
            col = ee * len(sc.area_m2) + ss
            u_er, r_er = np.take(vr_c, col, axis=1).T, rr_c[col]  # element -> scatterer
            cos_out = np.clip(-_dot(_rows(sc.normal, ss), u_er), 0.0, 1.0)
            sig_b = np.sqrt(sig_in[gk] * _sigma0(materials, sc.material[ss], cos_out))
            abs_gam = np.abs(gam)  # per reflection
            unit_gam = _unit_phase(gam, abs_gam)
            r_img = r_img[gk]
            power = (front.tx_power_w * lam**2 * g_tq[gk] * g_r_all[se]
                     * sig_b * sc.area_m2[ss] * abs_gam[gk] ** 2 / (FOUR_PI_CUBED * r_img**2 * r_er**2 * loss))
            live = np.flatnonzero(power > 0)
            rate = (rate_in[gk] - vr_vrx[col]) / c
            out.append(dict(element=ee[live], delay_s=((r_img + r_er) / c)[live], delay_rate=rate[live],
                            amplitude=np.sqrt(power[live]) * (unit_gam[gk[live]] * phasor[ss[live]]),
                            direction=_rows(u_er, live) @ rot, bounces=np.full(len(live), 2, np.int64),
                            target_class=_class_of(materials, sc.material[ss][live]),
                            object_id=sc.object[ss][live], point=_rows(sc.position, ss[live]),
                            is_los=np.zeros(len(live), bool)))

    # ---- ground -> wall -> receiver: tx -> s -> Q on P -> element ---------------------------------
    # screened with the array centre, then exact per element
    si, j, _ = _plane_screen(sc, refl, s_sp, s_cp, centre[None, :] - 2.0 * s_cp[:, None] * big_n,
                             off_plane & (s_sp * s_cp[None, :] > 0), spread)
    if len(si):
        # per (scatterer, plane) pair k and element e; the element images in every plane are fixed for the
        # frame, so nothing is repeated per element but the reflection point itself. Column layout
        # (coordinate, element, pair): every broadcast runs along the pairs, not three at a time.
        s_ep = rx @ big_n.T - big_d[None, :]  # (n_e, p) signed distance of the elements to the planes
        e_img_p = rx[None, :, :] - 2.0 * s_ep.T[:, :, None] * big_n[:, None, :]  # (p, n_e, 3)
        n_k = len(si)
        pos_c = np.ascontiguousarray(_rows(sc.position, si).T)  # (3, K)
        nrm_c = np.ascontiguousarray(_rows(sc.normal, si).T)
        s_s = np.take(s_sp.reshape(-1), si * s_sp.shape[1] + j)  # (K,): s_sp[si, j], as a flat gather
        s_e = np.take(s_ep, j, axis=1)  # (n_e, K)
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = s_s / (s_s + s_e)  # in (0, 1) where s and the element are on the same side
        w = np.take(np.ascontiguousarray(e_img_p.transpose(2, 1, 0)), j, axis=2)  # (3, n_e, K)
        w -= pos_c[:, None, :]  # scatterer -> element image
        # same side, Q in front of the scatterer's facet (n . (Q - s) has the sign of n . w as frac > 0), Q
        # inside the plane's beam-lit box
        ok = (s_e * s_s > 0) & (nrm_c[0] * w[0] + nrm_c[1] * w[1] + nrm_c[2] * w[2] > 0)
        q_c = w
        q_c *= frac
        q_c += pos_c[:, None, :]  # (3, n_e, K) reflection points
        lo_c, hi_c = _rows(refl.lo, j).T, _rows(refl.hi, j).T
        ok &= np.all((q_c >= lo_c[:, None, :]) & (q_c <= hi_c[:, None, :]), axis=0)
        flat = np.flatnonzero(ok.T)  # candidates in (pair, element) order
        k_idx, ee = np.divmod(flat, n_e)
        col = ee * n_k + k_idx  # the candidates in the flattened (element, pair) axis
        jj = j[k_idx]
        q_c = q_c.reshape(3, -1)
        rx_e = _rows(rx, ee)
        v_c = np.take((q_c.reshape(3, n_e, n_k) - rx.T[:, :, None]).reshape(3, -1), col, axis=1)  # (3, N)
        r_eq = np.sqrt(v_c[0] * v_c[0] + v_c[1] * v_c[1] + v_c[2] * v_c[2])
        v_c /= np.where(r_eq > 0, r_eq, 1.0)
        u_eq = np.ascontiguousarray(v_c.T)
        good = np.zeros(len(jj), dtype=bool)
        if len(jj):
            hits = counter.cast(rx_e, u_eq)
            good = _on_plane(hits, refl, jj, r_eq, r_eq)
        g = np.flatnonzero(good)
        if len(g):
            g = g[~np.asarray(counter.occluded(np.take(pos_c, k_idx[g], axis=1).T, np.take(q_c, col[g], axis=1).T))]
        if len(g):
            # the rest of the path only for the candidates that passed both checks
            ss, jj, ee, u_eq = si[k_idx[g]], jj[g], ee[g], _rows(u_eq, g)
            q, pos = np.take(q_c, col[g], axis=1).T, np.take(pos_c, k_idx[g], axis=1).T
            # e_img_p[jj, ee] as a flat gather of rows (indexing with two arrays is several times slower)
            nn, e_img = _rows(big_n, jj), np.take(e_img_p.reshape(-1, 3), jj * n_e + ee, axis=0)
            u_sq, _ = _unit(q - pos)
            u_img, r_img = _unit(e_img - pos)
            cos_q = np.abs(_dot(nn, u_sq))
            gam = _gamma(materials, refl.material[jj], cos_q, settings.polarization)
            cos_out = np.clip(_dot(_rows(sc.normal, ss), u_sq), 0.0, 1.0)
            sig_b = np.sqrt(sig[ss] * _sigma0(materials, sc.material[ss], cos_out))
            abs_gam = np.abs(gam)
            power = (front.tx_power_w * lam**2 * g_t[ss] * _rx_gain(front, ee, u_eq, rot) * sig_b
                     * sc.area_m2[ss] * abs_gam**2 / (FOUR_PI_CUBED * rt[ss] ** 2 * r_img**2 * loss))
            live = np.flatnonzero(power > 0)
            v_e = _rows(v_rx, ee)
            # u . (v mirrored in the plane), v - 2 (v . n) n, without the mirrored (N, 3) rows
            rate = (-vt_vtx[ss] + _dot(u_img, v_e) - 2.0 * _dot(v_e, nn) * _dot(u_img, nn)) / c
            unit_gam = _unit_phase(gam[live], abs_gam[live])
            out.append(dict(element=ee[live], delay_s=((rt[ss] + r_img) / c)[live], delay_rate=rate[live],
                            amplitude=np.sqrt(power[live]) * (unit_gam * phasor[ss[live]]),
                            direction=_rows(u_eq, live) @ rot, bounces=np.full(len(live), 2, np.int64),
                            target_class=_class_of(materials, refl.material[jj][live]),
                            object_id=refl.object[jj][live], point=_rows(q, live),
                            is_los=np.zeros(len(live), bool)))
    return out
