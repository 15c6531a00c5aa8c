"""Rerun logging: the entity-path contract, the default blueprint, and reading ``.rrd`` files back.

``world`` is RIGHT_HAND_Z_UP (East-North-Up, metres); ``world/aircraft`` carries the aircraft's pose and
its children are in the body frame (FRD: x forward, y right, z down). Two timelines, ``frame`` (sequence)
and ``sim_time`` (duration, seconds), equal to the telemetry's ``frame`` and ``sim_time_s``. Static data
(terrain, buildings) is logged once; scalar series are buffered and sent with ``send_columns``; each ray
family is one batched LineStrips3D entity per frame.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Entity paths of a run's recording (a contract: users' blueprints and scripts rely on them).
ENTITY_PATHS = {
    "terrain": "world/terrain",
    "buildings": "world/buildings",
    "aircraft": "world/aircraft",
    "rx_array": "world/aircraft/rx_array",
    "trail": "world/trail",
    "rays_los": "world/rays/los",
    "rays_nlos": "world/rays/nlos",
    "hits": "world/hits",
    "terrain_map": "world/terrain_map",
    "obstacles": "world/obstacles",
    "beam_footprint": "world/beam_footprint",
    "beat_spectrum": "radar/beat_spectrum",
    "doa_spectrum": "radar/doa_spectrum",
    "range_time": "radar/range_time",
    "events": "events",
}
TIMELINES = ("frame", "sim_time")


#: The plot groups the default layout always shows: entity path -> view title.
PLOT_VIEWS = {"plots/agl": "AGL (m)", "plots/vz": "vertical speed (m/s)", "plots/snr_db": "SNR (dB)"}


def default_blueprint(series=()):
    """The layout a recording opens with: the 3-D scene, the altitude and speed plots (and a view for each
    other group of ``series``, the scalar series' entity paths), the radar views."""
    import rerun.blueprint as rrb

    groups = dict(PLOT_VIEWS)
    for path in series:
        group = "/".join(path.split("/")[:2])
        groups.setdefault(group, group.split("/")[-1])
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name="scene"),
            rrb.Vertical(*[rrb.TimeSeriesView(origin=origin, name=name) for origin, name in groups.items()]),
            rrb.Vertical(
                rrb.BarChartView(origin="radar/beat_spectrum", name="beat spectrum"),
                rrb.Spatial2DView(origin="radar/doa_spectrum", name="DOA spectrum"),
                rrb.Spatial2DView(origin="radar/range_time", name="range-time"),
                rrb.TextLogView(origin="events", name="events"),
            ),
            column_shares=[3, 2, 2],
        ),
        collapse_panels=True,
    )


@dataclass
class FrameLog:
    """What one radar frame contributes to the recording. Arrays in metres, scene frame unless noted."""

    frame: int
    sim_time_s: float
    position_m: np.ndarray  # (3,) aircraft (antenna) position, ENU
    rotation_body_to_scene: np.ndarray  # (3, 3) FRD body -> ENU
    scalars: Mapping[str, float] = field(default_factory=dict)  # telemetry column -> value
    rays_los: np.ndarray | None = None  # (n, 2, 3) segments
    rays_nlos: np.ndarray | None = None  # (n, 2..3, 3) polylines (a double bounce has 3 points)
    hits: np.ndarray | None = None  # (n, 3)
    obstacles: np.ndarray | None = None  # (n, 3)
    terrain_map: np.ndarray | None = None  # (n, 3) seen cells' centres
    beam_footprint: np.ndarray | None = None  # (n, 3) closed polyline on the ground
    beat_spectrum_db: np.ndarray | None = None  # (n_bins,)
    beat_range_axis_m: np.ndarray | None = None  # (n_bins,)
    doa_spectrum: np.ndarray | None = None  # (n_el, n_az) image
    range_time_row: np.ndarray | None = None  # (n_bins,) dB, a row of the range-time image
    events: Sequence[tuple[str, str]] = ()  # (level, text)


