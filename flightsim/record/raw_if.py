"""Raw data products of a run: each frame's IF samples (``if.zarr``) and paths (``paths.parquet``), written
with ``flightsim run --save-if`` and read back by ``flightsim reprocess`` and ``flightsim export``.

``if.zarr`` is a Zarr v3 group, one chunk per frame along ``frame`` (readable with ``xarray.open_zarr``):

- ``if`` (frame, element, ramp, sample): the ADC samples of the single antenna (element 0) and the array
  elements (1..M) over the frame's ramps, as the receiver gave them (real or complex);
- the frame's own telemetry columns (flightsim.pipeline.FRAME_OUTPUTS: ``frame``, ``sim_time_s``, the
  antenna's position, the true attitude, the truths, ``clearance_m``), one value a frame;
- what the estimators read besides: ``position_enu_m`` and ``velocity_enu_m_s`` (frame, axis) of the aircraft,
  ``attitude_estimate_rad`` (frame, axis: navigation's roll, pitch, yaw) and ``delta_v_up_m_s`` (frame);
- attributes: ``n_elements``, ``dtype``, and ``events`` (each frame's list of [level, text]).

The IF is appended frame by frame; the small per-frame arrays and the attributes are written when the run
closes (whatever ends it; a killed process leaves the IF and the paths without them).

``paths.parquet`` has one row a path, one row group a frame: ``frame``, ``element``, ``delay_s``, ``delay_rate``
(s/s), ``amplitude`` (magnitude, sqrt(W)), ``phase_rad``, ``kind`` ("los" or "nlos", docs/conventions.md),
``object`` (scene mesh index, -1 for none), and the rest of the path exactly (``amplitude_re``/``_im``,
``direction_x/y/z`` body frame, ``bounces``, ``target_class``, ``point_e/n/u``, ``is_los``), so the frame's
path set is rebuilt bit for bit (:func:`read_paths`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from flightsim.errors import UserError

IF_NAME = "if.zarr"
PATHS_NAME = "paths.parquet"

#: per-frame vectors the estimators read besides the frame's telemetry columns
VECTORS = ("position_enu_m", "velocity_enu_m_s", "attitude_estimate_rad")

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


class RawWriter:
    """Append each frame's IF samples, state and paths to ``out_dir/if.zarr`` and ``out_dir/paths.parquet``."""

    def __init__(self, out_dir: Path, frame_columns: tuple[str, ...]):
        import zarr

        self.out_dir = Path(out_dir)
        self.frame_columns = frame_columns
        self.group = zarr.open_group(str(self.out_dir / IF_NAME), mode="w", zarr_format=3)
        self.arrays: dict = {}
        self.events: list = []
        self._small: dict[str, list] = {}
        self.n_elements: int | None = None
        self._paths = pq.ParquetWriter(str(self.out_dir / PATHS_NAME), PATHS_SCHEMA, compression="zstd",
                                        use_dictionary=["kind"])  # floats do not repeat: a dictionary only costs

    def _array(self, name: str, value: np.ndarray, dims: tuple[str, ...]):
        arr = self.arrays.get(name)
        if arr is None:
            arr = self.arrays[name] = self.group.create_array(
                name, shape=(0, *value.shape), chunks=(1, *value.shape), dtype=value.dtype,
                dimension_names=("frame", *dims))
        elif arr.shape[1:] != value.shape:
            raise UserError(f"{IF_NAME}: {name}: frame of shape {value.shape}, the run's first had {arr.shape[1:]}")
        return arr

    def write(self, frame) -> None:
        x = np.asarray(frame.beat)
        self._array("if", x, ("element", "ramp", "sample")).append(x[None], axis=0)
        # the small per-frame values are kept here and written as whole arrays when the run closes (a zarr write
        # costs milliseconds, whatever its size)
        row, st = frame.estimates, frame.state
        for name in self.frame_columns:
            self._small.setdefault(name, []).append(row[name])
        vectors = {"position_enu_m": st.position_enu_m, "velocity_enu_m_s": st.velocity_enu_m_s,
                   "attitude_estimate_rad": frame.attitude_estimate_rad}
        for name in VECTORS:
            self._small.setdefault(name, []).append(np.asarray(vectors[name], np.float64))
        self._small.setdefault("delta_v_up_m_s", []).append(frame.extras.get("delta_v_up_m_s", np.nan))
        self.events.append([[str(level), str(text)] for level, text in frame.events])
        self.n_elements = int(frame.paths.n_elements)
        self._paths.write_table(paths_table(frame.index, frame.paths))

    def close(self) -> None:
        self._paths.close()
        n = len(self.events)
        for name in (*self.frame_columns, *VECTORS, "delta_v_up_m_s"):
            vector = name in VECTORS
            dtype = np.int64 if name == "frame" else np.float64
            v = np.asarray(self._small.get(name, []), dtype).reshape((n, 3) if vector else (n,))
            self.group.create_array(name, shape=v.shape, chunks=(max(n, 1), *v.shape[1:]), dtype=dtype,
                                    dimension_names=("frame", "axis") if vector else ("frame",))[...] = v
        self.group.attrs.update({"n_elements": self.n_elements, "events": self.events,
                                 "dtype": str(self.arrays["if"].dtype) if "if" in self.arrays else None})


class RawRun:
    """A run directory's saved IF and paths, read back frame by frame."""

    def __init__(self, run_dir: Path):
        import zarr

        self.run_dir = Path(run_dir)
        path = self.run_dir / IF_NAME
        if not path.is_dir() or not (self.run_dir / PATHS_NAME).is_file():
            raise UserError(f"{self.run_dir}: no {IF_NAME} and {PATHS_NAME} (run it with --save-if)")
        try:
            self.group = zarr.open_group(str(path), mode="r")
            self.if_array = self.group["if"]
        except Exception as err:  # a damaged or foreign store: what it is, one line
            raise UserError(f"{path}: not a saved IF store ({type(err).__name__}: {err})") from None
        self.n_frames = int(self.if_array.shape[0])
        self.attrs = dict(self.group.attrs)
        if "n_elements" not in self.attrs or "delta_v_up_m_s" not in self.group:
            raise UserError(f"{path}: holds no frame state (the run was killed before it closed); it cannot be "
                            "reprocessed")
        self._paths = pq.ParquetFile(str(self.run_dir / PATHS_NAME))

    def column(self, name: str) -> np.ndarray:
        return np.asarray(self.group[name][:])

    def if_samples(self, k: int) -> np.ndarray:
        return np.asarray(self.if_array[k])

    def events(self, k: int) -> list:
        ev = self.attrs.get("events") or []
        return [tuple(e) for e in ev[k]] if k < len(ev) else []

    def paths(self, k: int):
        """Frame ``k``'s path set (radar.paths.PathSet), as the estimators had it."""
        from radar.paths import PathSet

        t = self._paths.read_row_group(k)
        c = {name: t.column(name).to_numpy(zero_copy_only=False) for name in t.column_names}
        amp = np.empty(t.num_rows, np.complex128)
        amp.real, amp.imag = c["amplitude_re"], c["amplitude_im"]
        return PathSet(int(self.attrs["n_elements"]), c["element"], c["delay_s"], c["delay_rate"], amp,
                       np.column_stack([c["direction_x"], c["direction_y"], c["direction_z"]]), c["bounces"],
                       c["target_class"], c["object"],
                       np.column_stack([c["point_e"], c["point_n"], c["point_u"]]), c["is_los"].astype(bool))

