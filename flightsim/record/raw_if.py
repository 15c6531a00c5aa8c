"""Raw data products of a run: each frame's IF samples (``if.zarr``) and paths (``paths.parquet``), written
with ``flightsim run --save-if`` and read back by ``flightsim reprocess`` and ``flightsim export``.

``if.zarr`` is a Zarr v3 group, one chunk per frame along ``frame`` (readable with ``xarray.open_zarr``):

- ``if`` (frame, element, ramp, sample): the ADC samples of the single antenna (element 0) and the array
  elements (1..M) over the frame's ramps, as the receiver gave them (real or complex). A radar with
  ``[[radar.modes]]`` changes its samples a ramp from frame to frame (and may sample I/Q in one mode, real in
  another): the sample axis is then that of the mode with the most, a frame's first ``n_samples`` are its own
  and the rest zeros, and the array is complex when any mode samples I/Q (a real mode's are its real part);
- the frame's own telemetry columns (flightsim.pipeline.FRAME_OUTPUTS: ``frame``, ``sim_time_s``, the
  antenna's position, the true attitude, the truths, ``clearance_m``), one value a frame, with
  ``n_samples`` and, with radar modes, ``radar_mode``;
- what the estimators read besides: ``position_enu_m`` and ``velocity_enu_m_s`` (frame, axis) of the aircraft,
  ``attitude_estimate_rad`` (frame, axis: navigation's roll, pitch, yaw) and ``delta_v_up_m_s`` (frame);
- ``state`` (frame, field): all of those per frame as float64 in one row (the names in the attribute
  ``state_fields``), appended with each frame's IF in the same chunking, so a run killed mid-flight leaves
  every frame it finished reprocessable;
- attributes: ``n_elements``, ``dtype``, ``state_fields``, ``mode_dtypes`` (each radar mode's sample type), and
  ``events`` (each frame's list of [level, text]).

The IF and the state are appended frame by frame; the named per-frame arrays and the events are written when
the run closes (whatever ends it; a killed process leaves the IF, ``state`` and the paths stream without them,
and :class:`RawRun` reads those).

``paths.parquet`` has one row a path, one row group a frame: ``frame``, ``element``, ``delay_s``, ``delay_rate``
(s/s), ``amplitude`` (magnitude, sqrt(W)), ``phase_rad``, ``kind`` ("los" or "nlos", docs/conventions.md),
``object`` (scene mesh index, -1 for none), and the rest of the path exactly (``amplitude_re``/``_im``,
``direction_x/y/z`` body frame, ``bounces``, ``target_class``, ``point_e/n/u``, ``is_los``), so the frame's
path set is rebuilt bit for bit (:func:`read_paths`). During the run the rows go to an Arrow IPC stream
(``paths.arrows``, a batch a frame, flushed), rewritten as ``paths.parquet`` when the run closes; a killed
run's stream is read up to its last complete batch.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.ipc as ipc
import pyarrow.parquet as pq

from flightsim.errors import UserError
from flightsim.record.telemetry import stream_batches

IF_NAME = "if.zarr"
PATHS_NAME = "paths.parquet"
PATHS_STREAM = "paths.arrows"

#: per-frame vectors the estimators read besides the frame's telemetry columns
VECTORS = ("position_enu_m", "velocity_enu_m_s", "attitude_estimate_rad")
#: per-frame values saved beside them (``radar_mode`` only with radar modes)
EXTRAS = ("delta_v_up_m_s", "n_samples")
#: saved columns holding integers
INTEGERS = ("frame", "n_samples", "radar_mode")

PATHS_SCHEMA = pa.schema([
    ("frame", pa.int64()), ("element", pa.int64()), ("delay_s", pa.float64()), ("delay_rate", pa.float64()),
    ("amplitude", pa.float64()), ("phase_rad", pa.float64()), ("kind", pa.string()), ("object", pa.int64()),
    ("amplitude_re", pa.float64()), ("amplitude_im", pa.float64()), ("direction_x", pa.float64()),
    ("direction_y", pa.float64()), ("direction_z", pa.float64()), ("bounces", pa.int64()),
    ("target_class", pa.int64()), ("point_e", pa.float64()), ("point_n", pa.float64()), ("point_u", pa.float64()),
    ("is_los", pa.bool_()),
])


def paths_table(k: int, paths) -> pa.Table:
    """One frame's paths as rows of :data:`PATHS_SCHEMA`."""
    a = np.asarray(paths.amplitude, np.complex128)
    n = a.shape[0]
    d, pt = np.asarray(paths.direction, float).reshape(n, 3), np.asarray(paths.point, float).reshape(n, 3)
    los = np.asarray(paths.is_los, bool)
    cols = {"frame": np.full(n, k, np.int64), "element": paths.element, "delay_s": paths.delay_s,
            "delay_rate": paths.delay_rate, "amplitude": np.abs(a), "phase_rad": np.angle(a),
            "kind": np.where(los, "los", "nlos"), "object": paths.object_id, "amplitude_re": a.real,
            "amplitude_im": a.imag, "direction_x": d[:, 0], "direction_y": d[:, 1], "direction_z": d[:, 2],
            "bounces": paths.bounces, "target_class": paths.target_class, "point_e": pt[:, 0], "point_n": pt[:, 1],
            "point_u": pt[:, 2], "is_los": los}
    return pa.Table.from_pydict({f.name: pa.array(np.asarray(cols[f.name]), f.type) for f in PATHS_SCHEMA},
                                schema=PATHS_SCHEMA)


