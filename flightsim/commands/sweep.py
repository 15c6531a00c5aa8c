"""``flightsim sweep SWEEP.toml --out DIR [--scheduler ADDRESS | --workers N]``: a parameter sweep or
Monte Carlo study on Dask; writes ``DIR/results.parquet`` (one row per run) and resumes where it stopped."""

from __future__ import annotations

import sys
from pathlib import Path

NAME = "sweep"
HELP = "run a parameter sweep / Monte Carlo study on Dask into DIR/results.parquet (resumes where it stopped)"


def add_arguments(p) -> None:
    p.add_argument("sweep_file", type=Path, metavar="SWEEP.toml", help="the sweep file")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="an existing Dask cluster: tcp://host:port or a scheduler file")
    where.add_argument("--workers", type=int, metavar="N",
                       help="LocalCluster worker processes, one thread each (default: the core count; "
                            "0 runs in this process)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="FIELD.PATH=VALUE",
                   help="override a field of the sweep file, e.g. sweep.repeats=4 (repeatable)")
    p.add_argument("--overwrite", action="store_true",
                   help="discard the parts and results DIR holds and start again")
    p.add_argument("--retry-errors", action="store_true", help="run again the runs that ended in an error")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--allow-task-modules", action="store_true",
                   help="let task = \"package.module:function\" import a module outside flightsim.studies (a sweep "
                        "file is code: this runs it)")
    p.add_argument("--allow-outside-paths", action="store_true",
                   help="let the base scenario lie outside the sweep's folder and the one above it, and read files "
                        "outside its own folder")


def run(args) -> int:
    from flightsim.sweep import load_sweep, run_sweep

    sweep = load_sweep(args.sweep_file, args.overrides, allow_task_modules=args.allow_task_modules,
                       allow_outside_paths=args.allow_outside_paths)
    report = run_sweep(sweep, args.out, workers=args.workers, scheduler=args.scheduler,
                       overwrite=args.overwrite, retry_errors=args.retry_errors,
                       progress=not args.no_progress and sys.stderr.isatty())
    print(f"{sweep.name}: {report.n_runs} runs ({report.executed} run now, {report.skipped} already done), "
          f"{report.errors} with errors, {report.wall_time_s:.1f} s -> {report.results}")
    if report.errors:
        print(f"flightsim sweep: {report.errors} of {report.n_runs} runs ended in an error "
              "(status and error columns)", file=sys.stderr)
        return 1
    return 0
