"""Normalized radar cross section sigma0(theta) of a surface: the models a scene material names.

Every model is a frozen dataclass with ``sigma0(theta_rad)`` (linear, dimensionless, vectorized over any
array shape; theta the local incidence angle from the surface normal, radians in [0, pi/2]), the same of
cos(theta) ``sigma0_cos(cos_theta)`` (the propagation has the cosines: a closed form where the model has
one, no arccos and no cosine and sine of it again), ``sigma0_db`` and a flag ``includes_quasi_specular``:
True when the model already carries the near-nadir (quasi-specular) return, so a propagation model must
not add a separate specular term on top of it.

Models (``sigma0_model(name, **params)`` builds one by name, so a material can name one in a file):

- ``"constant"``: sigma0 = s (a Lambertian-free flat rough surface, the Mars paper's Fig. 12 sweep).
- ``"constant_gamma"``: sigma0 = gamma cos(theta) (the classical clutter model).
- ``"muhleman"``: Muhleman's planetary law sigma0 = k cos(theta) / (sin(theta) + c cos(theta))^3
  (Muhleman 1964, Astron. J. 69, 34; the published constants k = 0.0118, c = 0.111, as the Magellan
  radar used them for Venus, Pettengill et al. 1991, are the default). It rises towards nadir, so it
  carries the quasi-specular part.
- ``"hagfors"``: Hagfors's quasi-specular law sigma0 = (rho0 C / 2) (cos^4 theta + C sin^2 theta)^(-3/2)
  (Hagfors 1964, J. Geophys. Res. 69, 3779), rho0 the Fresnel power reflectivity at normal incidence and
  C = 1 / (rms slope)^2.
- ``"table"``: a table of (theta, sigma0_db) interpolated linearly in dB, held constant outside it.
- ``"mars_estimate"``: the Mars paper's estimate for its Ka-band altimeter (Fig. 11, the chained line):
  "ranging from -20 to -5 dB within the incidence angle between 3 and 75 deg". The paper prints the line
  only as a drawing, so this module defines it as a straight line in dB from (3 deg, -5 dB) to
  (75 deg, -20 dB), -0.208 dB per degree, held at -5 dB below 3 deg and continued at the same slope to
  90 deg (-23.1 dB, beyond the paper's range: ours). It stands for the whole return, near-nadir part
  included (``includes_quasi_specular`` True).
"""

from __future__ import annotations

from dataclasses import MISSING, dataclass, field, fields

import numpy as np

from radar.errors import ConfigError, check_number


def _theta(theta_rad) -> np.ndarray:
    return np.abs(np.asarray(theta_rad, dtype=float))


def _number(default=MISSING, *, positive: bool = False, name: str | None = None):
    """A model's numeric parameter: a dataclass field that construction checks is a finite number (and > 0
    with ``positive``), calling it ``name`` (default: the field's name) in the error."""
    return field(default=default, metadata={"number": (name, positive)})


class _Sigma0:
    includes_quasi_specular: bool = False

    def __post_init__(self) -> None:
        for f in fields(self):
            if "number" in f.metadata:
                name, positive = f.metadata["number"]
                check_number(name or f.name, getattr(self, f.name), positive=positive)

    def sigma0_cos(self, cos_theta) -> np.ndarray:
        """sigma0 at the incidence angles whose cosines are ``cos_theta`` (clipped to [-1, 1])."""
        return self.sigma0(np.arccos(np.clip(np.asarray(cos_theta, dtype=float), -1.0, 1.0)))

    def sigma0_db(self, theta_rad) -> np.ndarray:
        return 10.0 * np.log10(np.maximum(self.sigma0(theta_rad), 1e-300))


@dataclass(frozen=True)
class ConstantSigma0(_Sigma0):
    """sigma0 = 10^(sigma0_db / 10) at every incidence angle."""

    sigma0_db_value: float = _number(name="sigma0_db")

    includes_quasi_specular = False

    def sigma0(self, theta_rad) -> np.ndarray:
        return np.full(np.shape(theta_rad), 10.0 ** (self.sigma0_db_value / 10.0))

    def sigma0_cos(self, cos_theta) -> np.ndarray:
        return self.sigma0(cos_theta)


@dataclass(frozen=True)
class ConstantGamma(_Sigma0):
    """sigma0 = gamma cos(theta), gamma = 10^(gamma_db / 10)."""

    gamma_db: float = _number()

    includes_quasi_specular = False

    def sigma0(self, theta_rad) -> np.ndarray:
        return 10.0 ** (self.gamma_db / 10.0) * np.clip(np.cos(_theta(theta_rad)), 0.0, None)

    def sigma0_cos(self, cos_theta) -> np.ndarray:
        return 10.0 ** (self.gamma_db / 10.0) * np.clip(np.asarray(cos_theta, dtype=float), 0.0, 1.0)


@dataclass(frozen=True)
class Muhleman(_Sigma0):
    """Muhleman's law sigma0 = k cos(theta) / (sin(theta) + c cos(theta))^3 (Muhleman 1964).

    Defaults k = 0.0118, c = 0.111: the published law as the Magellan radar used it for Venus (Muhleman 1964;
    Pettengill et al. 1991), sigma0(0) = k/c^3 = 9.4 dB, -13.2 dB at 30 deg. A material may set its own k and c.
    """

    k: float = _number(0.0118, positive=True)
    c: float = _number(0.111, positive=True)

    includes_quasi_specular = True

    def sigma0(self, theta_rad) -> np.ndarray:
        t = _theta(theta_rad)
        ct = np.clip(np.cos(t), 0.0, None)
        return self.k * ct / (np.sin(t) + self.c * ct) ** 3

    def sigma0_cos(self, cos_theta) -> np.ndarray:
        c = np.clip(np.asarray(cos_theta, dtype=float), -1.0, 1.0)
        ct = np.maximum(c, 0.0)
        d = np.sqrt(1.0 - c * c)  # sin(theta) for theta in [0, pi]
        d += self.c * ct
        return self.k * ct / (d * d * d)


