"""The recording sink: the run as a Rerun ``recording.rrd`` (and, on request, a live viewer): the scene and the
aircraft's body once (a streamed layer's tiles as they are loaded and dropped, an entity per tile, at the frames
that find them so: :meth:`RerunSink.tile_paths`), then each frame's pose, rays, hits, obstacles, terrain map, beam
footprint, beat spectrum (with the estimates marked), DOA spectrum (with the estimated directions marked) and
range-time row, every declared plot, and the run's events: its start, each radar mode switch, each new obstacle
track, the touchdown or crash, its end (flightsim.record.rerun_log has the entity paths).

Closing survives what the disk and the user did: a recording cut short mid-message (a full disk) is cut back
to its last complete message, so it reads back (flightsim.record.rrd_file); a recording whose directory was
removed during the run is written back from the process's still open file (Linux, ``/proc/self/fd``)."""

from __future__ import annotations

import contextlib
import math
import os
import shutil
from pathlib import Path

import numpy as np

from flightsim.record import rrd_file
from flightsim.record.aircraft_mesh import body_mesh
from flightsim.record.rerun_log import ENTITY_PATHS, FrameLog, RerunRecorder
from flightsim.sinks.base import RunContext, RunEnd, Sink
from radar.array import ULA, azel_from_direction, direction_from_azel
from radar.imaging import beam_profiles

RRD_NAME = "recording.rrd"

#: The estimates marked on the beat spectrum (element 0's, in range): telemetry column -> quantity.
BEAT_MARKS = {"agl_true_m": "true", "nearest_in_beam_m": "nearest_in_beam", "agl_single_m": "single",
              "agl_array_m": "array"}


def scalar_series(outputs) -> dict[str, str]:
    """The recording's scalar series of a run's columns: plot entity path -> column, for each that declares one."""
    return {o.plot: o.name for o in outputs if o.plot is not None}


