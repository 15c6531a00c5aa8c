"""Urban landings per hour on this machine through ``flightsim sweep``: ``landing_throughput``.

A small sweep of the shipped urban landing (``scenarios/earth_landing_urban.toml`` as shipped, the recording
off, two seeds; the quick run one seed and its first two seconds only) is run by the command itself, in a
child process, on a local cluster of one worker per core; the throughput is the runs over the sweep's wall
time, start-up of the cluster included, as a user's sweep sees it. With the quick run's short flights the
figure counts those.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: Runs of the sweep (seeds of the shipped landing), the quick run's, and its flight, s.
RUNS = 2
QUICK_RUNS = 1
QUICK_DURATION_S = 2.0
CHILD_TIMEOUT_S = 1800.0


def sweep_text(scenario: Path, runs: int, duration_s: float | None) -> str:
    """The sweep file: the scenario ``runs`` times with seeds of their own, the recording off, and the flight
    cut to ``duration_s`` when given."""
    text = (f'[sweep]\nname = "bench_landing"\nbase = "{scenario.as_posix()}"\nseed = 1\nrepeats = {int(runs)}\n\n'
            '[[sweep.parameter]]\nfield = "output.rerun"\nvalues = [false]\n')
    if duration_s is not None:
        text += f'\n[[sweep.parameter]]\nfield = "simulation.duration_s"\nvalues = [{float(duration_s)!r}]\n'
    return text


def landing_throughput(quick: bool) -> dict:
    """``landing_throughput`` (runs per hour of the sweep's wall time), the sweep's runs, workers, wall time
    and the simulated seconds a run flew (``landing_sweep_flight_s``, the mean over the runs)."""
    import pyarrow.parquet as pq

    from flightsim.shipped import scenario

    workers = max(1, os.cpu_count() or 1)
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        sweep_file = folder / "landing.toml"
        base = Path(scenario("earth_landing_urban.toml")).resolve()
        sweep_file.write_text(sweep_text(base, QUICK_RUNS if quick else RUNS, QUICK_DURATION_S if quick else None))
        out = folder / "out"
        cmd = [sys.executable, "-m", "flightsim", "sweep", str(sweep_file), "--out", str(out), "--workers",
               str(workers), "--no-progress", "--allow-outside-paths"]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=CHILD_TIMEOUT_S)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            tail = [line for line in (proc.stderr or proc.stdout).splitlines() if line.strip()]
            raise RuntimeError(f"flightsim sweep exited {proc.returncode}: {tail[-1] if tail else 'no output'}")
        table = pq.read_table(out / "results.parquet").to_pydict()
    ok = [i for i, s in enumerate(table["status"]) if s == "ok"]
    flown = [float(table["sim_time_s"][i]) for i in ok] if "sim_time_s" in table else []
    return {"landing_throughput": 3600.0 * len(ok) / wall, "landing_sweep_runs": len(ok),
            "landing_sweep_workers": workers, "landing_sweep_wall_s": wall,
            "landing_sweep_flight_s": sum(flown) / len(flown) if flown else None}