def state_fields(frame_columns: tuple[str, ...], moded: bool) -> list[str]:
    """The names of the ``state`` array's fields: the frame columns, each vector's three axes, the extras."""
    return [*frame_columns, *(f"{v}.{i}" for v in VECTORS for i in range(3)), *EXTRAS,
            *(("radar_mode",) if moded else ())]


class RawWriter:
    """Append each frame's IF samples, state and paths to ``out_dir/if.zarr`` and ``out_dir/paths.arrows``
    (``paths.parquet`` when it closes).

    ``mode_samples`` and ``mode_dtypes`` (one per radar mode, with ``[[radar.modes]]``): each mode's samples a
    ramp and sample type; the IF's sample axis is the largest, its type complex when any mode's is. Without them
    the first frame's shape and type are the run's."""

    def __init__(self, out_dir: Path, frame_columns: tuple[str, ...], mode_samples: tuple[int, ...] = (),
                 mode_dtypes: tuple[str, ...] = ()):
        import zarr

        self.out_dir = Path(out_dir)
        self.frame_columns = frame_columns
        self.moded = bool(mode_samples)
        self.samples = max(mode_samples) if self.moded else None
        self.dtype = np.result_type(*mode_dtypes) if self.moded else None
        self.fields = state_fields(frame_columns, self.moded)
        self.group = zarr.open_group(str(self.out_dir / IF_NAME), mode="w", zarr_format=3)
        self.group.attrs.update({"state_fields": self.fields, "mode_dtypes": list(mode_dtypes)})
        self.arrays: dict = {}
        self.events: list = []
        self._small: dict[str, list] = {}
        self.n_elements: int | None = None
        self._paths_path = self.out_dir / PATHS_STREAM
        self._paths_sink = pa.OSFile(str(self._paths_path), "wb")
        self._paths = ipc.new_stream(self._paths_sink, PATHS_SCHEMA)

    def _array(self, name: str, value: np.ndarray, dims: tuple[str, ...]):
        arr = self.arrays.get(name)
        if arr is None:
            arr = self.arrays[name] = self.group.create_array(
                name, shape=(0, *value.shape), chunks=(1, *value.shape), dtype=value.dtype,
                dimension_names=("frame", *dims), fill_value=np.nan if name == "state" else 0)
        elif arr.shape[1:] != value.shape:
            raise UserError(f"{IF_NAME}: {name}: frame of shape {value.shape}, the run's first had {arr.shape[1:]}")
        return arr

    def write(self, frame) -> None:
        x = np.asarray(frame.beat)
        n = x.shape[-1]
        if self.moded:  # the largest mode's sample axis, the frame's own first
            padded = np.zeros((*x.shape[:-1], self.samples), self.dtype)
            padded[..., :n] = x
            x = padded
        self.n_elements = int(frame.paths.n_elements)
        if not self.arrays:
            self.group.attrs.update({"n_elements": self.n_elements})
        row, st = frame.estimates, frame.state
        values = {name: row[name] for name in self.frame_columns}
        vectors = {"position_enu_m": st.position_enu_m, "velocity_enu_m_s": st.velocity_enu_m_s,
                   "attitude_estimate_rad": frame.attitude_estimate_rad}
        values.update({name: np.asarray(vectors[name], np.float64) for name in VECTORS})
        values["delta_v_up_m_s"] = frame.extras.get("delta_v_up_m_s", np.nan)
        values["n_samples"] = n
        if self.moded:
            values["radar_mode"] = row["radar_mode"]
        state = np.concatenate([np.atleast_1d(np.asarray(values[name], np.float64))
                                for name in (*self.frame_columns, *VECTORS, *EXTRAS,
                                             *(("radar_mode",) if self.moded else ()))])
        # the paths, the IF, then the state: a frame whose state row is whole has its IF and paths (an append
        # writes the array's new shape before its chunk, so a kill may leave a shape one frame ahead)
        self._paths.write_table(paths_table(frame.index, frame.paths))
        self._paths_sink.flush()
        self._array("if", x, ("element", "ramp", "sample")).append(x[None], axis=0)
        self._array("state", state, ("field",)).append(state[None], axis=0)
        # the named per-frame arrays are kept here and written whole when the run closes (a zarr write costs
        # milliseconds, whatever its size)
        for name, v in values.items():
            self._small.setdefault(name, []).append(v)
        self.events.append([[str(level), str(text)] for level, text in frame.events])

    def close(self) -> None:
        self._paths.close()
        self._paths_sink.close()
        _compact_paths(self.out_dir)
        n = len(self.events)
        for name in (*self.frame_columns, *VECTORS, *EXTRAS, *(("radar_mode",) if self.moded else ())):
            vector = name in VECTORS
            dtype = np.int64 if name in INTEGERS else np.float64
            v = np.asarray(self._small.get(name, []), dtype).reshape((n, 3) if vector else (n,))
            self.group.create_array(name, shape=v.shape, chunks=(max(n, 1), *v.shape[1:]), dtype=dtype,
                                    dimension_names=("frame", "axis") if vector else ("frame",))[...] = v
        self.group.attrs.update({"n_elements": self.n_elements, "events": self.events,
                                 "dtype": str(self.arrays["if"].dtype) if "if" in self.arrays else None})


