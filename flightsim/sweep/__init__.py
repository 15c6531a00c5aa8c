"""Parameter sweeps and Monte Carlo runs on Dask: ``flightsim sweep SWEEP.toml --out DIR``.

The sweep file is :mod:`flightsim.sweep.spec`, the run list :mod:`flightsim.sweep.plan`, tasks (one run
on a worker) :mod:`flightsim.sweep.tasks`, the output directory :mod:`flightsim.sweep.store`.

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
import itertools
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flightsim.config import StrictModel, apply_overrides, dump_toml, load_toml, toml_literal, validate  # noqa: F401
from flightsim.errors import UserError
from flightsim.sweep.plan import Run, expand_runs, run_seed  # noqa: F401
from flightsim.sweep.spec import (  # noqa: F401
    ChoiceDistribution,
    Distribution,
    NormalDistribution,
    Parameter,
    Scalar,
    Sweep,
    SweepFile,
    SweepSection,
    UniformDistribution,
    load_sweep,
)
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