class RerunRecorder:
    """Write a recording to ``rrd_path`` and, optionally, to a live viewer.

    Parameters
    ----------
    rrd_path : Path
        The ``.rrd`` file (always written).
    application_id : str
    recording_id : str
        Fixed per run (derived from the scenario and seed) so a replay is identifiable.
    spawn : bool
        Start a local viewer and stream to it as well.
    connect_url : str, optional
        Stream to a running viewer at this gRPC URL as well ("" for Rerun's default URL).
    series : mapping
        The scalar series to plot: entity path (under ``plots/``) -> the FrameLog scalar (telemetry column) it
        plots; every frame adds a value to each (NaN where the frame has none).
    scalar_batch : int
        Frames of scalar series buffered before one ``send_columns`` call.
    range_time_rows : int
        Rows (frames) kept in the range-time image, newest last; it is logged as an 8-bit image over the
        top 60 dB of what it holds.
    slow_every : int
        The trail and the range-time image grow with the run: they are re-logged every ``slow_every``
        frames (and on the last), not every frame, so logging stays O(1) per frame.
    """

    def __init__(
        self,
        rrd_path: Path,
        application_id: str = "flightsim",
        recording_id: str | None = None,
        *,
        spawn: bool = False,
        connect_url: str | None = None,
        series: Mapping[str, str] | None = None,
        scalar_batch: int = 64,
        range_time_rows: int = 128,
        slow_every: int = 10,
    ):
        import rerun as rr

        self._rr = rr
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id)
        sinks = [rr.FileSink(str(rrd_path))]
        if spawn:
            self.rec.spawn(connect=False)
            sinks.append(rr.GrpcSink())
        if connect_url is not None:
            sinks.append(rr.GrpcSink(connect_url) if connect_url else rr.GrpcSink())
        self.series = dict(series or {})
        self.rec.set_sinks(*sinks, default_blueprint=default_blueprint(self.series))
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._scalar_batch = scalar_batch
        self._scalars: dict[str, list[float]] = defaultdict(list)
        self._times: list[tuple[int, float]] = []
        self._trail: list[np.ndarray] = []
        self._range_time: list[np.ndarray] = []
        self._range_time_rows = range_time_rows
        self._slow_every = max(1, int(slow_every))
        self.frames = 0

    # --- static ---------------------------------------------------------------------------------------
    def log_mesh(self, kind: str, vertices: np.ndarray, faces: np.ndarray, color=(140, 120, 100)) -> None:
        """Log a static mesh under ``world/terrain`` (kind "terrain") or ``world/buildings``."""
        rr = self._rr
        path = ENTITY_PATHS[kind]
        self.rec.log(
            path,
            rr.Mesh3D(
                vertex_positions=np.asarray(vertices, dtype=np.float32),
                triangle_indices=np.asarray(faces, dtype=np.uint32),
                albedo_factor=[c / 255 for c in color] + [1.0],
            ),
            static=True,
        )

    def log_array(self, element_positions_body_m: np.ndarray) -> None:
        """Log the receive elements (body frame) under ``world/aircraft/rx_array``, static."""
        rr = self._rr
        self.rec.log(
            ENTITY_PATHS["rx_array"],
            rr.Points3D(np.asarray(element_positions_body_m, dtype=np.float32), radii=0.01, colors=[255, 200, 0]),
            static=True,
        )

    # --- per frame ------------------------------------------------------------------------------------
    def log_frame(self, f: FrameLog) -> None:
        rr, rec = self._rr, self.rec
        rec.set_time("frame", sequence=int(f.frame))
        rec.set_time("sim_time", duration=float(f.sim_time_s))
        from scipy.spatial.transform import Rotation

        quat = Rotation.from_matrix(np.asarray(f.rotation_body_to_scene, dtype=float)).as_quat()  # x, y, z, w
        rec.log(ENTITY_PATHS["aircraft"], rr.Transform3D(translation=f.position_m, quaternion=quat))
        self._trail.append(np.asarray(f.position_m, dtype=np.float32))
        slow = self.frames % self._slow_every == 0
        if slow:
            self._log_trail()
        if f.rays_los is not None:
            rec.log(ENTITY_PATHS["rays_los"], rr.LineStrips3D(np.asarray(f.rays_los, np.float32), colors=[0, 200, 0]))
        if f.rays_nlos is not None:
            rec.log(
                ENTITY_PATHS["rays_nlos"], rr.LineStrips3D(np.asarray(f.rays_nlos, np.float32), colors=[230, 60, 60])
            )
        for key, color in (("hits", [255, 255, 255]), ("obstacles", [255, 0, 0]), ("terrain_map", [0, 180, 255])):
            pts = getattr(f, key)
            if pts is not None:
                rec.log(ENTITY_PATHS[key], rr.Points3D(np.asarray(pts, np.float32), colors=color, radii=0.05))
        if f.beam_footprint is not None:
            rec.log(ENTITY_PATHS["beam_footprint"], rr.LineStrips3D([np.asarray(f.beam_footprint, np.float32)]))
        if f.beat_spectrum_db is not None:
            rec.log(
                ENTITY_PATHS["beat_spectrum"],
                rr.BarChart(np.asarray(f.beat_spectrum_db, np.float64), abscissa=f.beat_range_axis_m),
            )
        if f.doa_spectrum is not None:
            rec.log(ENTITY_PATHS["doa_spectrum"], rr.Tensor(np.asarray(f.doa_spectrum, np.float32)))
        if f.range_time_row is not None:
            self._range_time.append(np.asarray(f.range_time_row, np.float32))
            self._range_time = self._range_time[-self._range_time_rows :]
            if slow:
                self._log_range_time()
        for level, text in f.events:
            rec.log(ENTITY_PATHS["events"], rr.TextLog(text, level=level))
        self._times.append((int(f.frame), float(f.sim_time_s)))
        for path, column in self.series.items():
            self._scalars[path].append(float(f.scalars.get(column, np.nan)))
        self.frames += 1
        if len(self._times) >= self._scalar_batch:
            self._send_scalars()

    def log_event(self, frame: int, sim_time_s: float, level: str, text: str) -> None:
        rr = self._rr
        self.rec.set_time("frame", sequence=int(frame))
        self.rec.set_time("sim_time", duration=float(sim_time_s))
        self.rec.log(ENTITY_PATHS["events"], rr.TextLog(text, level=level))

    def _log_trail(self) -> None:
        if self._trail:
            self.rec.log(ENTITY_PATHS["trail"], self._rr.LineStrips3D([np.stack(self._trail)], colors=[80, 160, 255]))

    def _log_range_time(self) -> None:
        if self._range_time:
            img = np.stack(self._range_time)
            top = np.nanmax(img) if np.isfinite(img).any() else 0.0
            u8 = np.clip((np.nan_to_num(img, nan=top - 60.0) - (top - 60.0)) * (255.0 / 60.0), 0, 255)
            self.rec.log(ENTITY_PATHS["range_time"], self._rr.Image(u8.astype(np.uint8), color_model="L"))

    def _send_scalars(self) -> None:
        if not self._times:
            return
        rr = self._rr
        frames = np.array([t[0] for t in self._times], dtype=np.int64)
        times = np.array([t[1] for t in self._times], dtype=np.float64)
        indexes = [rr.TimeColumn("frame", sequence=frames), rr.TimeColumn("sim_time", duration=times)]
        for path, values in self._scalars.items():
            self.rec.send_columns(path, indexes=indexes, columns=rr.Scalars.columns(scalars=np.asarray(values)))
        self._times.clear()
        self._scalars.clear()

    def close(self) -> None:
        """Send what is buffered and finish the file."""
        if self.frames and (self.frames - 1) % self._slow_every != 0:
            self._log_trail()  # the last frame's state, at the last frame's time
            self._log_range_time()
        self._send_scalars()
        self.rec.flush()
        self.rec.disconnect()

    def __enter__(self) -> RerunRecorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass(frozen=True)
