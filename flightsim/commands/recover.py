"""``flightsim recover RUN_DIR``: make whole what a run that did not close left behind (killed, crashed, or
stopped by a full disk): the telemetry stream compacted to ``telemetry.parquet`` with every complete batch, the
recording cut back to its last complete message, the run's scratch files removed. The directory is locked
while it works, so a run still writing into it is refused. It writes no summary: a run that ended without
one was killed before its end."""

from __future__ import annotations

import json
from pathlib import Path

from flightsim.errors import UserError

NAME = "recover"
HELP = "repair a run directory a killed or failed run left behind: compact its telemetry, cut its recording"


def add_arguments(p) -> None:
    p.add_argument("run_dir", type=Path, help="the run directory")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def recover(run_dir: Path) -> dict:
    """Repair ``run_dir`` in place; returns what was done and what it holds now."""
    from flightsim.commands.inspect import inspect_target
    from flightsim.record import rrd_file
    from flightsim.record.telemetry import PARQUET_NAME, STREAM_NAME, compact
    from flightsim.rundir import RunDirLock
    from flightsim.sinks.summary import RESERVE_NAME, SUMMARY_NAME

    if not run_dir.is_dir():
        raise UserError(f"{run_dir}: not a run directory")
    done: list[str] = []
    with RunDirLock(run_dir):
        for scratch in (RESERVE_NAME, PARQUET_NAME + ".part"):
            if (run_dir / scratch).exists():
                (run_dir / scratch).unlink()
                done.append(f"removed {scratch}")
        stream = run_dir / STREAM_NAME
        if stream.exists() and (run_dir / PARQUET_NAME).exists():
            stream.unlink()  # compaction had finished: the Parquet file is the whole stream
            done.append(f"removed {STREAM_NAME} (already compacted)")
        elif stream.exists():
            try:
                table = compact(run_dir)
            except OSError as err:
                raise UserError(f"{run_dir / PARQUET_NAME}: cannot be written ({err.strerror or err}); "
                                f"free some space and run flightsim recover again") from None
            done.append(f"compacted {STREAM_NAME} to {PARQUET_NAME} ({table.num_rows} rows)")
        rrd = run_dir / "recording.rrd"
        if rrd.exists():
            dropped = rrd_file.cut_to_complete(rrd)
            if dropped:
                done.append(f"cut recording.rrd to its last complete message ({dropped} bytes dropped)")
    info = inspect_target(run_dir)
    info["recovered"] = done
    if not (run_dir / SUMMARY_NAME).exists():
        info["missing"] = [SUMMARY_NAME]
    return info


def run(args) -> int:
    info = recover(args.run_dir)
    if args.json:
        print(json.dumps(info, indent=2, default=str))
        return 0
    print(f"{info['target']}")
    for line in info["recovered"] or ["nothing to repair"]:
        print(f"  {line}")
    if "telemetry" in info:
        print(f"  telemetry: {info['telemetry']['rows']} rows")
    if "recording" in info:
        print(f"  recording: {info['recording']['frames']} frames")
    if info.get("missing"):
        print(f"  no {', '.join(info['missing'])}: the run was killed before it ended")
    return 0
