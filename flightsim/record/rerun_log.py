"""Rerun logging: the entity-path contract, the default blueprint, and reading ``.rrd`` files back.

``world`` is RIGHT_HAND_Z_UP (East-North-Up, metres); ``world/aircraft`` carries the aircraft's pose and
its children are in the body frame (FRD: x forward, y right, z down), among them the body's mesh. Two timelines,
``frame`` (sequence) and ``sim_time`` (duration, seconds), equal to the telemetry's ``frame`` and ``sim_time_s``.
Static data (terrain, buildings, the body, each series' name and colour) is logged once; scalar series are
buffered and sent with ``send_columns``; each ray family is one batched LineStrips3D entity per frame. Every
quantity has one colour in every view (:data:`QUANTITY_COLOURS`): its series in the plots, its mark on the beat
spectrum and the DOA spectrum. Points and rays are sized from the scene's extent and the NLOS rays thinned, so
the few LOS rays stay visible; the beat spectrum is a dB line over range in metres and the DOA spectrum a heat
map (URA) or a line (ULA), both in 2-D views (flightsim.record.plots2d).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flightsim.record.plots2d import heat_colours, heat_image, line_plot

#: Entity paths of a run's recording (a contract: users' blueprints and scripts rely on them).
ENTITY_PATHS = {
    "terrain": "world/terrain",
    "buildings": "world/buildings",
    "terrain_tiles": "world/terrain/tiles",  # a streamed ground's tiles, <i>_<j>, each logged when made
    "aircraft": "world/aircraft",
    "aircraft_body": "world/aircraft/body",
    "rx_array": "world/aircraft/rx_array",
    "trail": "world/trail",
    "rays_los": "world/rays/los",
    "rays_nlos": "world/rays/nlos",
    "hits": "world/hits",
    "terrain_map": "world/terrain_map",
    "obstacles": "world/obstacles",
    "beam_footprint": "world/beam_footprint",
    "beat_spectrum": "radar/beat_spectrum",
    "beat_axes": "radar/beat_spectrum/axes",
    "beat_detections": "radar/beat_spectrum/detections",
    "doa_spectrum": "radar/doa_spectrum",
    "doa_axes": "radar/doa_spectrum/axes",
    "doa_estimates": "radar/doa_spectrum/estimates",
    "range_time": "radar/range_time",
    "events": "events",
}
TIMELINES = ("frame", "sim_time")


#: The plot groups the default layout always shows: entity path -> view title.
PLOT_VIEWS = {"plots/agl": "AGL (m)", "plots/vz": "vertical speed (m/s)", "plots/snr_db": "SNR (dB)"}

#: One colour per quantity, the same in every view: a series ``plots/GROUP/NAME`` (and ``plots/NAME``) takes
#: NAME's colour, and the beat and DOA spectra mark each estimate in its colour.
QUANTITY_COLOURS: dict[str, tuple[int, int, int]] = {
    "true": (235, 235, 235),  # the truth: white
    "nearest_in_beam": (250, 200, 30),  # what the single antenna should read: amber
    "single": (240, 90, 40),  # the single antenna, raw: orange-red
    "slant_corrected": (200, 80, 220),  # the single antenna, slant-corrected: magenta
    "array": (40, 150, 255),  # the array: blue
    "single_track": (255, 160, 150),  # the single antenna's tracker: pink
    "array_track": (60, 210, 110),  # the array's tracker: green
    "snr_db": (180, 180, 255),
    "obstacle": (255, 40, 40),
    "nadir": (120, 220, 255),  # the array's steering direction
}
#: The legend's name of each quantity.
QUANTITY_NAMES = {"true": "truth", "nearest_in_beam": "nearest in beam", "single": "single (raw)",
                  "slant_corrected": "single, slant-corrected", "array": "array", "single_track": "single, tracked",
                  "array_track": "array, tracked", "snr_db": "SNR", "obstacle": "obstacle", "nadir": "steered nadir"}
_SPARE = [(255, 120, 200), (120, 255, 230), (170, 120, 60), (150, 150, 150)]  # series of other estimators
_GREY = (150, 150, 150)
_LOS, _NLOS = (60, 230, 80), (230, 60, 60, 110)  # NLOS translucent


def series_style(path: str, i: int = 0) -> tuple[tuple[int, int, int], str]:
    """The colour and legend name of the series at ``path`` (the i-th without a quantity of its own gets a spare
    colour)."""
    leaf = path.rstrip("/").split("/")[-1]
    if leaf in QUANTITY_COLOURS:
        return QUANTITY_COLOURS[leaf], QUANTITY_NAMES[leaf]
    return _SPARE[i % len(_SPARE)], leaf.replace("_", " ")


def default_blueprint(series=(), doa: bool = True, range_time: bool = True):
    """The layout a recording opens with: the 3-D scene, a time-series view for each group of ``series`` (the scalar
    series' entity paths: the altitude, speed and SNR plots first), the beat spectrum, the DOA spectrum and the
    range-time image (with an array: ``doa``, ``range_time``) and the events."""
    import rerun.blueprint as rrb

    present = {"/".join(path.split("/")[:2]) for path in series}
    groups = {g: name for g, name in PLOT_VIEWS.items() if g in present}  # the usual ones first, in this order
    for group in sorted(present - set(groups)):
        groups[group] = group.split("/")[-1]
    radar = [rrb.Spatial2DView(origin="radar/beat_spectrum", name="beat spectrum (dB over range, m)")]
    if doa:
        radar.append(rrb.Spatial2DView(origin="radar/doa_spectrum", name="DOA spectrum"))
    if range_time:
        radar.append(rrb.Spatial2DView(origin="radar/range_time", name="range-time (range across, frames down)"))
    radar.append(rrb.TextLogView(origin="events", name="events"))
    columns = [rrb.Spatial3DView(origin="world", name="scene")]
    if groups:
        columns.append(rrb.Vertical(*[rrb.TimeSeriesView(origin=origin, name=name) for origin, name in groups.items()]))
    columns.append(rrb.Vertical(*radar))
    return rrb.Blueprint(rrb.Horizontal(*columns, column_shares=[3, 2, 2][: len(columns)]), collapse_panels=True)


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
    hit_is_los: np.ndarray | None = None  # (n,) bool: the hit's path is line of sight
    obstacles: np.ndarray | None = None  # (n, 3)
    terrain_map: np.ndarray | None = None  # (n, 3) seen cells' centres
    beam_footprint: np.ndarray | None = None  # (n, 3) closed polyline on the ground
    beat_spectrum_db: np.ndarray | None = None  # (n_bins,)
    beat_range_axis_m: np.ndarray | None = None  # (n_bins,)
    beat_marks: Sequence[tuple[str, float]] = ()  # (quantity, range_m) marked on the beat spectrum
    doa_spectrum: np.ndarray | None = None  # (n_el, n_az) dB over doa_axes (URA), or (n,) dB over theta (ULA)
    doa_axes: tuple = ()  # (az_rad (n_az,), el_rad (n_el,)) for a URA, (theta_rad (n,),) for a ULA
    doa_marks: Sequence[tuple[str, float, float]] = ()  # (quantity, az or theta rad, el rad or NaN) marked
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
        plots; every frame adds a value to each (NaN where the frame has none). Each is named and coloured by
        its quantity (:func:`series_style`).
    scalar_batch : int
        Frames of scalar series buffered before one ``send_columns`` call.
    range_time_rows : int
        Rows (frames) kept in the range-time image, newest last; it is logged as a heat map over the top 60 dB
        of what it holds.
    slow_every : int
        The trail and the range-time image grow with the run: they are re-logged every ``slow_every``
        frames (and on the last), not every frame, so logging stays O(1) per frame.
    scene_bounds_m : (2, 3) array, optional
        The scene's lower and upper corners (ENU): points and rays are sized from its extent (a hit's radius
        0.4 % of the diagonal) and the terrain map coloured by height over its vertical range.
    doa, range_time : bool
        The default blueprint shows the DOA spectrum and the range-time image (a run with an array).
    max_nlos_per_los : float
        NLOS rays drawn per LOS ray at most (at least 24), so the line-of-sight rays are not buried.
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
        scene_bounds_m=None,
        doa: bool = True,
        range_time: bool = True,
        max_nlos_per_los: float = 3.0,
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
        self.rec.set_sinks(*sinks, default_blueprint=default_blueprint(self.series, doa=doa, range_time=range_time))
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        bounds = np.asarray(scene_bounds_m if scene_bounds_m is not None else [[-50, -50, 0], [50, 50, 100]], float)
        self.scale_m = max(float(np.linalg.norm(bounds[1] - bounds[0])), 1.0)
        self._height_range = (float(bounds[0, 2]), float(max(bounds[1, 2], bounds[0, 2] + 1.0)))
        self._max_nlos_per_los = float(max_nlos_per_los)
        spare = 0
        for path in self.series:
            colour, name = series_style(path, spare)
            spare += path.rstrip("/").split("/")[-1] not in QUANTITY_COLOURS
            self.rec.log(path, rr.SeriesLines(colors=[colour], names=[name], widths=[1.5]), static=True)
        self._scalar_batch = scalar_batch
        self._scalars: dict[str, list[float]] = defaultdict(list)
        self._times: list[tuple[int, float]] = []
        self._trail: list[np.ndarray] = []
        self._range_time: list[np.ndarray] = []
        self._range_time_rows = range_time_rows
        self._slow_every = max(1, int(slow_every))
        self._doa_axes_logged = False
        self._axes: dict[str, tuple] = {}  # a line plot's axes as last logged
        self.frames = 0

    # --- static ---------------------------------------------------------------------------------------
    def log_mesh(self, kind: str, vertices: np.ndarray, faces: np.ndarray, color=(140, 120, 100)) -> None:
        """Log a static mesh under ``world/terrain`` (kind "terrain"), ``world/buildings`` or
        ``world/aircraft/body`` (kind "aircraft_body", body frame)."""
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

    def log_tile(self, path: str, frame: int, sim_time_s: float, vertices: np.ndarray | None = None,
                 faces: np.ndarray | None = None, color=(140, 120, 100)) -> None:
        """Log a streamed tile's mesh under ``path`` from the frame on (``world/terrain/tiles/<i>_<j>``); without
        ``vertices``, clear it from the frame on (the tile was dropped)."""
        rr = self._rr
        self.rec.set_time("frame", sequence=int(frame))
        self.rec.set_time("sim_time", duration=float(sim_time_s))
        if vertices is None:
            self.rec.log(path, rr.Clear(recursive=False))
            return
        self.rec.log(path, rr.Mesh3D(vertex_positions=np.asarray(vertices, dtype=np.float32),
                                     triangle_indices=np.asarray(faces, dtype=np.uint32),
                                     albedo_factor=[c / 255 for c in color] + [1.0]))

    def log_array(self, element_positions_body_m: np.ndarray) -> None:
        """Log the receive elements (body frame) under ``world/aircraft/rx_array``, static, in the array's
        colour."""
        rr = self._rr
        pos = np.asarray(element_positions_body_m, dtype=np.float32)
        extent = float(np.ptp(pos, axis=0).max()) if len(pos) > 1 else 0.05
        self.rec.log(ENTITY_PATHS["rx_array"], rr.Points3D(pos, radii=max(0.15 * extent, 0.005),
                                                          colors=QUANTITY_COLOURS["array"]), static=True)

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
        self._log_scene_points(f)
        if f.beam_footprint is not None:
            rec.log(ENTITY_PATHS["beam_footprint"], rr.LineStrips3D([np.asarray(f.beam_footprint, np.float32)],
                                                                    colors=QUANTITY_COLOURS["nearest_in_beam"],
                                                                    radii=0.001 * self.scale_m))
        if f.beat_spectrum_db is not None:
            self._log_beat_spectrum(f)
        if f.doa_spectrum is not None:
            self._log_doa(f)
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

    def _log_scene_points(self, f: FrameLog) -> None:
        """Rays (LOS thick and green, NLOS thin, translucent red and thinned), hits coloured alike, obstacles,
        and the terrain map coloured by height, all sized from the scene's extent."""
        rr, rec, scale = self._rr, self.rec, self.scale_m
        n_los = 0
        if f.rays_los is not None:
            los = np.asarray(f.rays_los, np.float32)
            n_los = len(los)
            rec.log(ENTITY_PATHS["rays_los"], rr.LineStrips3D(los, colors=_LOS, radii=0.0015 * scale))
        if f.rays_nlos is not None:
            nlos = np.asarray(f.rays_nlos, np.float32)
            keep = int(max(24, self._max_nlos_per_los * n_los))
            if len(nlos) > keep:
                nlos = nlos[np.linspace(0, len(nlos) - 1, keep).astype(int)]
            rec.log(ENTITY_PATHS["rays_nlos"], rr.LineStrips3D(nlos, colors=_NLOS, radii=0.0005 * scale))
        if f.hits is not None:
            hits = np.asarray(f.hits, np.float32)
            is_los = np.ones(len(hits), bool) if f.hit_is_los is None else np.asarray(f.hit_is_los, bool)
            colours = np.where(is_los[:, None], np.array(_LOS + (255,)), np.array(_NLOS[:3] + (200,)))
            rec.log(ENTITY_PATHS["hits"], rr.Points3D(hits, colors=colours.astype(np.uint8), radii=0.004 * scale))
        if f.obstacles is not None:
            rec.log(ENTITY_PATHS["obstacles"], rr.Points3D(np.asarray(f.obstacles, np.float32),
                                                           colors=QUANTITY_COLOURS["obstacle"], radii=0.012 * scale))
        if f.terrain_map is not None:
            pts = np.asarray(f.terrain_map, np.float32).reshape(-1, 3)
            lo, hi = self._height_range
            rec.log(ENTITY_PATHS["terrain_map"], rr.Points3D(pts, colors=heat_colours(pts[:, 2], lo, hi),
                                                             radii=0.005 * scale))

    def _log_beat_spectrum(self, f: FrameLog) -> None:
        """The beat spectrum as a dB line over range (m), its axes and ticks, each estimate a line in its colour."""
        marks = [(f"{QUANTITY_NAMES.get(q, q)} {r:.2f} m", r, QUANTITY_COLOURS.get(q, _GREY)) for q, r in f.beat_marks]
        db = np.asarray(f.beat_spectrum_db, float)
        if f.beat_range_axis_m is None:  # bins only
            plot = line_plot(np.arange(db.size, dtype=float), db, "bin", marks)
        else:
            plot = line_plot(np.asarray(f.beat_range_axis_m, float), db, "m", marks)
        self._log_line_plot(plot, "beat_spectrum", "beat_axes", "beat_detections", "element 0 (single antenna)")

    def _log_line_plot(self, plot, curve_key: str, axes_key: str, marks_key: str, label: str) -> None:
        rr, rec = self._rr, self.rec
        rec.log(ENTITY_PATHS[curve_key], rr.LineStrips2D([plot.curve.astype(np.float32)], colors=(220, 220, 220),
                                                         labels=[label], show_labels=False))
        key = (plot.top_db, plot.scale, float(plot.curve[0, 0]), float(plot.curve[-1, 0]))
        if self._axes.get(axes_key) != key:  # the axes only when they move (a new top, another range)
            rec.log(ENTITY_PATHS[axes_key], rr.LineStrips2D([a.astype(np.float32) for a in plot.axes], colors=_GREY),
                    rr.Points2D(plot.ticks.astype(np.float32), labels=plot.tick_labels, colors=_GREY,
                                radii=rr.Radius.ui_points(2.0), show_labels=True))
            self._axes[axes_key] = key
        if len(plot.marks) or self._axes.get(marks_key):  # none now: clear those of an earlier frame once
            rec.log(ENTITY_PATHS[marks_key], rr.LineStrips2D(plot.marks.astype(np.float32), colors=plot.mark_colours,
                                                             labels=plot.mark_labels, show_labels=True,
                                                             radii=rr.Radius.ui_points(1.5)))
            self._axes[marks_key] = bool(len(plot.marks))

    def _log_doa(self, f: FrameLog) -> None:
        """A URA's beam power over azimuth and elevation as a heat map (elevation 90 deg, nadir, on top), or a
        ULA's over the angle from broadside as a line, the estimated directions marked in their colours."""
        rr, rec = self._rr, self.rec
        spectrum = np.asarray(f.doa_spectrum, float)
        if spectrum.ndim == 1:
            theta_deg = np.degrees(np.asarray(f.doa_axes[0], float))
            marks = [(f"{QUANTITY_NAMES.get(q, q)} {np.degrees(a):.0f} deg", np.degrees(a),
                      QUANTITY_COLOURS.get(q, _GREY)) for q, a, _ in f.doa_marks]
            plot = line_plot(theta_deg, spectrum, "deg", marks, span_db=40.0)
            self._log_line_plot(plot, "doa_spectrum", "doa_axes", "doa_estimates", "beam power over angle")
            return
        az, el = (np.asarray(a, float) for a in f.doa_axes[:2])
        image = heat_image(spectrum[::-1])  # rows from elevation 90 deg down
        rec.log(ENTITY_PATHS["doa_spectrum"], rr.Image(image, color_model="RGB"))
        n_el, n_az = spectrum.shape

        def pixel(a, e):
            col = (np.asarray(a) - az[0]) / (az[-1] - az[0]) * (n_az - 1) + 0.5
            row = (el[-1] - np.asarray(e)) / (el[-1] - el[0]) * (n_el - 1) + 0.5
            return np.column_stack([np.atleast_1d(col), np.atleast_1d(row)])

        if not self._doa_axes_logged:
            tick_az = np.radians([-180.0, -90.0, 0.0, 90.0])
            tick_el = np.radians([90.0, 60.0, 30.0])
            pts = np.vstack([pixel(tick_az, np.full(4, el[0])) + [0, 2.0],
                             pixel(np.full(3, az[0]), tick_el) - [3.0, 0]])
            labels = [f"az {np.degrees(a):.0f}" for a in tick_az] + [f"el {np.degrees(e):.0f}" for e in tick_el]
            rec.log(ENTITY_PATHS["doa_axes"], rr.Points2D(pts.astype(np.float32), labels=labels, colors=_GREY,
                                                          radii=rr.Radius.ui_points(2.0), show_labels=True),
                    static=True)
            self._doa_axes_logged = True
        marks = [(q, a, e) for q, a, e in f.doa_marks if np.isfinite(a) and np.isfinite(e)]
        pts = pixel([m[1] for m in marks], [m[2] for m in marks]) if marks else np.zeros((0, 2))
        rec.log(ENTITY_PATHS["doa_estimates"], rr.Points2D(
            pts.astype(np.float32), colors=[QUANTITY_COLOURS.get(q, _GREY) for q, _, _ in marks],
            labels=[f"{QUANTITY_NAMES.get(q, q)} az {np.degrees(a):.0f} el {np.degrees(e):.0f}" for q, a, e in marks],
            radii=rr.Radius.ui_points(5.0), show_labels=True))

    def log_event(self, frame: int, sim_time_s: float, level: str, text: str) -> None:
        rr = self._rr
        self.rec.set_time("frame", sequence=int(frame))
        self.rec.set_time("sim_time", duration=float(sim_time_s))
        self.rec.log(ENTITY_PATHS["events"], rr.TextLog(text, level=level))

    def _log_trail(self) -> None:
        if self._trail:
            self.rec.log(ENTITY_PATHS["trail"], self._rr.LineStrips3D([np.stack(self._trail)],
                                                                      colors=QUANTITY_COLOURS["true"],
                                                                      radii=0.001 * self.scale_m))

    def _log_range_time(self) -> None:
        if self._range_time:
            width = min(len(r) for r in self._range_time)
            img = np.stack([r[:width] for r in self._range_time])
            if len(img) == 1:  # the viewer takes an image of one row for one of one channel
                img = np.repeat(img, 2, axis=0)
            self.rec.log(ENTITY_PATHS["range_time"], self._rr.Image(heat_image(img, 60.0), color_model="RGB"))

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
class RrdView:
    """A view of a recording's blueprint: its class (``3D``, ``2D``, ``TimeSeries``, ``TextLog``, ...), the
    entity path it shows (with its children) and its title."""

    kind: str
    origin: str
    name: str


@dataclass(frozen=True)
class RrdSummary:
    entity_paths: tuple[str, ...]
    timelines: tuple[str, ...]
    rows: Mapping[str, int]  # entity path -> rows on the timelines (an entity only static: its static rows)
    frames: int  # distinct values of the frame timeline
    archetypes: Mapping[str, tuple[str, ...]] = field(default_factory=dict)  # entity -> archetypes ("Points3D")
    last_frame: Mapping[str, int | None] = field(default_factory=dict)  # entity -> its last frame (None: static)
    views: tuple[RrdView, ...] = ()  # the default blueprint's views
    texts: Mapping[str, tuple[str, ...]] = field(default_factory=dict)  # TextLog entity -> its texts in order


def read_rrd(path: Path) -> RrdSummary:
    """Entity paths, timelines, rows, archetypes and last frame per entity, the frame count, the text logs and
    the default blueprint's views of an ``.rrd`` file, read back with ``rerun.chunk.RrdReader`` (rerun-sdk 0.41
    has no ``rerun.dataframe``)."""
    import pyarrow as pa
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    rows: dict[str, int] = defaultdict(int)
    static_rows: dict[str, int] = defaultdict(int)
    archetypes: dict[str, set[str]] = defaultdict(set)
    last: dict[str, int | None] = {}
    texts: dict[str, list[tuple[int, str]]] = defaultdict(list)
    timelines: set[str] = set()
    frames: set[int] = set()
    for c in reader.stream().to_chunks():
        entity = str(c.entity_path).lstrip("/")
        if entity.startswith("__"):
            continue
        (static_rows if c.is_static else rows)[entity] += c.num_rows
        batch = c.to_record_batch()
        for f in batch.schema:
            arch = (f.metadata or {}).get(b"rerun:archetype")
            if arch:
                archetypes[entity].add(arch.decode().rsplit(".", 1)[-1])
            if f.name in TIMELINES or f.name == "log_time":
                timelines.add(f.name)
        frame = None
        if "frame" in batch.schema.names and pa.types.is_integer(batch.column("frame").type):
            frame = batch.column("frame").to_numpy(zero_copy_only=False)
            frames.update(frame.tolist())
            last[entity] = max(int(frame.max()), last.get(entity) or 0) if frame.size else last.get(entity)
        else:
            last.setdefault(entity, None)
        if "TextLog:text" in batch.schema.names:
            values = batch.column("TextLog:text").to_pylist()
            order = frame.tolist() if frame is not None else [0] * len(values)
            texts[entity] += [(k, t) for k, v in zip(order, values) if v for t in v]
    views = []
    for store in reader.blueprints():
        for c in reader.stream(store=store).to_chunks():
            batch = c.to_record_batch()
            if "ViewBlueprint:class_identifier" not in batch.schema.names:
                continue
            cell = {n: batch.column(n).to_pylist()[-1] for n in ("ViewBlueprint:class_identifier",
                                                                 "ViewBlueprint:space_origin",
                                                                 "ViewBlueprint:display_name")
                    if n in batch.schema.names}
            first = {k: (v[0] if v else "") for k, v in cell.items()}
            views.append(RrdView(first["ViewBlueprint:class_identifier"],
                                 first.get("ViewBlueprint:space_origin", "").lstrip("/"),
                                 first.get("ViewBlueprint:display_name", "")))
    rows = {e: rows.get(e) or n for e, n in {**static_rows, **rows}.items()}
    return RrdSummary(tuple(sorted(rows)), tuple(sorted(timelines)), rows, len(frames),
                      {k: tuple(sorted(v)) for k, v in archetypes.items()}, last, tuple(views),
                      {k: tuple(t for _, t in sorted(v, key=lambda kv: kv[0])) for k, v in texts.items()})