class RerunSink(Sink):
    name = "rerun"
    files = (RRD_NAME,)

    @classmethod
    def enabled(cls, ctx: RunContext) -> bool:
        return bool(ctx.sim.cfg.output.rerun)

    def __init__(self, ctx: RunContext):
        super().__init__(ctx)
        sim = ctx.sim
        cfg = sim.cfg
        objs = [o for o in sim.scene.objects if len(o.mesh.faces)]  # a stream of objects may hold none yet
        bounds = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
        if objs:
            b = np.stack([np.asarray(o.mesh.bounds, float) for o in objs])
            bounds = np.array([b[:, 0].min(axis=0), b[:, 1].max(axis=0)])
        has_array = sim.setup.array is not None
        self.rec = RerunRecorder(ctx.out_dir / RRD_NAME, recording_id=f"{cfg.simulation.name}-"
                                 f"{cfg.simulation.seed}-{sim.scenario.hash[:12]}",
                                 spawn=ctx.options.get("spawn", False), connect_url=ctx.options.get("connect_url"),
                                 series=scalar_series(ctx.outputs), scene_bounds_m=bounds, doa=has_array,
                                 range_time=has_array)
        self.frames = 0
        self._last = (0, 0.0)  # the last frame's index and time
        self._logged: list[str] = []  # the events' texts
        self.path = ctx.out_dir / RRD_NAME
        self._real = os.path.realpath(self.path)
        self._tiles = {name: set() for name in sim.scene.streams}  # streamed object -> the tiles logged and shown
        self._log_static()

    def _log_static(self) -> None:
        sim = self.ctx.sim
        names = sim.building_names
        objs = [o for o in sim.scene.objects if o.name not in sim.scene.streams]  # streamed: a tile at a time
        for kind, sel in (("terrain", [o for o in objs if o.name not in names]),
                          ("buildings", [o for o in objs if o.name in names])):
            if not sel:
                continue
            verts, faces, off = [], [], 0
            for o in sel:
                verts.append(np.asarray(o.mesh.vertices))
                faces.append(np.asarray(o.mesh.faces) + off)
                off += len(o.mesh.vertices)
            color = (140, 120, 100) if kind == "terrain" else (170, 170, 190)
            self.rec.log_mesh(kind, np.concatenate(verts), np.concatenate(faces), color)
        self.rec.log_mesh("aircraft_body", *body_mesh(sim.spec.kind, sim.airframe_box_m), color=(210, 210, 220))
        self.rec.log_array(sim.setup.modes[0].front.rx_positions_m @ sim.setup.r_mount.T)

    def _event(self, frame: int, t: float, level: str, text: str) -> None:
        self.rec.log_event(frame, t, level, text)
        self._logged.append(text)

    def tile_paths(self) -> dict[str, str]:
        """Streamed object -> the entity path under which its tiles are logged, each as ``<path>/<i>_<j>``: the
        first streamed ground's ``world/terrain/tiles``, any other's ``world/terrain/<name>`` (rocks) or
        ``world/buildings/<name>`` (city blocks)."""
        out, ground = {}, True
        for name, stream in self.ctx.sim.scene.streams.items():
            if name in self.ctx.sim.building_names:
                out[name] = f"{ENTITY_PATHS['buildings']}/{name}"
            elif ground and not stream.objects:
                out[name], ground = ENTITY_PATHS["terrain_tiles"], False
            else:
                out[name] = f"{ENTITY_PATHS['terrain']}/{name}"
        return out

    def _log_tiles(self, frame: int, t: float) -> None:
        """Each streamed tile's mesh when it is first seen loaded, and a clear when it has been dropped."""
        paths = self.tile_paths()
        for name, stream in self.ctx.sim.scene.streams.items():
            shown = self._tiles[name]
            loaded = dict(stream.loaded())
            color = (170, 170, 190) if name in self.ctx.sim.building_names else (140, 120, 100)
            for key in sorted(shown - set(loaded)):
                self.rec.log_tile(f"{paths[name]}/{key[0]}_{key[1]}", frame, t)
            for key in sorted(set(loaded) - shown):
                m = loaded[key]
                self.rec.log_tile(f"{paths[name]}/{key[0]}_{key[1]}", frame, t, m.vertices, m.faces, color)
            self._tiles[name] = set(loaded)

    def write(self, frame) -> None:
        log = self.frame_log(frame)
        if self._tiles:
            self._log_tiles(log.frame, log.sim_time_s)
        if self.frames == 0:
            cfg = self.ctx.sim.cfg
            self._event(log.frame, log.sim_time_s, "INFO", f"start: {cfg.simulation.name} on {cfg.simulation.planet}, "
                        f"seed {cfg.simulation.seed}")
        self.rec.log_frame(log)
        self._logged += [text for _, text in log.events]
        self._last = (log.frame, log.sim_time_s)
        self.frames += 1

    def close(self, end: RunEnd) -> None:
        st = end.state
        frame, t_last = self._last  # on the last frame: no frame was measured after it
        for t, level, text in st.end_events:
            self._event(frame, t, level, text)
        if st.touchdown and not any(text.startswith("touchdown") for text in self._logged):
            td = st.touchdown  # the flight ended on the ground between frames
            self._event(frame, td["time_s"], "INFO", f"touchdown at t = {td['time_s']:.2f} s, "
                        f"v_z = {td['vertical_speed_mps']:.2f} m/s")
        level = "ERROR" if st.end_reason in ("crash", "diverged", "error") else "INFO"
        self._event(frame, max(t_last, float(end.last_time_s)), level, f"end: {st.end_reason} after {self.frames} "
                    f"frames")
        removed = _open_removed(self._real)  # held open past the recorder's own close
        try:
            self.rec.close()
        except RuntimeError as err:  # the SDK's file writer stopped (a full disk): what it wrote is kept
            with contextlib.suppress(Exception):
                self.rec.rec.disconnect()
            if end.error is None:
                end.error = OSError(f"{self.path}: the recording's writer stopped ({err})")
                end.state.end("error")
        finally:
            if removed is not None:
                with os.fdopen(removed, "rb") as src:
                    self.path.parent.mkdir(parents=True, exist_ok=True)
                    with open(self.path, "wb") as out:
                        shutil.copyfileobj(src, out)
            if self.path.exists():
                rrd_file.cut_to_complete(self.path)  # a full disk's partial message

    def frame_log(self, f) -> FrameLog:
        sim = self.ctx.sim
        out = sim.cfg.output
        heavy = f.index % out.every_n_frames == 0
        e = f.extras
        kw: dict = {}
        if heavy:
            kw.update(self._rays(f.paths, e["antenna"], out.max_rays))
            for key in ("obstacles", "terrain_map"):
                if key in e:
                    kw[key] = e[key]
            # beam footprint: the -3 dB cone on a horizontal plane at the true AGL
            agl = f.estimates["agl_true_m"]
            if np.isfinite(agl):
                ang = np.linspace(0, 2 * np.pi, 33)
                rad = agl * math.tan(sim.setup.beam_half_angle_rad)
                ant = e["antenna"]
                kw["beam_footprint"] = np.column_stack([ant[0] + rad * np.cos(ang), ant[1] + rad * np.sin(ang),
                                                        np.full(ang.size, ant[2] - agl)])
            step = max(1, len(e["beat_spectrum_db"]) // 512)
            kw["beat_spectrum_db"] = e["beat_spectrum_db"][::step]
            kw["beat_range_axis_m"] = e["beat_range_axis_m"][::step]
            kw["beat_marks"] = [(q, float(f.estimates[c])) for c, q in BEAT_MARKS.items()
                                if c in f.estimates and np.isfinite(f.estimates[c])]
            if "range_time_row" in e:
                kw["range_time_row"] = e["range_time_row"][:: max(1, len(e["range_time_row"]) // 512)]
                kw.update(self.doa(e, f))
        return FrameLog(frame=f.index, sim_time_s=f.estimates["sim_time_s"], position_m=e["antenna"],
                        rotation_body_to_scene=e["r_body"], scalars=f.estimates, events=f.events, **kw)

    @staticmethod
    def _rays(paths, antenna, max_rays: int) -> dict:
        """Element 0's rays, at most ``max_rays``: the LOS ones first (every one, up to half the budget), the NLOS
        ones evenly through the rest (the recorder thins them further against the LOS count)."""
        sel0 = np.flatnonzero(paths.element == 0)
        if not sel0.size or not max_rays:
            return {}
        los0 = sel0[paths.is_los[sel0]]
        nlos0 = sel0[~paths.is_los[sel0]]
        los = los0[np.linspace(0, los0.size - 1, min(los0.size, max(1, max_rays // 2))).astype(int)] if los0.size \
            else los0
        room = max_rays - los.size
        nlos = nlos0[np.linspace(0, nlos0.size - 1, min(nlos0.size, room)).astype(int)] if nlos0.size and room \
            else nlos0[:0]
        pick = np.concatenate([los, nlos])
        pts = paths.point[pick]
        seg = np.stack([np.broadcast_to(antenna, pts.shape), pts], axis=1)
        is_los = paths.is_los[pick]
        return {"rays_los": seg[is_los], "rays_nlos": seg[~is_los], "hits": pts, "hit_is_los": is_los}

    def doa(self, e, f) -> dict:
        """The DOA view of the frame: beam power (dB) at the array's return bin over an (el, az) grid for a URA
        (elevation 30 to 90 deg, nadir), or over the angle from broadside for a ULA; the estimated directions
        (the array's accepted return, its steering direction, each obstacle) as marks."""
        sim = self.ctx.sim
        array, cube = sim.setup.array, e["array_cube"]
        n = sim.cfg.processing.doa_grid
        r = f.estimates["agl_array_m"]
        if np.isfinite(r):
            b = int(np.argmin(np.abs(cube.range_m - r)))
        else:
            b = int(np.argmax(np.abs(cube.spectra).sum((0, 1))))
        sub = type(cube)(cube.spectra[:, :, b:b + 1], cube.range_m[b:b + 1], cube.carrier_hz, cube.kernel_width_m,
                         cube.bin_m)
        est = e.get("array_estimate")
        looks = [] if est is None else [("array", est.direction_body), ("nadir", est.nadir_body)]
        obstacles = np.asarray(e.get("obstacles", np.zeros((0, 3))), float).reshape(-1, 3)
        if obstacles.size:
            r_radar = np.asarray(e["r_body"]) @ sim.setup.r_mount  # radar (array) frame -> scene
            looks += [("obstacle", d) for d in (obstacles - e["antenna"]) @ r_radar]
        looks = [(q, np.asarray(d, float)) for q, d in looks if np.all(np.isfinite(d)) and np.linalg.norm(d) > 0]
        if isinstance(array, ULA):
            theta = np.linspace(-np.pi / 2, np.pi / 2, 4 * n + 1)
            power, _ = beam_profiles(sub, array, array.direction_from_theta(theta))
            marks = [(q, float(array.theta_from_direction(d)), math.nan) for q, d in looks]
            return {"doa_spectrum": 10 * np.log10(np.maximum(power[:, 0], 1e-30)), "doa_axes": (theta,),
                    "doa_marks": marks}
        az = np.linspace(-np.pi, np.pi, 2 * n, endpoint=False)
        el = np.linspace(np.radians(30.0), np.radians(90.0), n)
        aa, ee = np.meshgrid(az, el)
        power, _ = beam_profiles(sub, array, direction_from_azel(aa.ravel(), ee.ravel()))
        marks = [(q, *(float(v) for v in azel_from_direction(d))) for q, d in looks]
        return {"doa_spectrum": (10 * np.log10(np.maximum(power[:, 0], 1e-30))).reshape(n, 2 * n),
                "doa_axes": (az, el), "doa_marks": marks}


def _open_removed(real_path: str) -> int | None:
    """A new descriptor of this process's open file that was ``real_path`` before it was removed (Linux lists
    it in /proc/self/fd as "<path> (deleted)"), None when the file is there or none is found."""
    if os.path.exists(real_path):
        return None
    fds = Path("/proc/self/fd")
    if not fds.is_dir():
        return None
    for link in fds.iterdir():
        try:
            if os.readlink(link) == f"{real_path} (deleted)":
                return os.open(link, os.O_RDONLY)
        except OSError:  # a descriptor closed meanwhile
            continue
    return None
