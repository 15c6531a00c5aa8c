"""Telemetry: one row per radar frame, written as frames arrive and compacted to Parquet at the end.

Rows go to an Arrow IPC stream (``telemetry.arrows``) one record batch per frame and are flushed at once,
so a run that is killed keeps every frame it finished; :meth:`TelemetryWriter.close` (or
:func:`compact`, for a stream a killed run left behind) rewrites the stream as ``telemetry.parquet`` and
removes it. Each column carries its unit in the Arrow field metadata (key ``unit``; an integer code
column such as ``radar_mode`` also the names of its values, key ``labels``), and an invalid estimate is
null, never 0 and never NaN (a float that is not finite is written as null, also inside a list column), so
SQL aggregates such as ``avg`` leave it out; the raw estimates carry their ``*_valid`` flags beside them.
Read back with ``to_numpy`` a null float is NaN again.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa
import pyarrow.ipc as ipc
import pyarrow.parquet as pq

STREAM_NAME = "telemetry.arrows"
PARQUET_NAME = "telemetry.parquet"


@dataclass(frozen=True)
class Column:
    """A telemetry column. ``labels`` names the values of an integer code column (value i is
    ``labels[i]``); it goes to the field metadata as a JSON list under ``labels``."""

    name: str
    type: pa.DataType
    unit: str
    description: str = ""
    labels: tuple[str, ...] = ()


#: The telemetry contract's column order: the columns every run writes first, in this order, then those of
#: the options a scenario turns on; a column not named here (a new estimator's) goes after them, in the
#: order the run declares it. The columns themselves (unit, description) are declared by whoever writes
#: them: the frame pipeline and the registered estimators (flightsim.pipeline, flightsim.estimators).
COLUMN_ORDER: tuple[str, ...] = (
    "frame", "sim_time_s", "east_m", "north_m", "up_m", "roll_rad", "pitch_rad", "yaw_rad", "agl_true_m",
    "nearest_in_beam_m", "agl_single_m", "agl_single_valid", "agl_slant_corrected_m", "agl_array_m",
    "agl_array_valid", "vz_true_mps", "vz_single_mps", "vz_array_mps", "snr_db", "n_paths", "n_nlos_paths",
    "n_obstacles", "clearance_m",
    "vz_single_valid", "vz_array_valid", "agl_single_track_m", "vz_single_track_mps", "single_track_valid",
    "agl_array_track_m", "vz_array_track_mps", "array_track_valid",
    "obstacle_range_m", "obstacle_azimuth_deg", "obstacle_elevation_deg", "obstacle_height_m", "obstacle_valid",
    # written when the scenario asks for them
    "ground_slope_deg", "ground_slope_true_deg", "snr_eq10_db", "radar_mode", "vz_single_triangles_mps",
)


def telemetry_columns(columns: Iterable[Column]) -> tuple[Column, ...]:
    """``columns`` in the file's order (:data:`COLUMN_ORDER`, then the others as given); a name given twice is
    an error."""
    columns = tuple(columns)
    names = [c.name for c in columns]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"telemetry: columns {twice} are declared twice")
    rank = {n: i for i, n in enumerate(COLUMN_ORDER)}
    return tuple(sorted(columns, key=lambda c: (rank.get(c.name, len(rank)), names.index(c.name))))


def _metadata(c: Column) -> dict[str, str]:
    meta = {"unit": c.unit, "description": c.description}
    if c.labels:
        meta["labels"] = json.dumps(list(c.labels))
    return meta


def schema_for(columns: Sequence[Column]) -> pa.Schema:
    return pa.schema([pa.field(c.name, c.type, nullable=True, metadata=_metadata(c)) for c in columns])


def _finite_or_null(v):
    """A float cell's value: None (null) unless it is a finite number."""
    return None if v is None or not math.isfinite(v) else v


class TelemetryWriter:
    """Append telemetry rows to ``out_dir/telemetry.arrows``; ``close()`` compacts to Parquet.

    Parameters
    ----------
    out_dir : Path
        The run directory.
    columns : sequence of Column
        The schema, in file order (:func:`telemetry_columns`).
    """

    def __init__(self, out_dir: Path, columns: Sequence[Column]):
        self.out_dir = Path(out_dir)
        self.columns = tuple(columns)
        self.schema = schema_for(self.columns)
        self._names = [c.name for c in self.columns]
        self._float = {c.name for c in self.columns if pa.types.is_floating(c.type)}
        self._float_list = {c.name for c in self.columns
                            if pa.types.is_list(c.type) and pa.types.is_floating(c.type.value_type)}
        self._sink = pa.OSFile(str(self.out_dir / STREAM_NAME), "wb")
        self._writer = ipc.new_stream(self._sink, self.schema)
        self.rows = 0
        self._closed = False

    def write(self, row: Mapping[str, object]) -> None:
        """Write one frame's row. Missing float columns and floats that are not finite are null; unknown keys are
        an error."""
        unknown = set(row) - set(self._names)
        if unknown:
            raise KeyError(f"telemetry: unknown columns {sorted(unknown)}")
        arrays = []
        for c in self.columns:
            v = row.get(c.name)
            if c.name in self._float:
                v = _finite_or_null(v)
            elif c.name in self._float_list and v is not None:
                v = [_finite_or_null(x) for x in v]
            arrays.append(pa.array([v], type=c.type))
        self._writer.write_batch(pa.RecordBatch.from_arrays(arrays, schema=self.schema))
        self._sink.flush()
        self.rows += 1

    def close(self) -> pa.Table:
        """Finish the stream and compact it to ``telemetry.parquet``; returns the table."""
        if self._closed:
            return pq.read_table(self.out_dir / PARQUET_NAME)
        self._writer.close()
        self._sink.close()
        self._closed = True
        return compact(self.out_dir)

    def __enter__(self) -> TelemetryWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def compact(out_dir: Path) -> pa.Table:
    """Rewrite ``out_dir/telemetry.arrows`` as ``telemetry.parquet`` (keeping every complete batch of a
    stream that a killed run left unfinished) and remove the stream."""
    out_dir = Path(out_dir)
    stream = out_dir / STREAM_NAME
    batches = []
    with pa.OSFile(str(stream), "rb") as src:
        reader = ipc.open_stream(src)
        schema = reader.schema
        while True:
            try:
                batches.append(reader.read_next_batch())
            except StopIteration:
                break
            except (pa.ArrowInvalid, OSError):  # a batch cut short by a kill
                break
    table = pa.Table.from_batches(batches, schema=schema)
    pq.write_table(table, out_dir / PARQUET_NAME)
    stream.unlink()
    return table


def read_telemetry(path: Path) -> pa.Table:
    """Read a run's telemetry: ``telemetry.parquet``, or the stream of a run that did not close."""
    path = Path(path)
    if path.is_dir():
        if (path / PARQUET_NAME).exists():
            return pq.read_table(path / PARQUET_NAME)
        path = path / STREAM_NAME
    if path.suffix == ".parquet":
        return pq.read_table(path)
    with pa.OSFile(str(path), "rb") as src:
        return ipc.open_stream(src).read_all()


def units(table: pa.Table) -> dict[str, str]:
    """Column name -> unit, from the field metadata."""
    return {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in table.schema}


def labels(table: pa.Table, column: str) -> list[str]:
    """The names of an integer code column's values (``labels[i]`` for value i), from the field metadata;
    empty when the column has none."""
    raw = (table.schema.field(column).metadata or {}).get(b"labels")
    return json.loads(raw) if raw else []
