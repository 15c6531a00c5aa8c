"""Receive antenna arrays: element positions, steering vectors, array factor and beamwidths.

Frames and angles (docs/conventions.md)
-----------------------------
Element positions are given in the body frame (x forward, y right, z down, metres). A 3-D direction
(azimuth ``az``, elevation ``el``) is the unit vector

    d = (cos el cos az, cos el sin az, sin el),

azimuth in the body x-y plane from +x towards +y, elevation from that plane towards +z, so nadir in level
flight (body +z) is el = +pi/2.

Phase convention
----------------
The dechirped IF of a path with delay tau has phase +2 pi f_c tau (the transmitted sweep times the conjugate
of the received one), so an element that the wave reaches later (longer path) leads in phase. For a plane
wave from direction ``d`` the element at ``p_m`` (relative to the phase centre) has delay
tau_m = tau_0 - p_m . d / c and the steering vector is

    a_m(d) = sqrt(g(d)) exp(-j k p_m . d),      k = 2 pi / lambda,

g the element power pattern. The phase centre is the centroid of the element positions.

The landing paper's ULA (eqs. 15-16) writes x_m = sum_k exp(-j mu(theta_k) (m - 1)) s_k + n_m with
mu(theta) = 2 pi Delta sin(theta) / lambda and theta from broadside. A :class:`ULA` lies along a body axis
``u`` (body +y by default, across the flight direction); its elements sit at p_m = (m - 1 - (M - 1)/2) Delta u
and theta is defined by sin(theta) = u . d, positive towards +u. Then a_m = exp(-j mu (m - 1)) times the
common phase exp(+j mu (M - 1)/2), which is absorbed into s_k: :meth:`ULA.paper_steering` gives eq. (16)
exactly. With u = +y, theta = 0 is any direction in the body x-z plane (nadir included), and
theta = asin(cos(el) sin(az)).

Near scatterers: :meth:`ArrayGeometry.exact_phases` gives the per-element phase from spherical-wave
geometry, k (|x - p_m| - |x - p_c|), for a point x. The far-field distance 2 D^2 / lambda of an 8-element
lambda/2 array at 4.3 GHz is about 1.7 m, so the landing paper's 2 m obstacle is at its edge.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.optimize import brentq

from radar.antenna import IsotropicElement
from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError
from radar.numeric import cis

#: Carrier of the landing paper's altimeter, Hz.
LANDING_CARRIER_HZ = 4.3e9

_AXES = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0]), "z": np.array([0.0, 0.0, 1.0])}


def direction_from_azel(az_rad, el_rad) -> np.ndarray:
    """Unit vectors from azimuth and elevation (docs/conventions.md).

    Parameters
    ----------
    az_rad, el_rad : array_like float, radians, broadcastable to a shape S

    Returns
    -------
    (*S, 3) float, unit vectors in the body frame.
    """
    az = np.asarray(az_rad, dtype=float)
    el = np.asarray(el_rad, dtype=float)
    az, el = np.broadcast_arrays(az, el)
    ce = np.cos(el)
    return np.stack([ce * np.cos(az), ce * np.sin(az), np.sin(el)], axis=-1)


def azel_from_direction(directions) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`direction_from_azel`: ``directions`` (..., 3) -> (az, el), each (...,) radians."""
    d = np.asarray(directions, dtype=float)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    return np.arctan2(d[..., 1], d[..., 0]), np.arcsin(np.clip(d[..., 2], -1.0, 1.0))


def _check_carrier(carrier_hz) -> float:
    if not (isinstance(carrier_hz, int | float) and np.isfinite(carrier_hz) and carrier_hz > 0):
        raise ConfigError(f"carrier_hz: must be a finite positive frequency, got {carrier_hz!r}")
    return float(carrier_hz)


def _check_spacing(spacing_wavelengths, allow_grating_lobes: bool) -> float:
    if not (isinstance(spacing_wavelengths, int | float) and np.isfinite(spacing_wavelengths)
            and spacing_wavelengths > 0):
        raise ConfigError(f"spacing_wavelengths: must be a finite positive number, got {spacing_wavelengths!r}")
    if spacing_wavelengths > 0.5 + 1e-12 and not allow_grating_lobes:
        raise ConfigError(
            f"spacing_wavelengths: {spacing_wavelengths:g} lambda is over lambda/2, so grating lobes enter "
            "visible space and directions alias (landing paper, Sec. IV-B); pass allow_grating_lobes=True "
            "to accept it"
        )
    return float(spacing_wavelengths)


