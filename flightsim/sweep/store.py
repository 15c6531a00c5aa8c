"""A sweep's output directory: the parts, ``results.parquet``, and resuming.

Output (DIR)
------------
- ``parts/run_XXXXXX.parquet``: one row per finished run, written as it completes (atomically), so a
  killed sweep keeps them; a rerun skips the runs that have a part.
- ``results.parquet``: all parts sorted by ``run_id``: ``run_id, point_id, repeat, seed``, the parameter
  columns (named by field path), ``status`` ("ok" or "error"), ``error`` (one line, null when ok),
  ``wall_time_s`` and ``cpu_time_s`` (of the run's process: their ratio shows CPU contention), then the
  metrics (a metric named like one of these columns gets the prefix ``metric.``).
- ``sweep.resolved.toml`` (the sweep after ``--set``) and ``sweep.json`` (spec hash and the run list).
  A DIR holding another sweep's parts (another spec hash) is refused unless ``overwrite``. A run that
  raises is a row with status "error" and does not stop the sweep; a rerun keeps it unless
  ``retry_errors``.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from flightsim.config import dump_toml
from flightsim.errors import UserError
from flightsim.sweep.plan import Run

RESULTS_NAME = "results.parquet"
PARTS_DIR = "parts"
RUNS_DIR = "runs"
RESOLVED_NAME = "sweep.resolved.toml"
RUN_LIST_NAME = "sweep.json"
SCHEMA_VERSION = 1
#: Columns every row has, in this order (the parameter columns follow ``seed``).
LEADING_COLUMNS = ("run_id", "point_id", "repeat", "seed")
STATUS_COLUMNS = ("status", "error", "wall_time_s", "cpu_time_s")
RESERVED_COLUMNS = LEADING_COLUMNS + STATUS_COLUMNS


_FIXED_TYPES = {"run_id": pa.int64(), "point_id": pa.int64(), "repeat": pa.int64(), "seed": pa.int64(),
                "status": pa.string(), "error": pa.string(), "wall_time_s": pa.float64(),
                "cpu_time_s": pa.float64()}


def part_path(out_dir: Path, run_id: int) -> Path:
    return Path(out_dir) / PARTS_DIR / f"run_{run_id:06d}.parquet"


def write_part(out_dir: Path, row: dict[str, Any]) -> Path:
    """Write one run's row as ``parts/run_XXXXXX.parquet``, atomically (a temporary file, then rename)."""
    arrays = [pa.array([v], type=_FIXED_TYPES.get(k)) for k, v in row.items()]
    table = pa.Table.from_arrays(arrays, names=list(row))
    path = part_path(out_dir, row["run_id"])
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)
    return path


def _part_ids(out_dir: Path) -> set[int]:
    parts = Path(out_dir) / PARTS_DIR
    if not parts.is_dir():
        return set()
    ids = set()
    for p in parts.glob("run_*.parquet"):
        stem = p.stem[4:]
        if stem.isdigit():
            ids.add(int(stem))
    return ids


def _errored(out_dir: Path, run_ids: set[int]) -> set[int]:
    bad = set()
    for run_id in run_ids:
        status = pq.read_table(part_path(out_dir, run_id), columns=["status"]).column(0)[0].as_py()
        if status != "ok":
            bad.add(run_id)
    return bad


def assemble_results(out_dir: Path, runs: list[Run], parameter_fields: list[str]) -> pa.Table | None:
    """All parts of ``runs`` in ``run_id`` order as one table, written to ``results.parquet``.

    Columns: ``run_id, point_id, repeat, seed``, the parameters, ``status, error, wall_time_s,
    cpu_time_s``, then
    the metrics in the order they first appear. Types are unified across parts (an int metric that is a
    float in another part becomes float; a metric missing from a part, e.g. an errored run, is null).
    """
    out_dir = Path(out_dir)
    have = _part_ids(out_dir)
    tables = [pq.read_table(part_path(out_dir, r.run_id)) for r in runs if r.run_id in have]
    if not tables:
        return None
    table = pa.concat_tables(tables, promote_options="permissive").sort_by("run_id")
    lead = [*LEADING_COLUMNS, *parameter_fields, *STATUS_COLUMNS]
    names = [n for n in lead if n in table.column_names]
    names += [n for n in table.column_names if n not in names]
    table = table.select(names)
    tmp = out_dir / f".{RESULTS_NAME}.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, out_dir / RESULTS_NAME)
    return table


def _prepare_out_dir(out_dir: Path, sweep: Any, runs: list[Run], overwrite: bool) -> None:
    """Make ``out_dir`` ready for the runs of ``sweep`` (a flightsim.sweep.spec.Sweep): new, or resumed."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise UserError(f"--out {out_dir}: is a file, not a directory")
    info = out_dir / RUN_LIST_NAME
    has_parts = bool(_part_ids(out_dir)) or (out_dir / RESULTS_NAME).exists()
    old_hash, old_name = None, None
    if info.exists():
        try:
            old = json.loads(info.read_text())
            old_hash, old_name = old.get("spec_hash"), old.get("name")
        except (json.JSONDecodeError, AttributeError):
            old_hash = "unreadable"
    if overwrite:
        for name in (PARTS_DIR, RUNS_DIR):
            shutil.rmtree(out_dir / name, ignore_errors=True)
        (out_dir / RESULTS_NAME).unlink(missing_ok=True)
    elif has_parts and old_hash != sweep.spec_hash:
        what = f"sweep {old_name!r} (spec {old_hash})" if old_hash else "a sweep without sweep.json"
        raise UserError(
            f"--out {out_dir}: holds the results of another {what}, not of {sweep.name!r} "
            f"(spec {sweep.spec_hash}); use --overwrite to replace them, or another --out"
        )
    out_dir.mkdir(parents=True, exist_ok=True)
    from flightsim import __version__

    (out_dir / RESOLVED_NAME).write_text(
        f"# {sweep.name}: resolved from {Path(sweep.source).name} (spec {sweep.spec_hash})\n"
        + dump_toml(sweep.resolved(relative_to=out_dir)))
    payload = {
        "schema_version": SCHEMA_VERSION,
        "name": sweep.name,
        "task": sweep.task,
        "spec_hash": sweep.spec_hash,
        "flightsim_version": __version__,
        "parameters": [p.field for p in sweep.spec.parameter],
        "n_runs": len(runs),
        "runs": [r.to_dict() for r in runs],
    }
    tmp = out_dir / f".{RUN_LIST_NAME}.tmp"
    tmp.write_text(json.dumps(payload, indent=1, default=repr))
    os.replace(tmp, info)
