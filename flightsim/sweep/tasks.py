"""Running one run, on a worker or in this process: the tasks and the row a run becomes.

A task is a function ``(params: dict, seed: int) -> dict[str, float | int | str | bool]``, a row of
metrics. Task "scenario" loads ``base`` with the run's overrides (and ``simulation.seed`` = the run's
seed unless the sweep sets it), runs ``flightsim.Simulation(scenario).run(DIR/runs/run_XXXXXX)`` and
returns the summary's scalar metrics flattened with dotted keys (``rmse.agl_array_m``). A built-in study
is given by its name (:mod:`flightsim.studies`), any other function by ``package.module:function``.

Workers import this module by its path (``flightsim.sweep.tasks``): :func:`execute_run` is what the
cluster runs.
"""

from __future__ import annotations

import importlib
import json
import math
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from flightsim.config import apply_overrides, toml_literal
from flightsim.errors import UserError
from flightsim.sweep.store import LEADING_COLUMNS, RESERVED_COLUMNS, RUNS_DIR

if TYPE_CHECKING:
    from flightsim.sweep.plan import Run

#: The modules a sweep file's ``task = "package.module:function"`` may name without ``--allow-task-modules``: a
#: task is imported and run, so a sweep file naming any other module is code from its author, run as you.
TASK_MODULES = ("flightsim.studies",)

_TASK_CACHE: dict[str, Callable] = {}
_THREADS_LIMITED = False


def one_line(err: BaseException) -> str:
    """An exception as one line: ``Type: message`` (the message's whitespace collapsed)."""
    message = " ".join(str(err).split())
    name = type(err).__name__
    if isinstance(err, UserError) or not message:
        return message or name
    return f"{name}: {message}"


def resolve_task(task: str) -> Callable:
    """The function of a task: a built-in study by name, or ``package.module:function``."""
    fn = _TASK_CACHE.get(task)
    if fn is None:
        from flightsim.studies import STUDIES

        if task in STUDIES:
            fn = STUDIES[task].function
        else:
            module, _, name = task.partition(":")
            fn = getattr(importlib.import_module(module), name)
        _TASK_CACHE[task] = fn
    return fn


def task_module(task: str) -> str | None:
    """The module a ``package.module:function`` task imports (None for "scenario" or a built-in study)."""
    return task.partition(":")[0] if ":" in task else None


def relative_paths(message: str, start: str | Path | None, *paths) -> str:
    """``message`` with each of ``paths`` (and ``start``) written relative to ``start``, the sweep's directory, so
    that an error kept in results.parquet carries no absolute path of the machine."""
    import os

    if start is None:
        return message
    for path in sorted({str(Path(p).resolve()) for p in (*paths, start) if p}, key=len, reverse=True):
        if path in message:
            message = message.replace(path, os.path.relpath(path, Path(start).resolve()))
    return message


