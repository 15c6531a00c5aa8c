"""The path set: what propagation hands to the beat-signal synthesis.

A path is one way energy goes from the transmit antenna to one receive element: direct backscatter from a
terrain scatterer (``bounces == 1``), or a specular multipath route (``bounces == 2``, e.g. ground -> wall ->
receiver, the landing paper's Fig. 12). Paths are stored flat: path k belongs to element ``element[k]``.

Amplitude convention: ``amplitude[k]`` is a complex amplitude in sqrt(W) referred to the receiver input,
with |a_k|^2 the received power of that path (the radar equation). The complex IF of an element is
sum_k a_k exp(j phi_k(t)); a real-sampled IF is sqrt(2) Re(...) so that its variance is sum_k |a_k|^2 too.
Noise of variance k T_sys B_noise is added on the same scale, so SNR is the per-sample IF SNR of docs/conventions.md.

Delay is the total propagation delay tx -> ... -> element at the frame's reference time t0 (the installation
delay is added by the synthesis, not here, except to paths of class ``"coupling"``, whose delay is total);
``delay_rate`` is d(tau)/dt, dimensionless, negative when the path shortens (closing), so the Doppler shift
is f_d = -f_c * delay_rate.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from radar.errors import ConfigError

#: Target classes a path can carry; ``target_class`` holds indices into this tuple.
TARGET_CLASSES = ("ground", "building", "rock", "vegetation", "water", "vehicle", "coupling", "other")


def target_class_index(name: str) -> int:
    try:
        return TARGET_CLASSES.index(name)
    except ValueError:
        raise ConfigError(f"target_class: unknown class {name!r}; known: {', '.join(TARGET_CLASSES)}") from None


@dataclass(frozen=True)
class PathSet:
    """Paths of one radar frame, flat over all receive elements.

    Attributes
    ----------
    n_elements : int
        Number of receive elements the set describes (elements with no path get noise only).
    element : (K,) int
        Receive element of each path, 0 <= element < n_elements.
    delay_s : (K,) float, seconds
        Total propagation delay at the frame's reference time.
    delay_rate : (K,) float, s/s
        Time derivative of the delay; f_d = -f_c * delay_rate.
    amplitude : (K,) complex, sqrt(W)
        Complex amplitude at the receiver input, random scatterer phase included.
    direction : (K, 3) float
        Unit vector in the body frame from the element towards the last scattering point (arrival
        direction reversed).
    bounces : (K,) int
        1 for direct backscatter, 2 for a double bounce.
    target_class : (K,) int
        Index into :data:`TARGET_CLASSES` of the last surface the path touched before the receiver.
    object_id : (K,) int
        Scene object (mesh) of the last scattering point; -1 when not from the scene (coupling).
    point : (K, 3) float, metres
        Last scattering point in the scene frame (NaN when not from the scene).
    is_los : (K,) bool
        The landing paper's LOS: direct backscatter from the ground directly below the antenna.
    """

    n_elements: int
    element: np.ndarray
    delay_s: np.ndarray
    delay_rate: np.ndarray
    amplitude: np.ndarray
    direction: np.ndarray = field(default=None)
    bounces: np.ndarray = field(default=None)
    target_class: np.ndarray = field(default=None)
    object_id: np.ndarray = field(default=None)
    point: np.ndarray = field(default=None)
    is_los: np.ndarray = field(default=None)

    def __post_init__(self) -> None:
        k = np.asarray(self.delay_s).shape[0] if np.ndim(self.delay_s) else 0
        # defaults built only for the fields left out (every field given is the common case)
        defaults = {
            "element": lambda: np.zeros(k, dtype=np.int64),
            "direction": lambda: np.tile([0.0, 0.0, 1.0], (k, 1)),
            "bounces": lambda: np.ones(k, dtype=np.int64),
            "target_class": lambda: np.zeros(k, dtype=np.int64),
            "object_id": lambda: np.full(k, -1, dtype=np.int64),
            "point": lambda: np.full((k, 3), np.nan),
            "is_los": lambda: np.zeros(k, dtype=bool),
        }
        dtypes = {
            "element": np.int64, "delay_s": np.float64, "delay_rate": np.float64,
            "amplitude": np.complex128, "direction": np.float64, "bounces": np.int64,
            "target_class": np.int64, "object_id": np.int64, "point": np.float64, "is_los": bool,
        }
        for name, dtype in dtypes.items():
            value = getattr(self, name)
            if value is None:
                value = defaults[name]()
            value = np.asarray(value, dtype=dtype)
            if value.ndim == 0:
                value = np.full(k, value, dtype=dtype)
            expected = (k, 3) if name in ("direction", "point") else (k,)
            if value.shape != expected:
                raise ConfigError(f"PathSet.{name}: shape {value.shape}, expected {expected}")
            object.__setattr__(self, name, value)
        if not isinstance(self.n_elements, int | np.integer) or self.n_elements < 1:
            raise ConfigError(f"PathSet.n_elements: must be a positive integer, got {self.n_elements!r}")
        if k and (self.element.min() < 0 or self.element.max() >= self.n_elements):
            raise ConfigError("PathSet.element: indices must lie in [0, n_elements)")
        if not np.all(np.isfinite(self.delay_s)) or np.any(self.delay_s < 0):
            raise ConfigError("PathSet.delay_s: delays must be finite and >= 0")

    @property
    def n_paths(self) -> int:
        return int(self.delay_s.shape[0])

    @classmethod
    def single_element(cls, delay_s, amplitude, delay_rate=0.0, **extra) -> PathSet:
        """Paths of a single-antenna radar from plain arrays (delay rate scalar or per path)."""
        delay_s = np.atleast_1d(np.asarray(delay_s, dtype=float))
        k = delay_s.shape[0]
        return cls(
            n_elements=1,
            element=np.zeros(k, dtype=np.int64),
            delay_s=delay_s,
            delay_rate=np.broadcast_to(np.asarray(delay_rate, dtype=float), (k,)),
            amplitude=np.broadcast_to(np.asarray(amplitude, dtype=complex), (k,)),
            **extra,
        )

    def select(self, mask: np.ndarray) -> PathSet:
        """The paths where ``mask`` (K,) bool is true."""
        mask = np.asarray(mask, dtype=bool)
        return PathSet(
            n_elements=self.n_elements,
            element=self.element[mask],
            delay_s=self.delay_s[mask],
            delay_rate=self.delay_rate[mask],
            amplitude=self.amplitude[mask],
            direction=self.direction[mask],
            bounces=self.bounces[mask],
            target_class=self.target_class[mask],
            object_id=self.object_id[mask],
            point=self.point[mask],
            is_los=self.is_los[mask],
        )

    @staticmethod
    def concatenate(sets: list[PathSet]) -> PathSet:
        """Join path sets of the same element count."""
        if not sets:
            raise ConfigError("PathSet.concatenate: no path sets given")
        n = sets[0].n_elements
        if any(s.n_elements != n for s in sets):
            raise ConfigError("PathSet.concatenate: all sets need the same n_elements")
        cat = {name: np.concatenate([getattr(s, name) for s in sets]) for name in (
            "element", "delay_s", "delay_rate", "amplitude", "direction", "bounces", "target_class",
            "object_id", "point", "is_los")}
        return PathSet(n_elements=n, **cat)