@dataclass(frozen=True, eq=False)
class ArrayGeometry:
    """Any receive array: element positions in the body frame and a common element pattern.

    Parameters
    ----------
    positions_m : (M, 3) float, metres
        Element positions in the body frame.
    carrier_hz : float
        Carrier frequency that sets the wavelength of the steering vectors, Hz (default 4.3 GHz).
    element_pattern : object, optional
        Anything with a vectorized ``gain(directions (..., 3)) -> (...,)`` linear power gain; isotropic
        by default. The steering vector is scaled by sqrt(gain).
    name : str
    """

    positions_m: np.ndarray
    carrier_hz: float = LANDING_CARRIER_HZ
    element_pattern: object = field(default=None, compare=False)
    name: str = "array"

    def __post_init__(self) -> None:
        pos = np.asarray(self.positions_m, dtype=float)
        if pos.ndim != 2 or pos.shape[1] != 3 or pos.shape[0] < 1:
            raise ConfigError(f"positions_m: shape {pos.shape}, expected (n_elements, 3)")
        if not np.all(np.isfinite(pos)):
            raise ConfigError("positions_m: must be finite")
        object.__setattr__(self, "positions_m", pos)
        object.__setattr__(self, "carrier_hz", _check_carrier(self.carrier_hz))
        pattern = self.element_pattern if self.element_pattern is not None else IsotropicElement()
        if not callable(getattr(pattern, "gain_direction", None)):
            raise ConfigError("element_pattern: needs a gain_direction(directions) method (a radar.antenna pattern)")
        object.__setattr__(self, "element_pattern", pattern)

    # --- basic numbers ------------------------------------------------------------------------------
    @property
    def n_elements(self) -> int:
        return int(self.positions_m.shape[0])

    @property
    def wavelength_m(self) -> float:
        return SPEED_OF_LIGHT_M_S / self.carrier_hz

    @property
    def wavenumber_rad_m(self) -> float:
        return 2.0 * np.pi / self.wavelength_m

    @property
    def phase_centre_m(self) -> np.ndarray:
        """(3,) float, metres: centroid of the element positions, the phase reference."""
        return self.positions_m.mean(axis=0)

    @property
    def relative_positions_m(self) -> np.ndarray:
        """(M, 3) float, metres: positions relative to the phase centre."""
        return self.positions_m - self.phase_centre_m

    @cached_property
    def _relative_positions_t(self) -> np.ndarray:
        """(3, M) float: ``relative_positions_m`` transposed, for the steering's matrix product (kept)."""
        out = np.ascontiguousarray(self.relative_positions_m.T)
        out.setflags(write=False)
        return out

    @cached_property
    def aperture_m(self) -> float:
        """Largest distance between two elements D, metres."""
        p = self.positions_m
        return float(np.max(np.linalg.norm(p[:, None] - p[None], axis=-1)))

    @property
    def far_field_distance_m(self) -> float:
        """Fraunhofer distance 2 D^2 / lambda, metres."""
        return 2.0 * self.aperture_m**2 / self.wavelength_m

    # --- steering -----------------------------------------------------------------------------------
    def steering(self, directions, carrier_hz: float | None = None, include_pattern: bool = True) -> np.ndarray:
        """Plane-wave steering vectors a(d) = sqrt(g(d)) exp(-j k p_m . d).

        Parameters
        ----------
        directions : (..., 3) float
            Unit vectors in the body frame from the array towards the source.
        carrier_hz : float, optional
            Overrides the array's carrier (e.g. a sub-band's centre), Hz.
        include_pattern : bool
            Scale by sqrt(g(d)); DOA searches leave it out (a pattern common to all elements cancels in
            the normalized steering vector and its zeros would make that undefined).

        Returns
        -------
        (..., M) complex
        """
        d = np.asarray(directions, dtype=float)
        k = self.wavenumber_rad_m if carrier_hz is None else 2 * np.pi * _check_carrier(carrier_hz) / SPEED_OF_LIGHT_M_S
        if d.shape[-1:] != (3,):
            raise ConfigError(f"directions: shape {d.shape}, expected (..., 3)")
        phase = np.matmul(d, self._relative_positions_t)  # a matrix product: several times an einsum's speed
        phase *= -k
        if not include_pattern:
            return cis(phase)
        amp = np.sqrt(self.element_pattern.gain_direction(d))[..., None]
        return amp * cis(phase)

    def steering_azel(self, az_rad, el_rad, carrier_hz: float | None = None,
                      include_pattern: bool = True) -> np.ndarray:
        """Steering vectors for azimuth/elevation (broadcast shape S) -> (*S, M) complex."""
        return self.steering(direction_from_azel(az_rad, el_rad), carrier_hz, include_pattern)

    def exact_phases(self, points_m, carrier_hz: float | None = None) -> np.ndarray:
        """Per-element phases of a point scatterer from spherical-wave geometry.

        phi_m = k (|x - p_m| - |x - p_c|), the receive path difference to element m against the phase
        centre p_c (the transmit path is common to all elements). Its far-field limit is -k p_m . d.

        Parameters
        ----------
        points_m : (..., 3) float, metres, body frame (origin at the body-frame origin, like positions_m)

        Returns
        -------
        (..., M) float, radians
        """
        x = np.asarray(points_m, dtype=float)
        k = self.wavenumber_rad_m if carrier_hz is None else 2 * np.pi * _check_carrier(carrier_hz) / SPEED_OF_LIGHT_M_S
        r_m = np.linalg.norm(x[..., None, :] - self.positions_m, axis=-1)
        r_c = np.linalg.norm(x - self.phase_centre_m, axis=-1)[..., None]
        return k * (r_m - r_c)

    def near_field_steering(self, points_m, carrier_hz: float | None = None) -> np.ndarray:
        """Spherical-wave steering vectors exp(j phi_m) with the element gain towards each point.

        ``points_m`` (..., 3) metres -> (..., M) complex. Amplitude differences 1/r between elements are
        left out (they are below 1 % beyond 2 aperture lengths).
        """
        x = np.asarray(points_m, dtype=float)
        d = x - self.phase_centre_m
        d = d / np.linalg.norm(d, axis=-1, keepdims=True)
        amp = np.sqrt(self.element_pattern.gain_direction(d))[..., None]
        return amp * np.exp(1j * self.exact_phases(x, carrier_hz))

    # --- patterns -----------------------------------------------------------------------------------
    def array_factor(self, directions, steer_direction=None, weights=None) -> np.ndarray:
        """Normalized array factor AF(d) = w^H a(d) / sum|w| (element pattern excluded).

        Parameters
        ----------
        directions : (..., 3) float
        steer_direction : (3,) float, optional
            Conventional (phase-only) steering; ignored when ``weights`` is given. Default: nadir.
        weights : (M,) complex, optional

        Returns
        -------
        (...,) complex, 1 at the steering direction.
        """
        pos = self.relative_positions_m
        k = self.wavenumber_rad_m
        a = np.exp(-1j * k * np.einsum("...i,mi->...m", np.asarray(directions, dtype=float), pos))
        if weights is None:
            d0 = np.array([0.0, 0.0, 1.0]) if steer_direction is None else np.asarray(steer_direction, float)
            weights = np.exp(-1j * k * pos @ (d0 / np.linalg.norm(d0)))
        w = np.asarray(weights, dtype=complex)
        return a @ w.conj() / np.sum(np.abs(w))

    def beam_pattern_db(self, directions, steer_direction=None, weights=None) -> np.ndarray:
        """Power pattern |AF|^2 g(d) / g(d0) in dB, 0 dB at the steering direction; (...,) float."""
        d = np.asarray(directions, dtype=float)
        af = np.abs(self.array_factor(d, steer_direction, weights)) ** 2
        d0 = np.array([0.0, 0.0, 1.0]) if steer_direction is None else np.asarray(steer_direction, float)
        g = self.element_pattern.gain_direction(d) / self.element_pattern.gain_direction(d0 / np.linalg.norm(d0))
        with np.errstate(divide="ignore"):
            return 10.0 * np.log10(af * g)

    def beamwidth_cut_rad(self, level_db: float = -3.0, steer_direction=None, cut_axis=None) -> float:
        """Full width of the main beam at ``level_db`` in a plane cut through the steering direction.

        The cut rotates the steering direction d0 about ``cut_axis`` (perpendicular to d0; default the
        body x axis, i.e. a cut in the y-z plane for nadir). The two crossings nearest d0 are found on a
        fine grid and refined by Brent's method. Element pattern excluded (array factor only).
        """
        d0 = np.array([0.0, 0.0, 1.0]) if steer_direction is None else np.asarray(steer_direction, float)
        d0 = d0 / np.linalg.norm(d0)
        axis = _AXES["x"] if cut_axis is None else np.asarray(cut_axis, float)
        axis = axis - (axis @ d0) * d0
        if np.linalg.norm(axis) < 1e-9:
            raise ConfigError("cut_axis: must not be parallel to the steering direction")
        axis = axis / np.linalg.norm(axis)
        side = np.cross(axis, d0)
        level = 10 ** (level_db / 10)

        def power(t):
            d = np.cos(t)[..., None] * d0 + np.sin(t)[..., None] * side
            return np.abs(self.array_factor(d, steer_direction=d0)) ** 2 - level

        t = np.linspace(0, np.pi / 2, 20001)
        edges = []
        for sign in (1.0, -1.0):
            p = power(sign * t)
            below = np.nonzero(p < 0)[0]
            if below.size == 0:
                raise ConfigError(f"level_db: the beam does not fall to {level_db:g} dB within 90 deg")
            i = below[0]
            edges.append(brentq(lambda x, s=sign: float(power(np.array(s * x))), t[i - 1], t[i], xtol=1e-14))
        return float(edges[0] + edges[1])


