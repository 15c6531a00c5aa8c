"""Parameter sweeps and Monte Carlo runs on Dask: ``flightsim sweep SWEEP.toml --out DIR``.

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

Runs
----
The run list is expanded deterministically: grid points in the order of the parameters (the first one
varies slowest), each crossed with ``samples`` random draws (one seeded generator per random parameter,
``SeedSequence([seed, 1], spawn_key=(parameter index,))``), each repeated ``repeats`` times. Run
``run_id = point_id * repeats + repeat`` gets the seed of ``numpy.random.SeedSequence(seed).spawn(...)``'s
child ``run_id`` (63 bits of its state), so the numbers of a run depend on (seed, run_id) only: adding
workers or resuming never changes them. A run's overrides are applied like ``--set field.path=value`` to
the study's ``base`` table, or handed to ``flightsim.load_scenario`` for task "scenario".

Tasks (one run on a worker) are :mod:`flightsim.sweep.tasks`, the output directory
:mod:`flightsim.sweep.store`.

Execution
---------
On a ``dask.distributed.LocalCluster`` by default (processes, one thread each, BLAS/FFT thread pools
limited to one per worker with ``threadpoolctl``), or on any cluster given its scheduler address
(``tcp://host:port`` or a scheduler file); ``workers=0`` runs in this process (for debugging). Rows come
back to this process, which writes the parts: workers need no shared file system (task "scenario" writes
its run directories on the workers' file system).
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import math
import os
import re
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, model_validator

from flightsim.config import StrictModel, apply_overrides, dump_toml, load_toml, toml_literal, validate  # noqa: F401
from flightsim.errors import UserError
from flightsim.sweep.store import (  # noqa: F401
    LEADING_COLUMNS,
    PARTS_DIR,
    RESERVED_COLUMNS,
    RESOLVED_NAME,
    RESULTS_NAME,
    RUN_LIST_NAME,
    RUNS_DIR,
    SCHEMA_VERSION,
    STATUS_COLUMNS,
    _errored,
    _part_ids,
    _prepare_out_dir,
    assemble_results,
    part_path,
    write_part,
)
from flightsim.sweep.tasks import (  # noqa: F401
    _limit_threads_once,
    error_row,
    execute_run,
    flatten_scalars,
    one_line,
    resolve_task,
    run_params,
    scenario_task,
)

_MAX_RUNS = 10_000_000
_FIELD_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*(\.([A-Za-z_][A-Za-z0-9_]*|[0-9]+))*$"
_TASK_PATTERN = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")

Scalar = bool | int | float | str


# --- the sweep file ---------------------------------------------------------------------------------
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


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int | float):
        return "number"
    return "string"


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

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def task(self) -> str:
        return self.spec.task

    def resolved(self) -> dict[str, Any]:
        """The sweep as a TOML-ready table (defaults filled in, ``--set`` applied, base path absolute)."""
        data = self.spec.model_dump(exclude_none=True)
        data["base"] = self.base
        return {"sweep": data}

    @property
    def spec_hash(self) -> str:
        """SHA-256 (16 hex digits) of the resolved sweep, with the scenario file's content for "scenario"."""
        payload = {"resolved": self.resolved(), "base_sha256": self.base_sha256}
        text = json.dumps(payload, sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _check_task(task: str, source: str) -> None:
    from flightsim.studies import STUDIES

    if task == "scenario" or task in STUDIES:
        return
    if not _TASK_PATTERN.match(task):
        raise UserError(
            f"{source}: sweep.task = {task!r}: unknown task; use scenario, a built-in study "
            f"({', '.join(sorted(STUDIES))}) or an import path package.module:function"
        )
    try:
        fn = resolve_task(task)
    except Exception as err:
        raise UserError(f"{source}: sweep.task = {task!r}: cannot be imported ({one_line(err)})") from None
    if not callable(fn):
        raise UserError(f"{source}: sweep.task = {task!r}: is not a function")


def load_sweep(path: Path | str, overrides: list[str] | None = None) -> Sweep:
    """Read, override (``--set``) and validate a sweep file; every problem is a one-line :class:`UserError`.

    For a built-in study every run's parameters are validated here too, so a bad base or grid value is
    reported before anything runs.
    """
    path = Path(path)
    data = apply_overrides(load_toml(path), overrides)
    spec = validate(SweepFile, data, str(path)).sweep
    _check_task(spec.task, str(path))
    base_sha = None
    if spec.task == "scenario":
        if not isinstance(spec.base, str):
            raise UserError(f"{path}: sweep.base: task scenario needs the scenario file's path")
        scenario = (path.parent / spec.base).resolve()
        if not scenario.is_file():
            raise UserError(f"{path}: sweep.base = {spec.base!r}: no such scenario file ({scenario})")
        base: str | dict[str, Any] = str(scenario)
        base_sha = hashlib.sha256(scenario.read_bytes()).hexdigest()
    else:
        if isinstance(spec.base, str):
            raise UserError(f"{path}: sweep.base = {spec.base!r}: task {spec.task} takes a table of parameters")
        base = dict(spec.base or {})
    sweep = Sweep(spec=spec, source=str(path), base=base, base_sha256=base_sha)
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
            load(sweep.base, sets)
        except UserError as err:
            where = f" with {_describe(point)}" if point else ""
            raise UserError(f"{sweep.source}: sweep.base {Path(sweep.base).name}{where}: {err}") from None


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


# --- the run list -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Run:
    """One run of a sweep: its identity, its seed and its overrides (field path -> value)."""

    run_id: int
    point_id: int
    repeat: int
    seed: int
    overrides: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"run_id": self.run_id, "point_id": self.point_id, "repeat": self.repeat, "seed": self.seed,
                "overrides": dict(self.overrides)}


