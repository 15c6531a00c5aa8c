"""Telemetry: one row per radar frame, written as frames arrive and compacted to Parquet at the end.

Rows go to an Arrow IPC stream (``telemetry.arrows``) one record batch per frame and are flushed at once
(the schema too, as the stream opens), so a run that is killed keeps every frame it finished;
:meth:`TelemetryWriter.close` (or :func:`compact`, for a stream a killed run left behind) rewrites the stream
as ``telemetry.parquet`` and removes it. What the disk or the user does to the files is survived:

- a write that fails (a full disk: ENOSPC) raises an OSError naming the stream; every batch written before
  it stays readable (:func:`read_stream` reads the complete ones of a stream cut anywhere), and ``close``
  then keeps the stream instead of compacting it (``flightsim recover`` compacts it later);
- a run directory removed while the run writes is noticed at the next frame (FileNotFoundError naming it),
  and ``close`` makes the directory again with the stream's bytes, read back through the writer's still
  open file.

Each column carries its unit in the Arrow field metadata (key ``unit``; an integer code
column such as ``radar_mode`` also the names of its values, key ``labels``), and an invalid estimate is
null, never 0 and never NaN (a float that is not finite is written as null, also inside a list column), so
SQL aggregates such as ``avg`` leave it out; the raw estimates carry their ``*_valid`` flags beside them.
Read back with ``to_numpy`` a null float is NaN again.
"""

from __future__ import annotations

import errno
import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa
import pyarrow.ipc as ipc
import pyarrow.parquet as pq

from flightsim.errors import UserError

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
        self.path = self.out_dir / STREAM_NAME
        self._sink = pa.OSFile(str(self.path), "wb")
        try:
            self._writer = ipc.new_stream(self._sink, self.schema)
            # the schema on disk at once (pyarrow writes it with the first batch: an empty one): a process that
            # dies before its first frame leaves a stream of 0 rows, not 0 bytes
            self._writer.write_batch(pa.RecordBatch.from_pylist([], schema=self.schema))
            self._sink.flush()
        except OSError as err:
            self._sink.close()
            raise disk_error(err, self.path) from None
        self.rows = 0
        self._closed = False
        #: the OSError that kept :meth:`close` from compacting the stream (None when it did)
        self.error: OSError | None = None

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
        batch = pa.RecordBatch.from_arrays(arrays, schema=self.schema)
        if self.removed():  # before the row: a frame is in every output or in none
            raise FileNotFoundError(errno.ENOENT, "the run directory was removed during the run; it is made "
                                    "again with the frames finished before", str(self.out_dir))
        try:
            self._writer.write_batch(batch)
            self._sink.flush()
        except OSError as err:
            raise disk_error(err, self.path) from None
        self.rows += 1

    def removed(self) -> bool:
        """Whether the stream's file is gone from the directory (no link left): its directory was removed."""
        return os.fstat(self._sink.fileno()).st_nlink == 0

    def close(self) -> pa.Table:
        """Finish the stream and compact it to ``telemetry.parquet``; returns the table (every row written).

        When the directory was removed, it is made again and the stream written back from the open file
        first. When the disk refuses the stream's end or the Parquet file, the stream is kept as it is
        (every complete batch readable), :attr:`error` holds the OSError, and the table is read back from
        it."""
        if self._closed:
            return read_telemetry(self.out_dir)
        self._closed = True
        try:
            self._writer.close()
            self._sink.flush()
        except OSError as err:  # the end-of-stream marker did not fit: the batches before it are whole
            self.error = disk_error(err, self.path)
        removed = self.removed()
        if removed:
            self._write_back()
        self._sink.close()
        if removed and self.error is not None:
            return pa.Table.from_batches([], schema=self.schema)
        if self.error is None:
            try:
                return compact(self.out_dir)
            except OSError as err:
                self.error = disk_error(err, self.out_dir / PARQUET_NAME)
        return read_stream(self.path).table

    def _write_back(self) -> None:
        """Make the removed directory again and copy the stream's bytes into it from the open file (read
        through /proc/self/fd, Linux: the writer's descriptor is write-only)."""
        try:
            fd = os.open(f"/proc/self/fd/{self._sink.fileno()}", os.O_RDONLY)
        except OSError as err:
            self.error = OSError(errno.ENOENT, f"the run directory was removed and its telemetry cannot be read "
                                 f"back ({err.strerror})", str(self.out_dir))
            return
        self.out_dir.mkdir(parents=True, exist_ok=True)
        with os.fdopen(fd, "rb") as src, open(self.path, "wb") as out:
            while chunk := src.read(1 << 20):
                out.write(chunk)

    def __enter__(self) -> TelemetryWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def disk_error(err: OSError, path: Path) -> OSError:
    """``err`` (pyarrow's, whose errno is in its text) as an OSError with its errno, the system's reason and
    ``path``: ENOSPC reads "No space left on device"."""
    code = err.errno
    if code is None:
        for candidate in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS):
            if f"errno {candidate}]" in str(err).lower():
                code = candidate
                break
    if code is None:
        return OSError(f"{path}: {err}")
    return OSError(code, os.strerror(code), str(path))