@dataclass(frozen=True, eq=False)
class ULA(ArrayGeometry):
    """Uniform linear array along a body axis, phase centre at ``centre_m``.

    Public API ``radar.array.ULA(n_elements, spacing_wavelengths=0.5, ...)``.

    Parameters
    ----------
    n_elements : int
    spacing_wavelengths : float
        Inter-element spacing Delta / lambda; over 1/2 is refused unless ``allow_grating_lobes``.
    carrier_hz : float
    axis : "x", "y" or "z", or a (3,) vector
        Body axis the elements lie along (default "y"); theta is positive towards +axis.
    centre_m : (3,) float, metres
    element_pattern : object, optional
    allow_grating_lobes : bool
    """

    positions_m: np.ndarray = field(init=False)
    n_elements_: int = 8
    spacing_wavelengths: float = 0.5
    carrier_hz: float = LANDING_CARRIER_HZ
    axis: object = "y"
    centre_m: object = (0.0, 0.0, 0.0)
    element_pattern: object = field(default=None, compare=False)
    allow_grating_lobes: bool = False
    name: str = "ULA"

    def __init__(self, n_elements: int, spacing_wavelengths: float = 0.5, carrier_hz: float = LANDING_CARRIER_HZ,
                 axis="y", centre_m=(0.0, 0.0, 0.0), element_pattern=None, allow_grating_lobes: bool = False,
                 name: str = "ULA"):
        if not isinstance(n_elements, int | np.integer) or n_elements < 1:
            raise ConfigError(f"n_elements: must be a positive integer, got {n_elements!r}")
        spacing = _check_spacing(spacing_wavelengths, allow_grating_lobes)
        carrier = _check_carrier(carrier_hz)
        u = _AXES.get(axis) if isinstance(axis, str) else np.asarray(axis, dtype=float)
        if u is None or u.shape != (3,) or np.linalg.norm(u) == 0:
            raise ConfigError(f"axis: must be 'x', 'y', 'z' or a non-zero 3-vector, got {axis!r}")
        u = u / np.linalg.norm(u)
        lam = SPEED_OF_LIGHT_M_S / carrier
        m = np.arange(n_elements) - (n_elements - 1) / 2
        pos = np.asarray(centre_m, dtype=float) + (m * spacing * lam)[:, None] * u
        object.__setattr__(self, "n_elements_", int(n_elements))
        object.__setattr__(self, "spacing_wavelengths", spacing)
        object.__setattr__(self, "axis", u)
        object.__setattr__(self, "centre_m", np.asarray(centre_m, dtype=float))
        object.__setattr__(self, "allow_grating_lobes", bool(allow_grating_lobes))
        ArrayGeometry.__init__(self, pos, carrier, element_pattern, name)

    @property
    def spacing_m(self) -> float:
        return self.spacing_wavelengths * self.wavelength_m

    # --- the paper's angle theta --------------------------------------------------------------------
    def theta_from_direction(self, directions) -> np.ndarray:
        """theta = asin(u . d), radians, from broadside; (..., 3) -> (...,)."""
        d = np.asarray(directions, dtype=float)
        d = d / np.linalg.norm(d, axis=-1, keepdims=True)
        return np.arcsin(np.clip(d @ self.axis, -1.0, 1.0))

    def direction_from_theta(self, theta_rad, reference=None) -> np.ndarray:
        """A direction with angle theta in the plane of the axis and ``reference`` (default nadir,
        or body +x when the axis is z); (...,) -> (..., 3)."""
        th = np.asarray(theta_rad, dtype=float)
        ref = np.array([0.0, 0.0, 1.0]) if reference is None else np.asarray(reference, dtype=float)
        ref = ref - (ref @ self.axis) * self.axis
        if np.linalg.norm(ref) < 1e-9:
            ref = _AXES["x"] - (_AXES["x"] @ self.axis) * self.axis
        ref = ref / np.linalg.norm(ref)
        return np.cos(th)[..., None] * ref + np.sin(th)[..., None] * self.axis

    def mu(self, theta_rad) -> np.ndarray:
        """Eq. (16): mu(theta) = 2 pi Delta sin(theta) / lambda, radians."""
        return 2 * np.pi * self.spacing_wavelengths * np.sin(np.asarray(theta_rad, dtype=float))

    def steering_theta(self, theta_rad) -> np.ndarray:
        """Isotropic steering exp(-j mu(theta) (m - (M-1)/2)) about the phase centre; (...,) -> (..., M)."""
        m = np.arange(self.n_elements) - (self.n_elements - 1) / 2
        return cis(-self.mu(theta_rad)[..., None] * m)

    def steering_theta_derivatives(self, theta_rad) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """a(theta), da/dtheta and d2a/dtheta2, each (..., M) complex (isotropic)."""
        th = np.asarray(theta_rad, dtype=float)[..., None]
        m = np.arange(self.n_elements) - (self.n_elements - 1) / 2
        c = 2 * np.pi * self.spacing_wavelengths * m
        a = cis(-c * np.sin(th))
        da = -1j * c * np.cos(th) * a
        d2a = (1j * c * np.sin(th) - (c * np.cos(th)) ** 2) * a
        return a, da, d2a

    def paper_steering(self, theta_rad) -> np.ndarray:
        """Eq. (15)/(20) exactly: exp(-j mu(theta) (m - 1)), m = 1..M; (...,) -> (..., M)."""
        m = np.arange(self.n_elements)
        return np.exp(-1j * self.mu(theta_rad)[..., None] * m)

    def array_factor_theta(self, theta_rad, steer_theta_rad: float = 0.0) -> np.ndarray:
        """Exact array factor of the conventionally steered ULA as a sum over elements, (...,) complex."""
        w = self.steering_theta(steer_theta_rad)
        return self.steering_theta(theta_rad) @ w.conj() / self.n_elements

    def beamwidth_rad(self, level_db: float = -3.0, steer_theta_rad: float = 0.0) -> float:
        """Full width in theta of the main beam at ``level_db`` (e.g. -3 or -4 dB), radians.

        |AF|^2 = (sin(M psi/2) / (M sin(psi/2)))^2 with psi = mu(theta) - mu(theta0); the half-width psi_h
        solves |AF(psi_h)|^2 = 10^(level/10) on (0, 2 pi / M) (Brent), and the edges are
        theta = asin(sin(theta0) +/- psi_h / (2 pi Delta/lambda)).
        """
        if not level_db < 0:
            raise ConfigError(f"level_db: must be negative, got {level_db!r}")
        m = self.n_elements
        if m < 2:
            raise ConfigError("n_elements: a single element has no array beamwidth")
        level = 10 ** (level_db / 10)

        def f(psi):
            return (np.sin(m * psi / 2) / (m * np.sin(psi / 2))) ** 2 - level

        psi_h = brentq(f, 1e-12, 2 * np.pi / m, xtol=1e-15)
        kd = 2 * np.pi * self.spacing_wavelengths
        s0 = np.sin(steer_theta_rad)
        hi, lo = s0 + psi_h / kd, s0 - psi_h / kd
        if hi > 1 or lo < -1:
            raise ConfigError(
                f"steer_theta_rad: the {level_db:g} dB beam steered to {np.degrees(steer_theta_rad):.3g} deg "
                "reaches endfire; its width is not defined"
            )
        return float(np.arcsin(hi) - np.arcsin(lo))