def run_seed(base_seed: int, run_id: int) -> int:
    """The seed of run ``run_id``: child ``run_id`` of ``SeedSequence(base_seed).spawn``, as 63 bits."""
    child = np.random.SeedSequence(base_seed, spawn_key=(run_id,))
    return int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))


def _draw(dist: Distribution, samples: int, rng: np.random.Generator) -> list[Any]:
    if isinstance(dist, UniformDistribution):
        return [float(v) for v in rng.uniform(dist.low, dist.high, samples)]
    if isinstance(dist, NormalDistribution):
        return [float(v) for v in rng.normal(dist.mean, dist.std, samples)]
    values = _normalize_values(dist.values)
    return [values[i] for i in rng.integers(0, len(values), samples)]


def _normalize_values(values: list[Any]) -> list[Any]:
    """Numbers of one axis share one type: all float when any is a float (one Parquet column type)."""
    if any(isinstance(v, float) for v in values) and all(_kind(v) == "number" for v in values):
        return [float(v) for v in values]
    return list(values)


def expand_runs(sweep: Sweep) -> list[Run]:
    """The sweep's runs, in ``run_id`` order (module docstring: "Runs")."""
    spec = sweep.spec
    grid = [(p.field, _normalize_values(p.values)) for p in spec.parameter if p.values is not None]
    draws: dict[str, list[Any]] = {}
    for index, p in enumerate(spec.parameter):
        if p.distribution is not None:
            rng = np.random.default_rng(np.random.SeedSequence([spec.seed, 1], spawn_key=(index,)))
            draws[p.field] = _draw(p.distribution, spec.samples, rng)
    order = [p.field for p in spec.parameter]
    runs: list[Run] = []
    point = 0
    for combo in itertools.product(*(values for _, values in grid)):
        fixed = dict(zip((name for name, _ in grid), combo))
        for s in range(spec.samples or 1):
            merged = {**fixed, **{name: values[s] for name, values in draws.items()}}
            overrides = {name: merged[name] for name in order}
            for r in range(spec.repeats):
                run_id = point * spec.repeats + r
                runs.append(Run(run_id, point, r, run_seed(spec.seed, run_id), overrides))
            point += 1
    return runs