@dataclass(frozen=True)
class StreamRead:
    """A telemetry stream read back: the table of its complete batches (None when the file does not even
    hold a schema: 0 bytes, or cut inside it), and whether the stream ended properly (``complete``: False
    for a stream a killed run, or a full disk, left unfinished)."""

    table: pa.Table | None
    complete: bool


def stream_batches(path: Path) -> tuple[list, pa.Schema | None, bool]:
    """Every complete record batch of an Arrow IPC stream (empty ones too), however it was cut short: the
    batches, the schema (None when the file does not even hold one) and whether the stream ended properly."""
    batches = []
    with pa.OSFile(str(path), "rb") as src:
        try:
            reader = ipc.open_stream(src)
        except (pa.ArrowInvalid, OSError):  # nothing, or a schema cut short
            return batches, None, False
        while True:
            try:
                batches.append(reader.read_next_batch())
            except StopIteration:
                return batches, reader.schema, True
            except (pa.ArrowInvalid, OSError):  # a batch cut short by a kill or a full disk
                return batches, reader.schema, False


def read_stream(path: Path) -> StreamRead:
    """Every complete batch of an Arrow IPC stream, however it was cut short."""
    batches, schema, complete = stream_batches(path)
    if schema is None:
        return StreamRead(None, False)
    return StreamRead(pa.Table.from_batches(batches, schema=schema), complete)


def compact(out_dir: Path) -> pa.Table:
    """Rewrite ``out_dir/telemetry.arrows`` as ``telemetry.parquet`` (keeping every complete batch of a
    stream that a killed run left unfinished) and remove the stream. The Parquet file is written under a
    temporary name and renamed, so a failure (a full disk) leaves the stream and no partial Parquet file.
    A stream without even a schema is a :class:`flightsim.errors.UserError`."""
    out_dir = Path(out_dir)
    stream = out_dir / STREAM_NAME
    table = read_stream(stream).table
    if table is None:
        raise UserError(f"{stream}: holds no schema (the run ended before it wrote one)")
    part = out_dir / (PARQUET_NAME + ".part")
    try:
        pq.write_table(table, part)
        part.replace(out_dir / PARQUET_NAME)
    finally:
        part.unlink(missing_ok=True)
    stream.unlink()
    return table


def read_telemetry(path: Path) -> pa.Table:
    """Read a run's telemetry: ``telemetry.parquet``, or every complete batch of the stream of a run that did
    not close (a stream without even a schema is a :class:`flightsim.errors.UserError`)."""
    path = Path(path)
    if path.is_dir():
        if (path / PARQUET_NAME).exists():
            return pq.read_table(path / PARQUET_NAME)
        path = path / STREAM_NAME
    if path.suffix == ".parquet":
        return pq.read_table(path)
    table = read_stream(path).table
    if table is None:
        raise UserError(f"{path}: holds no schema (the run ended before it wrote one)")
    return table


def units(table: pa.Table) -> dict[str, str]:
    """Column name -> unit, from the field metadata."""
    return {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in table.schema}


def labels(table: pa.Table, column: str) -> list[str]:
    """The names of an integer code column's values (``labels[i]`` for value i), from the field metadata;
    empty when the column has none."""
    raw = (table.schema.field(column).metadata or {}).get(b"labels")
    return json.loads(raw) if raw else []
