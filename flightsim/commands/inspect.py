"""``flightsim inspect RUN_DIR | FILE.rrd``: what a run wrote, read back from its files, as far as they go: the
telemetry stream of a run that did not close (killed, or on a full disk) is read batch by batch to its last
complete batch, and a recording cut short mid-message to its last complete message, without changing the
files (``flightsim recover`` repairs them)."""

from __future__ import annotations

import json
import tempfile
import warnings
from pathlib import Path

from flightsim.errors import UserError

NAME = "inspect"
HELP = "print a run's summary, entity paths, timelines and frame counts, read back from its files"


def add_arguments(p) -> None:
    p.add_argument("target", type=Path, help="a run directory or a .rrd file")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def telemetry_info(target: Path) -> dict | None:
    """Rows and columns of a run directory's telemetry (the Parquet file, else every complete batch of the
    stream, with ``complete`` False when the stream was cut short); None without either file."""
    from flightsim.record.telemetry import PARQUET_NAME, STREAM_NAME, read_stream, read_telemetry

    if (target / PARQUET_NAME).exists():
        table = read_telemetry(target / PARQUET_NAME)
        return {"rows": table.num_rows, "columns": table.column_names, "file": PARQUET_NAME, "complete": True}
    if not (target / STREAM_NAME).exists():
        return None
    read = read_stream(target / STREAM_NAME)
    if read.table is None:
        return {"rows": 0, "columns": [], "file": STREAM_NAME, "complete": False,
                "note": "the stream holds no schema: the run ended before it wrote one"}
    return {"rows": read.table.num_rows, "columns": read.table.column_names, "file": STREAM_NAME,
            "complete": read.complete}


def recording_info(rrd: Path) -> dict:
    """Entity paths, timelines, frames and rows of a recording; one cut short is read up to its last complete
    message (from a copy: the file is left as it is), ``truncated_bytes`` saying what was left out."""
    from flightsim.record import rrd_file

    if rrd.suffix != ".rrd":
        raise UserError(f"{rrd}: not a .rrd file")
    extent = rrd_file.scan(rrd)
    if extent is not None and extent.truncated:
        with tempfile.TemporaryDirectory() as tmp:
            whole = Path(tmp) / rrd.name
            rrd_file.copy_complete(rrd, whole)
            info = _read_recording(whole, rrd)
        info["truncated_bytes"] = extent.size - extent.complete
        return info
    return _read_recording(rrd, rrd)


def _read_recording(path: Path, named: Path) -> dict:
    from flightsim.record.rerun_log import read_rrd

    try:
        with warnings.catch_warnings():  # a file its writer could not finish has no footer: read it whole
            warnings.filterwarnings("ignore", message="RRD file has no footer")
            s = read_rrd(path)
    except Exception as err:  # the reader's own error says what is wrong with the file
        raise UserError(f"{named}: cannot be read as a Rerun recording ({err})") from None
    return {"entity_paths": list(s.entity_paths), "timelines": list(s.timelines), "frames": s.frames,
            "rows": dict(s.rows), "truncated_bytes": 0}


def inspect_target(target: Path) -> dict:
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
        telemetry = telemetry_info(target)
        if telemetry is not None:
            info["telemetry"] = telemetry
    else:
        rrd = target
    if rrd.exists():
        info["recording"] = recording_info(rrd)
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
        for key in ("frames", "sim_time_s", "wall_time_s", "seed", "planet", "end_reason", "error"):
            if key in s:
                print(f"  {key}: {s[key]}")
    if "telemetry" in info:
        t = info["telemetry"]
        cut = "" if t["complete"] else " (cut short: every complete batch; flightsim recover compacts it)"
        print(f"  telemetry: {t['rows']} rows, {len(t['columns'])} columns in {t['file']}{cut}")
        if "note" in t:
            print(f"    {t['note']}")
    if "recording" in info:
        r = info["recording"]
        print(f"  recording: {r['frames']} frames; timelines {', '.join(r['timelines'])}")
        if r["truncated_bytes"]:
            print(f"    cut short: {r['truncated_bytes']} bytes of a last incomplete message left out "
                  f"(flightsim recover cuts them)")
        for path in r["entity_paths"]:
            print(f"    {path:32s} {r['rows'][path]} rows")
    return 0
