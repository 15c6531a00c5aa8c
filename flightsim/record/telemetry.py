"""Telemetry: one row per radar frame, written as frames arrive and compacted to Parquet at the end.

Rows go to an Arrow IPC stream (``telemetry.arrows``) one record batch per frame and are flushed at once,
so a run that is killed keeps every frame it finished; :meth:`TelemetryWriter.close` (or
:func:`compact`, for a stream a killed run left behind) rewrites the stream as ``telemetry.parquet`` and
removes it. Each column carries its unit in the Arrow field metadata (key ``unit``; an integer code
column such as ``radar_mode`` also the names of its values, key ``labels``), and an invalid estimate is
NaN, never 0.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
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


def _f(name: str, unit: str, description: str = "") -> Column:
    return Column(name, pa.float64(), unit, description)


#: The telemetry contract: the columns every run writes, in order (issue "scenario runner").
TELEMETRY_COLUMNS: tuple[Column, ...] = (
    Column("frame", pa.int64(), "1", "radar frame index"),
    _f("sim_time_s", "s", "simulation time of the frame"),
    _f("east_m", "m", "antenna position, scene frame (ENU)"),
    _f("north_m", "m"),
    _f("up_m", "m"),
    _f("roll_rad", "rad", "attitude, true"),
    _f("pitch_rad", "rad"),
    _f("yaw_rad", "rad"),
    _f("agl_true_m", "m", "vertical distance from the antenna to the first surface below"),
    _f("nearest_in_beam_m", "m", "shortest range to a surface inside the beam: the -3 dB two-way cone, or the "
       "cone processing.nearest_in_beam_level_db states (summary: nearest_in_beam_half_angle_deg)"),
    _f("agl_single_m", "m", "single-antenna altimeter, raw (NaN when invalid)"),
    Column("agl_single_valid", pa.bool_(), "1", "single-antenna estimate valid"),
    _f("agl_slant_corrected_m", "m", "single antenna with the slant correction from the attitude estimate"),
    _f("agl_array_m", "m", "array altimeter along true nadir (NaN when invalid)"),
    Column("agl_array_valid", pa.bool_(), "1", "array estimate valid"),
    _f("vz_true_mps", "m/s", "vertical speed, up positive"),
    _f("vz_single_mps", "m/s"),
    _f("vz_array_mps", "m/s"),
    _f("snr_db", "dB", "per-sample IF SNR of the strongest return"),
    Column("n_paths", pa.int64(), "1", "paths of the frame, all elements"),
    Column("n_nlos_paths", pa.int64(), "1", "paths that are not the LOS"),
    Column("n_obstacles", pa.int64(), "1", "obstacles the array reports"),
    _f("clearance_m", "m", "minimum distance from the airframe to the scene"),
)


def _metadata(c: Column) -> dict[str, str]:
    meta = {"unit": c.unit, "description": c.description}
    if c.labels:
        meta["labels"] = json.dumps(list(c.labels))
    return meta


def schema_for(columns: Sequence[Column]) -> pa.Schema:
    return pa.schema([pa.field(c.name, c.type, nullable=True, metadata=_metadata(c)) for c in columns])


class TelemetryWriter:
    """Append telemetry rows to ``out_dir/telemetry.arrows``; ``close()`` compacts to Parquet.

    Parameters
    ----------
    out_dir : Path
        The run directory.
    columns : sequence of Column
        The schema; default :data:`TELEMETRY_COLUMNS`. Extra columns a scenario adds go after these.
    """

    def __init__(self, out_dir: Path, columns: Sequence[Column] = TELEMETRY_COLUMNS):
        self.out_dir = Path(out_dir)
        self.columns = tuple(columns)
        self.schema = schema_for(self.columns)
        self._names = [c.name for c in self.columns]
        self._float = {c.name for c in self.columns if pa.types.is_floating(c.type)}
        self._sink = pa.OSFile(str(self.out_dir / STREAM_NAME), "wb")
        self._writer = ipc.new_stream(self._sink, self.schema)
        self.rows = 0
        self._closed = False

    def write(self, row: Mapping[str, object]) -> None:
        """Write one frame's row. Missing float columns are NaN; unknown keys are an error."""
        unknown = set(row) - set(self._names)
        if unknown:
            raise KeyError(f"telemetry: unknown columns {sorted(unknown)}")
        arrays = []
        for c in self.columns:
            v = row.get(c.name)
            if v is None and c.name in self._float:
                v = math.nan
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
