"""What an estimator is: the columns it declares and the one hook it implements.

An estimator is one object that measures one quantity of a radar frame. It declares its telemetry columns
(:class:`Output`: name, unit, the truth column it is scored against, what kind of quantity it is, its plot in
the recording) and implements ``measure(inputs) -> row``, where ``inputs`` is the frame's
:class:`flightsim.pipeline.FrameInputs` and the row maps each of its columns to a value (an invalid estimate
is NaN with its ``_valid`` column False, never 0). It may also return a :class:`Measurement`, a row with the
arrays other estimators or the recording use (``products``) and the events it reports (``events``: the frame's
events, the recording's text log). Estimators run in registry order; each sees the
earlier ones' measurements in ``inputs.earlier``.

An estimator is built once per run from the run's :class:`flightsim.pipeline.RadarSetup`, so the state it
keeps (a track) lives for one run only.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import pyarrow as pa

from flightsim.record.telemetry import Column

#: What an estimate measures, for the naive baselines of ``[expect]`` (docs/scenarios.md): "agl" columns are
#: replaced by the constant initial altitude or the raw single antenna, "vz" columns by zero.
QUANTITIES = ("agl", "vz")


@dataclass(frozen=True)
class Output:
    """A telemetry column an estimator writes.

    Attributes
    ----------
    name, unit, description : str
        The column, its unit (Arrow field metadata ``unit``) and its meaning.
    type : pyarrow.DataType
        float64 unless stated (a validity flag is bool, a count int64, a per-triangle list a list of float64).
    truth : str, optional
        The truth column the estimate claims to measure: summary.json's ``rmse`` scores it against that.
    also_against : tuple of str
        Other truths it is scored against as well, to show what it misses (``rmse`` key ``NAME_vs_TRUTH``).
    quantity : str, optional
        One of :data:`QUANTITIES`, what the naive baselines replace.
    plot : str, optional
        The recording's scalar series of the column (an entity path under ``plots/``).
    labels : tuple of str
        The names of an integer code column's values.
    """

    name: str
    unit: str
    description: str = ""
    type: pa.DataType = field(default_factory=pa.float64)
    truth: str | None = None
    also_against: tuple[str, ...] = ()
    quantity: str | None = None
    plot: str | None = None
    labels: tuple[str, ...] = ()

    def __post_init__(self):
        if self.quantity is not None and self.quantity not in QUANTITIES:
            raise ValueError(f"{self.name}.quantity: one of {', '.join(QUANTITIES)}, got {self.quantity!r}")
        if self.plot is not None and not self.plot.startswith("plots/"):
            raise ValueError(f"{self.name}.plot: an entity path under plots/, got {self.plot!r}")

    def column(self) -> Column:
        return Column(self.name, self.type, self.unit, self.description, self.labels)


def flag(name: str, unit: str = "1", description: str = "") -> Output:
    """A validity flag column (bool)."""
    return Output(name, unit, description, pa.bool_())


def count(name: str, description: str = "") -> Output:
    """A count column (int64)."""
    return Output(name, "1", description, pa.int64())


@dataclass(frozen=True)
class Measurement:
    """An estimator's result for one frame: its telemetry ``row`` (column -> value), the arrays it hands to
    later estimators and to the recording (``products``: name -> value) and the ``events`` it reports, (level,
    text) pairs (level "INFO", "WARN" or "ERROR") the pipeline appends to the frame's events."""

    row: Mapping[str, object]
    products: Mapping[str, object] = field(default_factory=dict)
    events: tuple[tuple[str, str], ...] = ()


class Estimator:
    """Base of the registered estimators. A subclass sets ``name``, ``outputs`` and, when a
    ``[processing]`` switch turns it on, ``flag`` (the switch's field name), and implements :meth:`measure`.

    ``enabled(setup)`` decides whether the run has the estimator (its flag by default) and ``outputs_for(setup)``
    its columns in this run (all of ``outputs`` by default); the instance is built per run, ``Estimator(setup)``.
    """

    name: str = ""
    outputs: tuple[Output, ...] = ()
    flag: str | None = None
    optional: bool = False  # enabled by something other than a [processing] flag (not in every run's columns)
    requires: str = ""  # what turns an optional estimator on, for the error naming one of its columns

    def __init__(self, setup):
        self.setup = setup

    @classmethod
    def enabled(cls, setup) -> bool:
        return cls.flag is None or bool(getattr(setup.processing, cls.flag))

    @classmethod
    def enabled_by_config(cls, cfg) -> bool:
        """Whether the scenario ``cfg`` turns on an ``optional`` estimator (what a check without the run's setup
        asks; False by default)."""
        return False

    @classmethod
    def outputs_for(cls, setup) -> tuple[Output, ...]:
        return cls.outputs

    def measure(self, inputs) -> Mapping[str, object] | Measurement:  # pragma: no cover - the interface
        raise NotImplementedError


def as_measurement(result) -> Measurement:
    """An estimator's return value as a Measurement (a plain mapping is its row)."""
    return result if isinstance(result, Measurement) else Measurement(dict(result))