def run_params(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """The base table with a run's overrides applied like ``--set field.path=value``."""
    return apply_overrides(base, [f"{k}={toml_literal(v)}" for k, v in overrides.items()])


def flatten_scalars(data: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Scalar leaves of a nested dict with dotted keys (``{"rmse": {"agl_m": 1}}`` -> ``rmse.agl_m``);
    lists and nulls are left out."""
    out: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten_scalars(value, name + "."))
        elif isinstance(value, bool | int | float | str | np.generic):
            out[name] = value
    return out


def scenario_task(scenario_path: str, overrides: dict[str, Any], seed: int, out_dir: str) -> dict[str, Any]:
    """Task "scenario": one simulation with the run's overrides; the summary's scalar metrics.

    Calls ``flightsim.load_scenario(path, overrides)`` (overrides as ``field.path=value`` strings, plus
    ``simulation.seed=<seed>`` unless the sweep sets it) and ``flightsim.Simulation(scenario).run(out_dir)``;
    the metrics are ``out_dir/summary.json`` (or the summary the run returns) flattened with dotted keys.
    """
    from flightsim import Simulation as simulation
    from flightsim import load_scenario as load

    sets = [f"{k}={toml_literal(v)}" for k, v in overrides.items()]
    if "simulation.seed" not in overrides:
        sets.append(f"simulation.seed={int(seed)}")
    run_dir = Path(out_dir)
    if run_dir.exists():
        shutil.rmtree(run_dir)  # a run interrupted before its part was written starts again
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    result = simulation(load(scenario_path, sets)).run(run_dir)
    summary_file = run_dir / "summary.json"
    if summary_file.exists():
        summary = json.loads(summary_file.read_text())
    elif isinstance(result, dict):
        summary = result
    elif isinstance(result, tuple) and result and isinstance(result[-1], dict):
        summary = result[-1]
    else:
        summary = dict(getattr(result, "summary", None) or {})
    return flatten_scalars(summary)


def _limit_threads_once() -> None:
    """One BLAS/OpenMP thread, one synthesis thread and no pipelined frame loop in this worker process
    (workers are processes: they scale, threads fight)."""
    global _THREADS_LIMITED
    if not _THREADS_LIMITED:
        from threadpoolctl import threadpool_limits

        from flightsim.runner import set_pipeline_default
        from radar.synthesis import set_threads

        threadpool_limits(limits=1)
        set_threads(1)
        set_pipeline_default(False)
        _THREADS_LIMITED = True


def _clean_metrics(metrics: Any, reserved: set[str]) -> dict[str, Any]:
    if not isinstance(metrics, dict):
        raise TypeError(f"the task returned {type(metrics).__name__}, expected a dict of metrics")
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        if not isinstance(key, str):
            raise TypeError(f"metric name {key!r} is not a string")
        if isinstance(value, np.generic):
            value = value.item()
        if value is None:
            value = math.nan
        if not isinstance(value, bool | int | float | str):
            raise TypeError(f"metric {key!r} is a {type(value).__name__}, expected a number, string or bool")
        out[f"metric.{key}" if key in reserved else key] = value
    return out


def execute_run(task: str, base: str | dict[str, Any], run: dict[str, Any], out_dir: str,
                limit_threads: bool = True) -> dict[str, Any]:
    """Run one run and return its row; an exception becomes ``status = "error"`` with a one-line message.

    Parameters
    ----------
    task : str
        "scenario", a built-in study or ``package.module:function``.
    base : str or dict
        The scenario file's path ("scenario") or the base parameter table.
    run : dict
        :meth:`Run.to_dict`.
    out_dir : str
        The sweep's directory (task "scenario" writes ``runs/run_XXXXXX`` there).
    limit_threads : bool
        Limit this process's BLAS/OpenMP pools to one thread (on a worker).
    """
    if limit_threads:
        _limit_threads_once()
    overrides = run["overrides"]
    row: dict[str, Any] = {k: run[k] for k in LEADING_COLUMNS}
    row.update(overrides)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        if task == "scenario":
            metrics = scenario_task(base, overrides, run["seed"],
                                    str(Path(out_dir) / RUNS_DIR / f"run_{run['run_id']:06d}"))
        else:
            metrics = resolve_task(task)(run_params(base, overrides), run["seed"])
        metrics = _clean_metrics(metrics, set(RESERVED_COLUMNS) | set(overrides))
        status, error = "ok", None
    except Exception as err:
        base_file = base if isinstance(base, str) else None
        metrics, status, error = {}, "error", relative_paths(one_line(err), out_dir, base_file)
    row.update(status=status, error=error, wall_time_s=time.perf_counter() - t0,
               cpu_time_s=time.process_time() - c0)
    row.update(metrics)
    return row


def error_row(run: Run, err: BaseException, wall_time_s: float = math.nan, out_dir: str | None = None
              ) -> dict[str, Any]:
    """The row of a run whose execution failed outside the task (a worker died, a result was lost)."""
    row: dict[str, Any] = {k: getattr(run, k) for k in LEADING_COLUMNS}
    row.update(run.overrides)
    row.update(status="error", error=relative_paths(one_line(err), out_dir), wall_time_s=wall_time_s,
               cpu_time_s=math.nan)
    return row
