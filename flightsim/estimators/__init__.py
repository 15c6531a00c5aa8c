"""The registry of estimators: what a radar frame is measured with, and everything derived from it.

:data:`ESTIMATORS` maps a name to an :class:`~flightsim.estimators.base.Estimator` subclass, in the order they
run (a later one may use an earlier one's measurement). The telemetry schema, summary.json's RMSE block (each
estimate against its declared truth), ``[expect]``'s baseline groups and the recording's plots are all derived
from the columns the registered estimators declare, so adding an estimator is one new module here and one
:func:`register` line (docs/architecture.md).

Modules: :mod:`~flightsim.estimators.base` (Output, Measurement, Estimator), :mod:`~flightsim.estimators.single`
(the single antenna), :mod:`~flightsim.estimators.link` (SNR and path counts, the closed-form SNR reference),
:mod:`~flightsim.estimators.array` (the array altimeter and its track), :mod:`~flightsim.estimators.obstacles`,
:mod:`~flightsim.estimators.inclination`, :mod:`~flightsim.estimators.interference` (I/N with
``[[interference.sources]]``).
"""

from __future__ import annotations

from flightsim.estimators.array import ArrayAltimeter
from flightsim.estimators.base import QUANTITIES, Estimator, Measurement, Output, as_measurement
from flightsim.estimators.inclination import Inclination
from flightsim.estimators.interference import InterferenceLevel
from flightsim.estimators.link import Link, SnrReference
from flightsim.estimators.obstacles import Obstacles
from flightsim.estimators.single import SingleAntenna
from flightsim.estimators.track import ArrayTracker, SingleTrack

#: name -> estimator class, in the order they run.
ESTIMATORS: dict[str, type[Estimator]] = {}


def register(cls: type[Estimator]) -> type[Estimator]:
    """Add an estimator class to the registry (after those already there); usable as a decorator. A name
    registered twice, or a column another estimator declares, is an error."""
    if not cls.name or not cls.name.isidentifier():
        raise ValueError(f"estimator {cls.__name__}: name must be an identifier, got {cls.name!r}")
    if cls.name in ESTIMATORS:
        raise ValueError(f"estimator {cls.name!r}: registered already")
    taken = {o.name for c in ESTIMATORS.values() for o in c.outputs}
    clash = sorted(taken & {o.name for o in cls.outputs})
    if clash:
        raise ValueError(f"estimator {cls.name!r}: columns {clash} are declared by another estimator")
    ESTIMATORS[cls.name] = cls
    return cls


def unregister(name: str) -> None:
    """Remove an estimator from the registry (a test's toy, or one a study replaces)."""
    ESTIMATORS.pop(name, None)


def build(setup) -> list[Estimator]:
    """The run's estimators: every registered one its setup enables, built for the run."""
    return [cls(setup) for cls in ESTIMATORS.values() if cls.enabled(setup)]


def outputs(estimators) -> tuple[Output, ...]:
    """The columns the run's estimators write, in registry order."""
    return tuple(o for e in estimators for o in type(e).outputs_for(e.setup))


for _cls in (SingleAntenna, Link, ArrayAltimeter, Obstacles, SnrReference, Inclination, SingleTrack, ArrayTracker,
             InterferenceLevel):
    register(_cls)

__all__ = ["ESTIMATORS", "QUANTITIES", "Estimator", "Measurement", "Output", "as_measurement", "build", "outputs",
           "register", "unregister"]
