"""``flightsim inspect RUN_DIR | FILE.rrd``: what a run wrote, read back from its files."""

from __future__ import annotations

import json
from pathlib import Path

from flightsim.errors import UserError

NAME = "inspect"
HELP = "print a run's summary, entity paths, timelines and frame counts, read back from its files"


def add_arguments(p) -> None:
    p.add_argument("target", type=Path, help="a run directory or a .rrd file")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def inspect_target(target: Path) -> dict:
    from flightsim.record.rerun_log import read_rrd
    from flightsim.record.telemetry import PARQUET_NAME, STREAM_NAME, read_telemetry

    if not target.exists():
        raise UserError(f"{target}: no such file or directory")
    info: dict = {"target": str(target)}
    if target.is_dir():
        rrd = target / "recording.rrd"
        summary = target / "summary.json"
        if summary.exists():
            try:
                info["summary"] = json.loads(summary.read_text())
            except json.JSONDecodeError as err:
                raise UserError(f"{summary}: not valid JSON ({err.msg} at line {err.lineno})") from None
        if (target / PARQUET_NAME).exists() or (target / STREAM_NAME).exists():
            table = read_telemetry(target)
            info["telemetry"] = {"rows": table.num_rows, "columns": table.column_names}
    else:
        rrd = target
    if rrd.exists():
        if rrd.suffix != ".rrd":
            raise UserError(f"{rrd}: not a .rrd file")
        try:
            s = read_rrd(rrd)
        except Exception as err:  # the reader's own error says what is wrong with the file
            raise UserError(f"{rrd}: cannot be read as a Rerun recording ({err})") from None
        info["recording"] = {
            "entity_paths": list(s.entity_paths),
            "timelines": list(s.timelines),
            "frames": s.frames,
            "rows": dict(s.rows),
        }
    if len(info) == 1:
        raise UserError(f"{target}: holds no summary.json, telemetry or recording.rrd")
    return info


def run(args) -> int:
    info = inspect_target(args.target)
    if args.json:
        print(json.dumps(info, indent=2, default=str))
        return 0
    print(f"{info['target']}")
    if "summary" in info:
        s = info["summary"]
        for key in ("frames", "sim_time_s", "wall_time_s", "seed", "planet", "end_reason"):
            if key in s:
                print(f"  {key}: {s[key]}")
    if "telemetry" in info:
        print(f"  telemetry: {info['telemetry']['rows']} rows, {len(info['telemetry']['columns'])} columns")
    if "recording" in info:
        r = info["recording"]
        print(f"  recording: {r['frames']} frames; timelines {', '.join(r['timelines'])}")
        for path in r["entity_paths"]:
            print(f"    {path:32s} {r['rows'][path]} rows")
    return 0
