"""The driver: :func:`run_sweep` runs a sweep's pending runs into its output directory."""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flightsim.errors import UserError
from flightsim.sweep.cluster import _iter_cluster, _iter_local, dask_client
from flightsim.sweep.plan import expand_runs
from flightsim.sweep.spec import Sweep, load_sweep
from flightsim.sweep.store import (
    PARTS_DIR,
    RESULTS_NAME,
    _errored,
    _part_ids,
    _prepare_out_dir,
    assemble_results,
    write_part,
)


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
    """Run a sweep into ``out_dir`` (laid out as :mod:`flightsim.sweep.store` says), resuming: runs that have
    a part are skipped.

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
