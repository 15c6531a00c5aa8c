"""The recording sink: the run as a Rerun ``recording.rrd`` (and, on request, a live viewer): the scene once,
then each frame's pose, rays, hits, obstacles, beam footprint, beat spectrum, DOA image and range-time row,
and every declared plot (flightsim.record.rerun_log has the entity paths).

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
from flightsim.record.rerun_log import FrameLog, RerunRecorder
from flightsim.sinks.base import RunContext, RunEnd, Sink
from radar.array import direction_from_azel
from radar.imaging import beam_profiles

RRD_NAME = "recording.rrd"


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
        self.rec = RerunRecorder(ctx.out_dir / RRD_NAME, recording_id=f"{cfg.simulation.name}-"
                                 f"{cfg.simulation.seed}-{sim.scenario.hash[:12]}",
                                 spawn=ctx.options.get("spawn", False), connect_url=ctx.options.get("connect_url"),
                                 series=scalar_series(ctx.outputs))
        self.frames = 0
        self.path = ctx.out_dir / RRD_NAME
        self._real = os.path.realpath(self.path)
        self._log_static()

    def _log_static(self) -> None:
        sim = self.ctx.sim
        names = sim.building_names
        objs = sim.scene.objects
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
        self.rec.log_array(sim.setup.modes[0].front.rx_positions_m @ sim.setup.r_mount.T)

    def write(self, frame) -> None:
        self.rec.log_frame(self.frame_log(frame))
        self.frames += 1

    def close(self, end: RunEnd) -> None:
        for t, level, text in end.state.end_events:
            self.rec.log_event(max(self.frames - 1, 0), t, level, text)  # on the last frame: no frame was measured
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
            paths = f.paths
            sel0 = np.flatnonzero(paths.element == 0)
            if sel0.size and out.max_rays:
                pick = sel0[np.linspace(0, sel0.size - 1, min(out.max_rays, sel0.size)).astype(int)]
                ant = e["antenna"]
                pts = paths.point[pick]
                seg = np.stack([np.broadcast_to(ant, pts.shape), pts], axis=1)
                los = paths.is_los[pick]
                kw["rays_los"] = seg[los]
                kw["rays_nlos"] = seg[~los]
                kw["hits"] = pts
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
            if "range_time_row" in e:
                kw["range_time_row"] = e["range_time_row"][:: max(1, len(e["range_time_row"]) // 512)]
                kw["doa_spectrum"] = self.doa_image(e["array_cube"], f)
        return FrameLog(frame=f.index, sim_time_s=f.estimates["sim_time_s"], position_m=e["antenna"],
                        rotation_body_to_scene=e["r_body"], scalars=f.estimates, events=f.events, **kw)

    def doa_image(self, cube, f) -> np.ndarray:
        """Beam power (dB) over an (el, az) grid at the array's return bin: the DOA view of the frame."""
        sim = self.ctx.sim
        n = sim.cfg.processing.doa_grid
        az = np.linspace(-np.pi, np.pi, 2 * n, endpoint=False)
        el = np.linspace(np.radians(30.0), np.radians(90.0), n)
        aa, ee = np.meshgrid(az, el)
        d = direction_from_azel(aa.ravel(), ee.ravel())
        r = f.estimates["agl_array_m"]
        if np.isfinite(r):
            b = int(np.argmin(np.abs(cube.range_m - r)))
        else:
            b = int(np.argmax(np.abs(cube.spectra).sum((0, 1))))
        sub = type(cube)(cube.spectra[:, :, b:b + 1], cube.range_m[b:b + 1], cube.carrier_hz, cube.kernel_width_m,
                         cube.bin_m)
        power, _ = beam_profiles(sub, sim.setup.array, d)
        return (10 * np.log10(np.maximum(power[:, 0], 1e-30))).reshape(n, 2 * n)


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
