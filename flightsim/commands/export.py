"""``flightsim export RUN --format mcap|csv|mat --out FILE``: a run's telemetry (and saved IF, events) in
another format (flightsim.record.export)."""

from __future__ import annotations

from pathlib import Path

NAME = "export"
HELP = "write a run's data as MCAP (Foxglove), CSV or a MATLAB file"


def add_arguments(p) -> None:
    from flightsim.record.export import FORMATS

    p.add_argument("run_dir", type=Path, metavar="RUN", help="run directory")
    p.add_argument("--format", required=True, choices=FORMATS, help="mcap: schema'd channels a frame each; csv: "
                   "the telemetry; mat: the telemetry and, when saved (--save-if), the IF")
    p.add_argument("--out", type=Path, required=True, metavar="FILE", help="file to write")
    p.add_argument("--overwrite", action="store_true", help="replace FILE when it exists")


def run(args) -> int:
    from flightsim.errors import UserError
    from flightsim.record.export import export

    if not args.run_dir.is_dir():
        raise UserError(f"{args.run_dir}: not a run directory")
    if args.out.exists() and not args.overwrite:
        raise UserError(f"--out {args.out}: exists (give --overwrite to replace it)")
    if args.out.is_dir():
        raise UserError(f"--out {args.out}: is a directory; give a file")
    if not args.out.parent.is_dir():
        raise UserError(f"--out {args.out}: its folder {args.out.parent} does not exist")
    n = export(args.run_dir, args.format, args.out)
    print(f"flightsim export: {n} {'messages' if args.format == 'mcap' else 'frames'} -> {args.out}")
    return 0