@dataclass(frozen=True)
class Hagfors(_Sigma0):
    """Hagfors's quasi-specular law sigma0 = (rho0 C / 2) (cos^4 theta + C sin^2 theta)^(-3/2) (Hagfors 1964).

    Parameters
    ----------
    reflectivity : float
        Fresnel power reflectivity rho0 at normal incidence (about 0.07 for dry rock, dielectric 3).
    c_param : float
        Hagfors's C = 1 / (rms slope)^2; 100 is an rms slope of 5.7 deg.
    """

    reflectivity: float = _number(0.07, positive=True)
    c_param: float = _number(100.0, positive=True)

    includes_quasi_specular = True

    def sigma0(self, theta_rad) -> np.ndarray:
        t = _theta(theta_rad)
        return 0.5 * self.reflectivity * self.c_param * (np.cos(t) ** 4 + self.c_param * np.sin(t) ** 2) ** -1.5

    def sigma0_cos(self, cos_theta) -> np.ndarray:
        ct = np.clip(np.asarray(cos_theta, dtype=float), -1.0, 1.0)
        c2 = ct * ct
        base = c2 * c2 + self.c_param * (1.0 - c2)
        return 0.5 * self.reflectivity * self.c_param / (base * np.sqrt(base))


@dataclass(frozen=True)
class TableSigma0(_Sigma0):
    """sigma0 from a table of (theta, sigma0 dB), linear interpolation in dB, held constant outside.

    Parameters
    ----------
    theta_rad : (n,) float, radians, increasing
    sigma0_db_values : (n,) float, dB
    includes_quasi_specular : bool
        Whether the table's near-nadir values are the whole return there.
    """

    theta_rad: tuple[float, ...]
    sigma0_db_values: tuple[float, ...]
    includes_quasi_specular: bool = False

    def __post_init__(self) -> None:
        t = np.asarray(self.theta_rad, dtype=float)
        s = np.asarray(self.sigma0_db_values, dtype=float)
        if t.ndim != 1 or t.size < 2 or s.shape != t.shape:
            raise ConfigError(f"theta: table needs at least 2 angles and as many sigma0 values, got {t.size}, {s.size}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(s))):
            raise ConfigError("sigma0_db: table values must be finite")
        if np.any(np.diff(t) <= 0):
            raise ConfigError("theta: table angles must increase strictly")
        object.__setattr__(self, "theta_rad", tuple(float(x) for x in t))
        object.__setattr__(self, "sigma0_db_values", tuple(float(x) for x in s))

    def sigma0(self, theta_rad) -> np.ndarray:
        db = np.interp(_theta(theta_rad), self.theta_rad, self.sigma0_db_values)
        return 10.0 ** (db / 10.0)


# The Mars paper's Fig. 11 chained line: -5 dB at 3 deg to -20 dB at 75 deg (see the module docstring).
MARS_ESTIMATE_POINTS_DEG_DB = ((0.0, -5.0), (3.0, -5.0), (75.0, -20.0), (90.0, -20.0 - 15.0 * 15.0 / 72.0))


def mars_estimate() -> TableSigma0:
    """The Mars surface estimate of the Mars paper, Fig. 11 chained line, as this module defines it."""
    deg, db = zip(*MARS_ESTIMATE_POINTS_DEG_DB)
    return TableSigma0(tuple(np.radians(deg)), tuple(db), includes_quasi_specular=True)


def _table(theta_deg, sigma0_db, includes_quasi_specular: bool = False) -> TableSigma0:
    return TableSigma0(tuple(np.radians(np.asarray(theta_deg, dtype=float))), tuple(sigma0_db),
                       includes_quasi_specular)


_FACTORIES = {
    "constant": lambda sigma0_db: ConstantSigma0(sigma0_db),
    "constant_gamma": lambda gamma_db: ConstantGamma(gamma_db),
    "muhleman": Muhleman,
    "hagfors": Hagfors,
    "table": _table,
    "mars_estimate": mars_estimate,
}

#: parameter names of each model as a file gives them (angles in degrees, levels in dB)
MODEL_PARAMETERS = {
    "constant": ("sigma0_db",),
    "constant_gamma": ("gamma_db",),
    "muhleman": ("k", "c"),
    "hagfors": ("reflectivity", "c_param"),
    "table": ("theta_deg", "sigma0_db", "includes_quasi_specular"),
    "mars_estimate": (),
}


def model_names() -> list[str]:
    return sorted(_FACTORIES)


def sigma0_model(name: str, **params):
    """Build a sigma0 model by name with its parameters (see :data:`MODEL_PARAMETERS`).

    Examples: ``sigma0_model("constant", sigma0_db=-20)``, ``sigma0_model("hagfors", reflectivity=0.07,
    c_param=100)``, ``sigma0_model("table", theta_deg=[0, 30, 60], sigma0_db=[-5, -12, -18])``.
    Raises ConfigError naming the model or the parameter.
    """
    if name not in _FACTORIES:
        raise ConfigError(f"sigma0 model: unknown {name!r}; known: {', '.join(model_names())}")
    allowed = MODEL_PARAMETERS[name]
    extra = sorted(set(params) - set(allowed))
    if extra:
        takes = ", ".join(allowed) or "none"
        raise ConfigError(f"{extra[0]}: not a parameter of sigma0 model {name!r} (takes {takes})")
    try:
        return _FACTORIES[name](**params)
    except TypeError as err:
        raise ConfigError(f"sigma0 model {name!r}: {err}") from None
