"""Where the runs execute: a Dask cluster, or this process.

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
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from flightsim.errors import UserError
from flightsim.sweep.tasks import _limit_threads_once, error_row, execute_run, one_line, resolve_task

if TYPE_CHECKING:
    from flightsim.sweep.plan import Run
    from flightsim.sweep.spec import Sweep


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
    # the scheduler, the workers and the dashboard on the loopback interface: a local cluster is this machine's
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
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
            row = error_row(run, err, out_dir=out_dir)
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
