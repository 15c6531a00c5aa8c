"""``flightsim reprocess RUN --out DIR [--set processing.FIELD=VALUE]``: the estimators again on a run's saved IF
(``flightsim run --save-if``), without re-simulating."""

from __future__ import annotations

from pathlib import Path

NAME = "reprocess"
HELP = "run the estimators again on a run's saved IF (run --save-if): telemetry.parquet in DIR"


def add_arguments(p) -> None:
    from flightsim.commands.run import add_set_argument

    p.add_argument("run_dir", type=Path, metavar="RUN", help="run directory written with --save-if")
    p.add_argument("--out", type=Path, required=True, help="output directory (must be empty unless --overwrite)")
    p.add_argument("--overwrite", action="store_true", help="replace the files of a previous reprocess in DIR")
    p.add_argument("--scenario-dir", type=Path, default=None, metavar="DIR", help="the folder of the scenario "
                   "file the run was made from, for the files it names (default: RUN)")
    add_set_argument(p)


def run(args) -> int:
    from flightsim.errors import UserError
    from flightsim.record.reprocess import reprocess
    from flightsim.rundir import RunDirLock, check_out_dir, prepare_out_dir

    if args.out.resolve() == args.run_dir.resolve():
        raise UserError(f"--out {args.out}: the run's own directory; give another")
    with RunDirLock(check_out_dir(args.out, args.overwrite)):
        out = prepare_out_dir(args.out, args.overwrite)
        table = reprocess(args.run_dir, out, args.overrides, args.scenario_dir)
    print(f"flightsim reprocess: {table.num_rows} frames -> {out / 'telemetry.parquet'}")
    return 0