def _grid_array(coords_wavelengths: np.ndarray, carrier_hz: float, centre_m) -> np.ndarray:
    """Element positions (M, 3) metres from coordinates in wavelengths about ``centre_m``."""
    lam = SPEED_OF_LIGHT_M_S / _check_carrier(carrier_hz)
    pos = np.asarray(centre_m, dtype=float) + coords_wavelengths * lam
    return pos


@dataclass(frozen=True, eq=False)
class URA(ArrayGeometry):
    """Uniform rectangular array in the body x-y plane (facing nadir), centred on ``centre_m``.

    Public API ``radar.array.URA(nx, ny, ...)``. Element index ``ix * ny + iy``: ``nx`` elements along
    body x (spacing ``spacing_wavelengths[0]``), ``ny`` along body y.
    """

    positions_m: np.ndarray = field(init=False)
    nx: int = 2
    ny: int = 2
    spacing_wavelengths: tuple = (0.5, 0.5)
    carrier_hz: float = LANDING_CARRIER_HZ
    element_pattern: object = field(default=None, compare=False)
    allow_grating_lobes: bool = False
    name: str = "URA"

    def __init__(self, nx: int, ny: int, spacing_wavelengths=0.5, carrier_hz: float = LANDING_CARRIER_HZ,
                 centre_m=(0.0, 0.0, 0.0), element_pattern=None, allow_grating_lobes: bool = False,
                 name: str = "URA"):
        for label, n in (("nx", nx), ("ny", ny)):
            if not isinstance(n, int | np.integer) or n < 1:
                raise ConfigError(f"{label}: must be a positive integer, got {n!r}")
        sp = np.broadcast_to(np.asarray(spacing_wavelengths, dtype=float), (2,))
        dx = _check_spacing(float(sp[0]), allow_grating_lobes)
        dy = _check_spacing(float(sp[1]), allow_grating_lobes)
        ix, iy = np.meshgrid(np.arange(nx) - (nx - 1) / 2, np.arange(ny) - (ny - 1) / 2, indexing="ij")
        coords = np.stack([ix.ravel() * dx, iy.ravel() * dy, np.zeros(nx * ny)], axis=1)
        pos = _grid_array(coords, carrier_hz, centre_m)
        object.__setattr__(self, "nx", int(nx))
        object.__setattr__(self, "ny", int(ny))
        object.__setattr__(self, "spacing_wavelengths", (dx, dy))
        object.__setattr__(self, "allow_grating_lobes", bool(allow_grating_lobes))
        ArrayGeometry.__init__(self, pos, carrier_hz, element_pattern, name)

    def subarray_indices(self, axis: str) -> tuple[np.ndarray, np.ndarray]:
        """Element indices of the two maximally overlapping subarrays shifted by one spacing along
        ``axis`` ("x" or "y"), for ESPRIT: (n_sub,) int each."""
        idx = np.arange(self.nx * self.ny).reshape(self.nx, self.ny)
        if axis == "x":
            return idx[:-1].ravel(), idx[1:].ravel()
        if axis == "y":
            return idx[:, :-1].ravel(), idx[:, 1:].ravel()
        raise ConfigError(f"axis: must be 'x' or 'y', got {axis!r}")