def _compact_paths(run_dir: Path) -> None:
    """Rewrite ``paths.arrows`` as ``paths.parquet``, a row group a frame (under a temporary name, renamed)."""
    stream, part = run_dir / PATHS_STREAM, run_dir / (PATHS_NAME + ".part")
    try:
        with pa.OSFile(str(stream), "rb") as src, pq.ParquetWriter(
                str(part), PATHS_SCHEMA, compression="zstd",
                use_dictionary=["kind"]) as out:  # floats do not repeat: a dictionary only costs
            for batch in ipc.open_stream(src):
                out.write_table(pa.Table.from_batches([batch], schema=PATHS_SCHEMA))
        part.replace(run_dir / PATHS_NAME)
    finally:
        part.unlink(missing_ok=True)
    stream.unlink()


class RawRun:
    """A run directory's saved IF and paths, read back frame by frame; of a run killed before it closed, the
    frames whose IF, state and paths it finished."""

    def __init__(self, run_dir: Path):
        import zarr

        self.run_dir = Path(run_dir)
        path = self.run_dir / IF_NAME
        parquet, stream = self.run_dir / PATHS_NAME, self.run_dir / PATHS_STREAM
        if not path.is_dir() or not (parquet.is_file() or stream.is_file()):
            raise UserError(f"{self.run_dir}: no {IF_NAME} and {PATHS_NAME} (run it with --save-if)")
        try:
            self.group = zarr.open_group(str(path), mode="r")
            self.if_array = self.group["if"]
        except Exception as err:  # a damaged or foreign store: what it is, one line
            raise UserError(f"{path}: not a saved IF store ({type(err).__name__}: {err})") from None
        self.attrs = dict(self.group.attrs)
        names = set(self.group.array_keys())
        if "n_elements" in self.attrs and self.attrs["n_elements"] is not None and "delta_v_up_m_s" in names:
            self.closed = True  # the named arrays
            self._cols = {name: np.asarray(self.group[name][:]) for name in names - {"if", "state"}}
            self.n_frames = int(self.if_array.shape[0])
        elif "state" in names and "state_fields" in self.attrs and "n_elements" in self.attrs:
            self.closed = False  # killed: the per-frame state rows
            fields = list(self.attrs["state_fields"])
            self.n_frames = _whole_rows(self.group["state"], fields.index("frame"), int(self.if_array.shape[0]))
            state = np.asarray(self.group["state"][: self.n_frames]).reshape(self.n_frames, len(fields))
            self._cols = _state_columns(state, fields)
        else:
            raise UserError(f"{path}: holds no frame state (the run was killed before it closed); it cannot be "
                            "reprocessed")
        if parquet.is_file():
            self._paths, self._frames = pq.ParquetFile(str(parquet)), None
        else:
            self._paths, self._frames = None, stream_batches(stream)[0]  # a batch a frame, in order
            self.n_frames = min(self.n_frames, len(self._frames))

    @property
    def columns(self) -> set[str]:
        """The saved per-frame columns."""
        return set(self._cols)

    def column(self, name: str) -> np.ndarray:
        return self._cols[name][: self.n_frames]

    @property
    def mode_dtypes(self) -> list[str]:
        return list(self.attrs.get("mode_dtypes") or [])

    def if_samples(self, k: int) -> np.ndarray:
        """Frame ``k``'s IF (element, ramp, sample) as the receiver gave it: its own samples, its mode's type."""
        x = np.asarray(self.if_array[k])
        if "n_samples" in self._cols and int(self._cols["n_samples"][k]) != x.shape[-1]:
            x = np.ascontiguousarray(x[..., : int(self._cols["n_samples"][k])])
        if "radar_mode" in self._cols and self.mode_dtypes:
            dtype = np.dtype(self.mode_dtypes[int(self._cols["radar_mode"][k])])
            if dtype != x.dtype:
                x = np.ascontiguousarray(x.real.astype(dtype))
        return x

    def events(self, k: int) -> list:
        ev = self.attrs.get("events") or []
        return [tuple(e) for e in ev[k]] if k < len(ev) else []

    def paths(self, k: int):
        """Frame ``k``'s path set (radar.paths.PathSet), as the estimators had it."""
        from radar.paths import PathSet

        if self._paths is not None:
            t = self._paths.read_row_group(k)
        else:
            t = pa.Table.from_batches([self._frames[k]], schema=PATHS_SCHEMA)
        c = {name: t.column(name).to_numpy(zero_copy_only=False) for name in t.column_names}
        amp = np.empty(t.num_rows, np.complex128)
        amp.real, amp.imag = c["amplitude_re"], c["amplitude_im"]
        return PathSet(int(self.attrs["n_elements"]), c["element"], c["delay_s"], c["delay_rate"], amp,
                       np.column_stack([c["direction_x"], c["direction_y"], c["direction_z"]]), c["bounces"],
                       c["target_class"], c["object"],
                       np.column_stack([c["point_e"], c["point_n"], c["point_u"]]), c["is_los"].astype(bool))


def _whole_rows(state, frame_field: int, most: int) -> int:
    """The frames of a killed run's ``state`` whose rows were written whole: the last may have its shape on disk
    and not its chunk (read as NaN) or part of its chunk (unreadable)."""
    n = min(int(state.shape[0]), most)
    while n > 0:
        try:
            if np.asarray(state[n - 1])[frame_field] == n - 1:
                break
        except Exception:  # a chunk cut short by the kill
            pass
        n -= 1
    return n


def _state_columns(state: np.ndarray, fields: list[str]) -> dict[str, np.ndarray]:
    """The ``state`` rows (frame, field) as the named columns a closed run saves."""
    index = {name: i for i, name in enumerate(fields)}
    cols: dict[str, np.ndarray] = {}
    for name in VECTORS:
        if f"{name}.0" in index:
            cols[name] = state[:, [index[f"{name}.{i}"] for i in range(3)]]
    for name, i in index.items():
        if "." not in name:
            cols[name] = state[:, i].astype(np.int64) if name in INTEGERS else state[:, i]
    return cols