class RrdSummary:
    entity_paths: tuple[str, ...]
    timelines: tuple[str, ...]
    rows: Mapping[str, int]  # entity path -> rows (static entities count 1)
    frames: int  # distinct values of the frame timeline


def read_rrd(path: Path) -> RrdSummary:
    """Entity paths, timelines, rows per entity and the frame count of an ``.rrd`` file, read back with
    ``rerun.chunk.RrdReader`` (rerun-sdk 0.41 has no ``rerun.dataframe``)."""
    import pyarrow as pa
    from rerun.chunk import RrdReader

    chunks = RrdReader(str(path)).stream().to_chunks()
    rows: dict[str, int] = defaultdict(int)
    timelines: set[str] = set()
    frames: set[int] = set()
    for c in chunks:
        entity = str(c.entity_path).lstrip("/")
        if entity.startswith("__"):
            continue
        rows[entity] += c.num_rows
        batch = c.to_record_batch()
        for name in batch.schema.names:
            if name in TIMELINES or name == "log_time":
                timelines.add(name)
        if "frame" in batch.schema.names:
            col = batch.column("frame")
            if pa.types.is_integer(col.type):
                frames.update(col.to_numpy(zero_copy_only=False).tolist())
    return RrdSummary(tuple(sorted(rows)), tuple(sorted(timelines)), dict(rows), len(frames))