def cross_array(n_arm: int, spacing_wavelengths: float = 0.5, carrier_hz: float = LANDING_CARRIER_HZ,
                centre_m=(0.0, 0.0, 0.0), element_pattern=None, allow_grating_lobes: bool = False) -> ArrayGeometry:
    """Cross-shaped array in the body x-y plane (the landing paper's ref. [8]): a centre element and
    ``n_arm`` elements on each of the four half-axes (4 n_arm + 1 elements), spacing in wavelengths."""
    if not isinstance(n_arm, int | np.integer) or n_arm < 1:
        raise ConfigError(f"n_arm: must be a positive integer, got {n_arm!r}")
    sp = _check_spacing(spacing_wavelengths, allow_grating_lobes)
    r = np.arange(1, n_arm + 1) * sp
    z = np.zeros(n_arm)
    coords = np.concatenate([
        np.zeros((1, 3)),
        np.stack([r, z, z], 1), np.stack([-r, z, z], 1), np.stack([z, r, z], 1), np.stack([z, -r, z], 1),
    ])
    pos = _grid_array(coords, carrier_hz, centre_m)
    return ArrayGeometry(pos, carrier_hz, element_pattern, "cross")


def from_positions(positions_m, carrier_hz: float = LANDING_CARRIER_HZ, element_pattern=None,
                   name: str = "array") -> ArrayGeometry:
    """An array from any list of element positions (M, 3) in the body frame, metres."""
    return ArrayGeometry(np.asarray(positions_m, dtype=float), carrier_hz, element_pattern, name)
