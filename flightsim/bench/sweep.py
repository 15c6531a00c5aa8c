"""The sweep engine's scaling: runs per second on local Dask clusters of 1 and 2 workers."""

from __future__ import annotations

import contextlib
import os
import time
from typing import Any

import numpy as np

from flightsim.sweep import Run, dask_client, execute_run, run_seed


def benchmark_sweep_scaling(n_runs: int = 24, workers: tuple[int, ...] = (1, 2), trials: int = 256,
                            rounds: int = 3) -> dict:
    """Sweep throughput (runs/s) on ``LocalCluster``s of 1 and 2 workers, and their ratio.

    The runs are the built-in ``beat_snr`` study (Mars radar defaults, ``trials`` ramps each: CPU-bound
    synthesis, noise and FFTs) through the engine's worker path (:func:`execute_run`, one task per run).
    All clusters are started first and warmed up with one run per worker (imports); neither is timed.
    The measurement then alternates between the clusters for ``rounds`` rounds and keeps each one's best
    round, so a burst of load from other processes on the machine penalizes neither side alone. Part
    writing is not included (it happens on the client, overlapped with the workers).

    Returns
    -------
    dict
        ``sweep_scaling`` (best throughput of the largest worker count over the smallest's; the goal is
        >= 1.6 for 2 workers over 1 on 2 cores), ``runs_per_s`` {workers: best runs/s},
        ``runs_per_s_rounds`` {workers: [runs/s of each round]}, ``cpu_s_per_run`` and
        ``wall_s_per_run`` {workers: mean over the best round's runs, measured in the task},
        ``cores_obtained`` {workers: runs/s times CPU s per run, the cores the workers actually got: below
        the worker count when other processes load the machine}, ``client_cpu_s_per_run`` {workers: CPU
        of this process, client and scheduler, per run: the engine's own overhead}, ``n_runs``,
        ``trials``, ``cores``, ``load_average`` (1-minute load average before the measurement).
    """
    from distributed import wait

    base = {"trials": trials}
    runs = [Run(i, i, 0, run_seed(0, i), {}).to_dict() for i in range(n_runs)]
    rounds_rates: dict[int, list[float]] = {n: [] for n in workers}
    best_rows: dict[int, list[dict[str, Any]]] = {}
    client_cpu: dict[int, float] = {}
    with contextlib.ExitStack() as stack:
        clients = {n: stack.enter_context(dask_client(n)) for n in workers}
        for n, client in clients.items():
            client.wait_for_workers(n)
            wait([client.submit(execute_run, "beat_snr", base, runs[0], "", True, pure=False, workers=[w])
                  for w in client.scheduler_info()["workers"]])
        load = os.getloadavg()[0]
        for _ in range(rounds):
            for n, client in clients.items():
                t0, c0 = time.perf_counter(), time.process_time()
                rows = client.gather([client.submit(execute_run, "beat_snr", base, r, "", True, pure=False)
                                      for r in runs])
                rate = n_runs / (time.perf_counter() - t0)
                client_cpu[n] = client_cpu.get(n, 0.0) + (time.process_time() - c0) / (n_runs * rounds)
                bad = [r["error"] for r in rows if r["status"] != "ok"]
                if bad:
                    raise RuntimeError(f"benchmark run failed: {bad[0]}")
                if rate >= max(rounds_rates[n], default=0.0):
                    best_rows[n] = rows
                rounds_rates[n].append(rate)
    best = {n: max(v) for n, v in rounds_rates.items()}
    cpu = {n: float(np.mean([r["cpu_time_s"] for r in rows])) for n, rows in best_rows.items()}
    lo, hi = min(workers), max(workers)
    return {
        "sweep_scaling": best[hi] / best[lo],
        "runs_per_s": best,
        "runs_per_s_rounds": rounds_rates,
        "cpu_s_per_run": cpu,
        "cores_obtained": {n: best[n] * cpu[n] for n in workers},
        "client_cpu_s_per_run": client_cpu,
        "wall_s_per_run": {n: float(np.mean([r["wall_time_s"] for r in rows])) for n, rows in best_rows.items()},
        "n_runs": n_runs,
        "trials": trials,
        "cores": os.cpu_count(),
        "load_average": load,
    }