# --- executing the run list ---------------------------------------------------------------------------
@contextlib.contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: on an existing cluster (``scheduler``: ``tcp://host:port`` or a scheduler
    file) or on a new ``LocalCluster`` of ``workers`` processes with one thread each (default: the core
    count). The cluster it starts is closed on exit."""
    import logging

    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            if "://" not in scheduler and Path(scheduler).is_file():
                client = Client(scheduler_file=scheduler, timeout="20s")
            else:
                client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError, ValueError) as err:
            raise UserError(f"--scheduler {scheduler}: cannot connect ({one_line(err)})") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers if workers is not None else (os.cpu_count() or 1)
    if n < 1:
        raise UserError(f"--workers {n}: must be >= 1 for a cluster (0 runs in this process)")
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                           silence_logs=logging.ERROR)
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def _warm_up(task: str) -> None:
    """Limit the worker's threads and import the task's modules (their failure shows in the runs' rows)."""
    _limit_threads_once()
    if task == "scenario":
        import flightsim  # noqa: F401
    else:
        resolve_task(task)


def _iter_cluster(client: Any, sweep: Sweep, runs: list[Run], out_dir: str) -> Iterator[dict[str, Any]]:
    """Rows of ``runs`` as they finish on the cluster; at most a few tasks per thread are in flight."""
    from distributed import as_completed

    nthreads = max(1, sum(client.nthreads().values()))
    window = max(4 * nthreads, 16)
    todo = iter(runs)
    by_key: dict[str, Run] = {}

    def submit(run: Run):
        fut = client.submit(execute_run, sweep.task, sweep.base, run.to_dict(), out_dir, True, pure=False)
        by_key[fut.key] = run
        return fut

    with contextlib.suppress(Exception):  # import the task on every worker first (not in any run's time)
        client.run(_warm_up, sweep.task)
    pending = as_completed([submit(r) for r in itertools.islice(todo, window)])
    for fut in pending:
        run = by_key.pop(fut.key)
        try:
            row = fut.result()
        except Exception as err:  # the worker died or the result was lost: this run failed, not the sweep
            row = error_row(run, err)
        fut.release()
        nxt = next(todo, None)
        if nxt is not None:
            pending.add(submit(nxt))
        yield row


def _iter_local(sweep: Sweep, runs: list[Run], out_dir: str) -> Iterator[dict[str, Any]]:
    from threadpoolctl import threadpool_limits

    from radar.synthesis import set_threads

    previous = set_threads(1)
    try:
        with threadpool_limits(limits=1):
            for run in runs:
                yield execute_run(sweep.task, sweep.base, run.to_dict(), out_dir, False)
    finally:
        set_threads(previous)


@dataclass(frozen=True)
class SweepReport:
    """What :func:`run_sweep` did."""

    out_dir: str
    n_runs: int
    executed: int
    skipped: int
    errors: int
    results: str | None
    wall_time_s: float


def run_sweep(sweep: Sweep | Path | str, out_dir: Path | str, *, overrides: list[str] | None = None,
              workers: int | None = None, scheduler: str | None = None, client: Any = None,
              overwrite: bool = False, retry_errors: bool = False, progress: bool = True) -> SweepReport:
    """Run a sweep into ``out_dir`` (module docstring), resuming: runs that have a part are skipped.

    A script that calls this with a ``LocalCluster`` must do so under ``if __name__ == "__main__":``
    (the workers are spawned processes that import the main module).

    Parameters
    ----------
    sweep : Sweep or path
        A :class:`Sweep` or a sweep file (``overrides`` are ``--set`` texts applied to the file).
    workers : int, optional
        Processes of the ``LocalCluster`` (one thread each; default the core count); 0 runs in this
        process.
    scheduler : str, optional
        Address or scheduler file of an existing Dask cluster.
    client : distributed.Client, optional
        An existing client to use instead (it is not closed).
    overwrite : bool
        Discard the parts and results ``out_dir`` holds (of this or another sweep) and start again.
    retry_errors : bool
        Run again the runs whose part has status "error".
    progress : bool
        Show a progress bar (tqdm, on stderr).
    """
    from tqdm import tqdm

    t0 = time.perf_counter()
    if not isinstance(sweep, Sweep):
        sweep = load_sweep(sweep, overrides)
    if sum(x is not None for x in (workers, scheduler, client)) > 1:
        raise UserError("--workers, --scheduler: give one of them")
    if workers is not None and workers < 0:
        raise UserError(f"--workers {workers}: must be >= 0")
    out_dir = Path(out_dir)
    runs = expand_runs(sweep)
    _prepare_out_dir(out_dir, sweep, runs, overwrite)
    for stale in (out_dir / PARTS_DIR).glob(".run_*.tmp"):  # a part being written when a sweep was killed
        stale.unlink(missing_ok=True)
    wanted = {r.run_id for r in runs}
    done = _part_ids(out_dir) & wanted
    if retry_errors:
        done -= _errored(out_dir, done)
    pending = [r for r in runs if r.run_id not in done]
    executed = 0
    bar = tqdm(total=len(runs), initial=len(runs) - len(pending), desc=sweep.name, unit="run",
               disable=not progress, dynamic_ncols=True)
    try:
        if pending:
            with contextlib.ExitStack() as stack:
                if workers == 0:
                    rows = _iter_local(sweep, pending, str(out_dir))
                else:
                    if client is None:
                        client = stack.enter_context(dask_client(workers, scheduler))
                    rows = _iter_cluster(client, sweep, pending, str(out_dir))
                for row in rows:
                    write_part(out_dir, row)
                    executed += 1
                    bar.update(1)
    finally:
        bar.close()
    table = assemble_results(out_dir, runs, [p.field for p in sweep.spec.parameter])
    errors = 0 if table is None else sum(s != "ok" for s in table.column("status").to_pylist())
    return SweepReport(
        out_dir=str(out_dir), n_runs=len(runs), executed=executed, skipped=len(runs) - len(pending),
        errors=errors, results=None if table is None else str(out_dir / RESULTS_NAME),
        wall_time_s=time.perf_counter() - t0,
    )
