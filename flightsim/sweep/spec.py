"""The sweep file: its models, :func:`load_sweep` and the checks made before anything runs.

A sweep file (TOML, validated at load time; unknown keys are errors)::

    [sweep]
    name = "beat_snr_grid"
    task = "beat_snr"          # "scenario" (default), a built-in study, or "package.module:function"
    seed = 7                   # base seed; each run's seed is spawned from it
    repeats = 2                # Monte Carlo repetitions of every parameter point
    samples = 10               # random points drawn (only with distribution parameters)

    [sweep.base]               # task "scenario": base = "path/relative/to/this/file.toml" instead
    trials = 64

    [[sweep.parameter]]        # a grid axis: several form the Cartesian product
    field = "altitude_m"
    values = [1000.0, 2000.0]

    [[sweep.parameter]]        # a random axis: `samples` seeded draws
    field = "snr_db"
    distribution = { kind = "uniform", low = 0.0, high = 10.0 }   # or normal (mean, std), choice (values)

The runs a sweep expands to are :mod:`flightsim.sweep.plan`'s, the tasks :mod:`flightsim.sweep.tasks`'.

A sweep file is code: ``task = "package.module:function"`` imports that module and runs the function. A module
outside :data:`flightsim.sweep.tasks.TASK_MODULES` (``flightsim.studies``) is refused, before it is imported,
unless ``allow_task_modules`` (``flightsim sweep --allow-task-modules``). Task "scenario"'s ``base`` is relative
to the sweep file and must stay inside the sweep file's folder or the folder above it (a ``sweeps/`` folder
beside its scenarios, as ``scenarios/`` ships them) unless ``allow_outside_paths``
(``--allow-outside-paths``), which the scenario's own files are then read with too.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from flightsim.config import StrictModel, apply_overrides, load_toml, toml_literal, validate
from flightsim.errors import UserError
from flightsim.sweep.plan import Run, _kind, expand_runs
from flightsim.sweep.store import RESERVED_COLUMNS
from flightsim.sweep.tasks import TASK_MODULES, one_line, resolve_task, run_params, task_module

_MAX_RUNS = 10_000_000
_FIELD_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*(\.([A-Za-z_][A-Za-z0-9_]*|[0-9]+))*$"
_TASK_PATTERN = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")

Scalar = bool | int | float | str


class UniformDistribution(StrictModel):
    kind: Literal["uniform"]
    low: float
    high: float

    @model_validator(mode="after")
    def _check(self):
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ValueError("uniform needs finite low < high")
        return self


class NormalDistribution(StrictModel):
    kind: Literal["normal"]
    mean: float
    std: float = Field(gt=0, allow_inf_nan=False)


class ChoiceDistribution(StrictModel):
    kind: Literal["choice"]
    values: list[Scalar] = Field(min_length=1)


Distribution = Annotated[UniformDistribution | NormalDistribution | ChoiceDistribution, Field(discriminator="kind")]


def _same_kind(values: list[Any], what: str) -> None:
    kinds = {_kind(v) for v in values}
    if len(kinds) > 1:
        raise ValueError(f"{what} mixes {' and '.join(sorted(kinds))} values")


class Parameter(StrictModel):
    """One axis of a sweep: a grid (``values``) or a random draw (``distribution``)."""

    field: str = Field(pattern=_FIELD_PATTERN)
    values: list[Scalar] | None = Field(None, min_length=1)
    distribution: Distribution | None = None

    @model_validator(mode="after")
    def _check(self):
        if (self.values is None) == (self.distribution is None):
            raise ValueError("give values (a grid) or distribution (random draws), exactly one")
        if self.field in RESERVED_COLUMNS:
            raise ValueError(f"field {self.field!r} is a reserved column name")
        if self.values is not None:
            _same_kind(self.values, "values")
        if isinstance(self.distribution, ChoiceDistribution):
            _same_kind(self.distribution.values, "distribution.values")
        return self


class SweepSection(StrictModel):
    """The ``[sweep]`` table."""

    name: str = Field(min_length=1)
    task: str = "scenario"
    base: str | dict[str, Any] | None = None
    seed: int = Field(0, ge=0)
    repeats: int = Field(1, ge=1)
    samples: int | None = Field(None, ge=1)
    parameter: list[Parameter] = Field(default_factory=list)

    @model_validator(mode="after")
    def _check(self):
        fields = [p.field for p in self.parameter]
        dup = sorted({f for f in fields if fields.count(f) > 1})
        if dup:
            raise ValueError(f"parameter field {dup[0]!r} is given twice")
        random = any(p.distribution is not None for p in self.parameter)
        if random and self.samples is None:
            raise ValueError("samples is required with distribution parameters")
        if self.samples is not None and not random:
            raise ValueError("samples needs at least one distribution parameter")
        n = self.repeats * (self.samples or 1) * math.prod(len(p.values) for p in self.parameter if p.values)
        if n > _MAX_RUNS:
            raise ValueError(f"{n} runs is more than {_MAX_RUNS}")
        return self


class SweepFile(StrictModel):
    sweep: SweepSection


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: its ``[sweep]`` table and where it came from.

    ``base`` is the study's base table, or for task "scenario" the scenario file's absolute path.
    """

    spec: SweepSection
    source: str
    base: str | dict[str, Any]
    base_sha256: str | None = None
    allow_outside_paths: bool = True

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def task(self) -> str:
        return self.spec.task

    def resolved(self, relative_to: Path | str | None = None) -> dict[str, Any]:
        """The sweep as a TOML-ready table (defaults filled in, ``--set`` applied); a scenario base's path
        relative to the folder ``relative_to`` (where the table is written), absolute without it."""
        data = self.spec.model_dump(exclude_none=True)
        data["base"] = self.base
        if isinstance(self.base, str) and relative_to is not None:
            data["base"] = os.path.relpath(self.base, Path(relative_to).resolve())
        return {"sweep": data}

    @property
    def spec_hash(self) -> str:
        """SHA-256 (16 hex digits) of the resolved sweep, with the scenario file's content and name (not its
        folder) for "scenario", so a sweep read back from its resolved file elsewhere has the same hash."""
        resolved = self.resolved()
        if isinstance(self.base, str):
            resolved["sweep"]["base"] = Path(self.base).name
        payload = {"resolved": resolved, "base_sha256": self.base_sha256}
        text = json.dumps(payload, sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _check_task(task: str, source: str, allow_task_modules: bool = False) -> None:
    from flightsim.studies import STUDIES

    if task == "scenario" or task in STUDIES:
        return
    if not _TASK_PATTERN.match(task):
        raise UserError(
            f"{source}: sweep.task = {task!r}: unknown task; use scenario, a built-in study "
            f"({', '.join(sorted(STUDIES))}) or an import path package.module:function"
        )
    module = task_module(task)
    if not allow_task_modules and module not in TASK_MODULES:
        raise UserError(
            f"{source}: sweep.task = {task!r}: would import and run module {module!r}, which is not in the "
            f"allow-list ({', '.join(TASK_MODULES)}); a sweep file is code: pass --allow-task-modules to run it"
        )
    try:
        fn = resolve_task(task)
    except Exception as err:
        raise UserError(f"{source}: sweep.task = {task!r}: cannot be imported ({one_line(err)})") from None
    if not callable(fn):
        raise UserError(f"{source}: sweep.task = {task!r}: is not a function")


def load_sweep(path: Path | str, overrides: list[str] | None = None, *, allow_task_modules: bool = False,
               allow_outside_paths: bool = True) -> Sweep:
    """Read, override (``--set``) and validate a sweep file; every problem is a one-line :class:`UserError`.

    For a built-in study every run's parameters are validated here too, so a bad base or grid value is
    reported before anything runs. ``allow_task_modules``: a task may import a module outside
    :data:`~flightsim.sweep.tasks.TASK_MODULES`; ``allow_outside_paths``: the base scenario may lie outside the
    sweep's folder and the one above it, and read files outside its own (the module docstring).
    """
    path = Path(path)
    data = apply_overrides(load_toml(path), overrides)
    spec = validate(SweepFile, data, str(path)).sweep
    _check_task(spec.task, str(path), allow_task_modules)
    base_sha = None
    if spec.task == "scenario":
        if not isinstance(spec.base, str):
            raise UserError(f"{path}: sweep.base: task scenario needs the scenario file's path")
        scenario = (path.parent / spec.base).resolve()
        if not allow_outside_paths:
            root = path.parent.resolve().parent
            if Path(spec.base).is_absolute() or not scenario.is_relative_to(root):
                raise UserError(f"{path}: sweep.base = {spec.base!r}: outside the sweep file's folder and the one "
                                "above it (an absolute path, or .. out of them); pass --allow-outside-paths to "
                                "read it")
        if not scenario.is_file():
            raise UserError(f"{path}: sweep.base = {spec.base!r}: no such scenario file (relative to the sweep "
                            "file)")
        base: str | dict[str, Any] = str(scenario)
        base_sha = hashlib.sha256(scenario.read_bytes()).hexdigest()
    else:
        if isinstance(spec.base, str):
            raise UserError(f"{path}: sweep.base = {spec.base!r}: task {spec.task} takes a table of parameters")
        base = dict(spec.base or {})
    sweep = Sweep(spec=spec, source=str(path), base=base, base_sha256=base_sha,
                  allow_outside_paths=allow_outside_paths)
    _validate_study_runs(sweep)
    return sweep


def _validate_scenario_runs(sweep: Sweep, runs: list[Run]) -> None:
    """Load the scenario with each grid value once (the other parameters at the first run's values), so
    an override the scenario refuses is a one-line error before anything runs. Needs the runner."""
    import flightsim

    load = getattr(flightsim, "load_scenario", None)
    if load is None or not runs:
        return
    first = runs[0].overrides
    points = [first]
    for p in sweep.spec.parameter:
        for value in p.values or ():
            point = {**first, p.field: value}
            if point not in points:
                points.append(point)
    for point in points:
        sets = [f"{k}={toml_literal(v)}" for k, v in point.items()]
        try:
            if not sweep.allow_outside_paths:
                from flightsim.scenario.checks import check_paths_inside

                check_paths_inside(apply_overrides(load_toml(Path(sweep.base)), sets), Path(sweep.base).parent,
                                   sweep.base)
            load(sweep.base, sets)
        except UserError as err:
            where = f" with {_describe(point)}" if point else ""
            reason = str(err).replace(sweep.base, os.path.relpath(sweep.base, Path(sweep.source).resolve().parent))
            raise UserError(f"{sweep.source}: sweep.base {Path(sweep.base).name}{where}: {reason}") from None


def _validate_study_runs(sweep: Sweep) -> None:
    from flightsim.studies import STUDIES

    if sweep.task == "scenario":
        _validate_scenario_runs(sweep, expand_runs(sweep))
        return
    study = STUDIES.get(sweep.task)
    if study is None:
        return
    checked: set[str] = set()
    for run in expand_runs(sweep):
        key = json.dumps(run.overrides, sort_keys=True)
        if key in checked:
            continue
        checked.add(key)
        params = run_params(sweep.base, run.overrides)
        where = f"{sweep.source}: sweep.base" + (f" with {_describe(run.overrides)}" if run.overrides else "")
        study.validate(params, where)


def _describe(overrides: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in overrides.items())
