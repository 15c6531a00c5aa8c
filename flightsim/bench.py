"""Benchmarks of the radar frame pipeline, taken as ratios in one run so they hold on a noisy machine.

Every stage is measured as the median of repeated runs after a warm-up. A stage is a function
``(quick: bool) -> dict`` registered with :func:`stage`; it returns its figures under the JSON keys of
issue 7. The goals are checked at the end and printed as pass or fall-short lines.
"""

from __future__ import annotations

import itertools
import math
import os
import platform
import statistics
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

StageFunc = Callable[[bool], dict]
_STAGES: list[tuple[str, StageFunc]] = []


def stage(name: str):
    def decorator(func: StageFunc) -> StageFunc:
        _STAGES.append((name, func))
        return func

    return decorator


def median_time(func: Callable[[], object], repeats: int, warmup: int = 1) -> float:
    """Median wall time of ``func()`` over ``repeats`` runs after ``warmup`` runs, s."""
    for _ in range(warmup):
        func()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


@dataclass(frozen=True)
class Goal:
    key: str
    op: str  # ">=" or "<="
    bound: float
    text: str

    def check(self, value: float | None) -> bool | None:
        if value is None or not math.isfinite(value):
            return None
        return value >= self.bound if self.op == ">=" else value <= self.bound


GOALS = (
    Goal("ray_efficiency", ">=", 0.5, "propagation rays/s at least half of raw Embree's"),
    Goal("synthesis_speedup", ">=", 50.0, "fast synthesis at least 50x the exact one"),
    Goal("frame_over_rays", "<=", 2.0, "a whole frame at most twice its ray casting"),
    Goal("realtime_factor", ">=", 1.0, "the urban landing at least at real time"),
    Goal("music_s", "<=", 1e-3, "one MUSIC estimate (8 elements, 1024 snapshots) within 1 ms"),
    Goal("fdm_steps_per_s", ">=", 10_000.0, "FDM steps per second with the state read-out"),
    Goal("sweep_scaling", ">=", 1.6, "sweep throughput with 2 workers over 1"),
    Goal("sionna_ratio", ">=", 1.0, "ours at least as fast as Sionna RT's per-element path solve (peer scene)"),
)


# --- stages -------------------------------------------------------------------------------------------
@stage("rays")
def _rays(quick: bool) -> dict:
    """Raw Embree first-hit rays/s and the propagation stage's rays/s (beam, occlusion and multipath rays)
    on the same reference city scene, in one run: ``ray_efficiency`` = stage / raw."""
    from radar.propagation import benchmark_frame
    from terrain.bench import ray_stage_benchmark

    return ray_stage_benchmark(lambda s, c: benchmark_frame(c, s.material_specs(), s.seed), quick=quick)


@stage("synthesis")
def _synthesis(quick: bool) -> dict:
    from radar.synthesis import benchmark_synthesis

    # issue 7's case: 10 000 paths over 8 elements, 1024 samples (the quick run: 2 000)
    n_total = 2_000 if quick else 10_000
    r = benchmark_synthesis(n_paths=n_total // 8, n_elements=8, n_samples=1024, repeats=3 if quick else 5)
    return {
        "synthesis_paths": n_total,
        "synthesis_fast_s": r["fast_s"],
        "synthesis_exact_s": r["exact_s"],
        "synthesis_fft_s": r["fft_s"],
        "synthesis_speedup": r["exact_s"] / r["fast_s"],
        "synthesis_vs_fft": r["fast_s"] / r["fft_s"],
    }


@stage("telemetry")
def _telemetry(quick: bool) -> dict:
    from flightsim.record.telemetry import TELEMETRY_COLUMNS, TelemetryWriter

    block, repeats = 100, (3 if quick else 20)
    row = {c.name: 1.0 for c in TELEMETRY_COLUMNS if c.type.__str__() == "double"}
    frames = itertools.count()

    with tempfile.TemporaryDirectory() as d:
        w = TelemetryWriter(Path(d))

        def write_block():
            for _ in range(block):
                row["sim_time_s"] = float(next(frames))
                w.write(row)

        # blocks of frames (each frame one flushed batch), the median block over its frames
        per_frame = median_time(write_block, repeats) / block
        w.close()
    return {"telemetry_per_frame_s": per_frame}


@stage("rerun")
def _rerun(quick: bool) -> dict:
    from flightsim.record.rerun_log import FrameLog, RerunRecorder

    repeats = 1 if quick else 5
    rng = np.random.default_rng(0)
    rays = rng.normal(size=(256, 2, 3))  # the default decimation logs a few hundred rays a family
    frame = dict(
        position_m=np.zeros(3),
        rotation_body_to_scene=np.eye(3),
        scalars={"agl_true_m": 1.0},
        rays_los=rays,
        rays_nlos=rays,
        hits=rays[:, 1],
        beat_spectrum_db=rng.normal(size=512),
        range_time_row=rng.normal(size=512),
    )
    frames = itertools.count()
    with tempfile.TemporaryDirectory() as d:
        rec = RerunRecorder(Path(d) / "b.rrd", recording_id="bench")
        # a block of frames holds whole periods of the recorder's periodic work (the scalars go out every 64
        # frames, the trail and the range-time image every 10), so its mean per frame is the cost of a frame
        block = math.lcm(rec._scalar_batch, rec._slow_every)

        def log_block():
            for _ in range(block):
                i = next(frames)
                rec.log_frame(FrameLog(frame=i, sim_time_s=0.05 * i, **frame))

        per_frame = median_time(log_block, repeats) / block  # after a warm-up block
        logged = next(frames)
        rec.close()
        size = (Path(d) / "b.rrd").stat().st_size
    return {"rerun_per_frame_s": per_frame, "rerun_bytes_per_frame": size / logged}


@stage("doa")
def _doa(quick: bool) -> dict:
    from radar.doa.benchmark import benchmark_music

    r = benchmark_music(n_elements=8, n_snapshots=1024, repeats=30 if quick else 200)
    return {"music_s": r["music_s"], "root_music_s": r["root_music_s"], "esprit_s": r["esprit_s"]}


@stage("detection")
def _detection(quick: bool) -> dict:
    """Per frame: the FFT beat detection of one ramp (1024 real samples, ML refinement), the range FFT of
    an urban-landing frame (10 elements x 2 ramps x 1600 samples, Chebyshev, 4x zero padding), and the
    beam sweep and terrain mapping of a 3 x 3 URA over flat ground (97 beams within 30 deg of nadir, 6 deg apart,
    20 m up)."""
    from radar import imaging as im
    from radar.antenna import CosinePowerPattern
    from radar.array import URA
    from radar.detection import estimate_beat
    from radar.waveform import FMCWParams

    rng = np.random.default_rng(7)
    repeats = 5 if quick else 30
    fs, n = 1.0e6, 1024
    t = np.arange(n) / fs
    tone = np.sqrt(2.0) * np.cos(2 * np.pi * 123_456.7 * t + 0.3) + rng.standard_normal(n) * 0.1
    fft_s = median_time(lambda: estimate_beat(tone, fs, window="hann"), repeats)

    urban = FMCWParams(4.3e9, 200e6, 300.0, 1.0e6, shape="triangle", sampling="real", samples_per_ramp=1600)
    x = rng.standard_normal((10, 2, urban.n_samples))
    cube_s = median_time(lambda: im.range_cube(x, urban, "chebyshev", 80.0, 4), repeats)

    far = FMCWParams(4.3e9, 200e6, 300.0, 400e3, shape="triangle", sampling="iq", max_range_m=200.0)
    pat = CosinePowerPattern(4.0)
    ura = URA(3, 3, element_pattern=pat)
    rot = im.body_to_scene()
    paths = im.plane_scatterer_paths(ura, rot, 20.0, 6000 if quick else 30000, rng,
                                     max_off_nadir_rad=np.radians(45), element_pattern=pat)
    sig = np.sum(np.abs(paths.amplitude[paths.element == 0]) ** 2)
    cube = im.range_cube(im.reference_beat_signal(far, paths, 2, 1e-3 * sig, rng), far)
    dirs = im.look_directions(np.radians(30), np.radians(6))
    sweep_s = median_time(lambda: im.beam_sweep(cube, ura, dirs, rot, position_m=(0.0, 0.0, 20.0)),
                          max(3, repeats // 5))
    points = im.beam_sweep(cube, ura, dirs, rot, position_m=(0.0, 0.0, 20.0)).point_scene
    map_s = median_time(lambda: im.height_map(points, 2.0), repeats)
    return {"fft_detection_s": fft_s, "range_cube_s": cube_s, "range_cube_samples": int(urban.n_samples),
            "beam_sweep_s": sweep_s, "beam_sweep_beams": int(len(dirs)), "mapping_s": map_s}


@stage("fdm")
def _fdm(quick: bool) -> dict:
    """JSBSim steps with the state read-out: the median of timed blocks of 2 400 steps after a warm-up."""
    from flightsim.fdm.bench import benchmark_fdm

    r = benchmark_fdm(seconds=0.5 if quick else 3.0)
    return {"fdm_steps_per_s": r["fdm_steps_per_s"], "fdm_realtime_factor": r["realtime_factor"]}


@stage("sweep")
def _sweep(quick: bool) -> dict:
    from flightsim.sweep import benchmark_sweep_scaling

    r = benchmark_sweep_scaling(n_runs=8 if quick else 24, workers=(1, 2), rounds=1 if quick else 3)
    return {
        "sweep_scaling": r["sweep_scaling"],
        "sweep_runs_per_s_1": r["runs_per_s"][1],
        "sweep_runs_per_s_2": r["runs_per_s"][2],
        "sweep_cores_obtained_2": r["cores_obtained"][2],
    }


# --- how a frame's cost grows -----------------------------------------------------------------------
def scaling_tables(quick: bool = False) -> dict[str, list[dict]]:
    """A frame's cost against beam ray count, element count and samples per ramp (median times).

    - propagation on the reference city scene (landing radar, 60 m up) against the beam ray count (8
      elements) and against the element count (the default ray count);
    - beat synthesis (fast) plus the range FFT of 8 elements against samples per ramp, 1 250 paths an
      element.
    """
    from radar.propagation import PropagationSettings, benchmark_frame
    from radar.synthesis import benchmark_synthesis
    from terrain.bench import reference_scene
    from terrain.rays import RayCaster

    repeats = 3 if quick else 7
    scene = reference_scene()
    caster = RayCaster(scene)
    specs = scene.material_specs()
    tables: dict[str, list[dict]] = {"rays": [], "elements": [], "samples": []}
    for n_rays in (1024, 2048, 4096, 8192) if not quick else (1024, 4096):
        frame, _ = benchmark_frame(caster, specs, scene.seed, 8, settings=PropagationSettings(n_rays=n_rays))
        rays = frame()
        tables["rays"].append({"beam_rays": n_rays, "scene_rays": rays, "frame_s": median_time(frame, repeats)})
    for n_el in (1, 4, 8, 16) if not quick else (1, 8):
        frame, _ = benchmark_frame(caster, specs, scene.seed, n_el)
        rays = frame()
        tables["elements"].append({"elements": n_el, "scene_rays": rays, "frame_s": median_time(frame, repeats)})
    for n in (128, 256, 512, 1024, 1600) if not quick else (256, 1024):  # 1662 fit in a 300 Hz ramp at 1 MS/s
        r = benchmark_synthesis(n_paths=1250, n_elements=8, n_samples=n, repeats=repeats)
        tables["samples"].append({"samples_per_ramp": n, "synthesis_s": r["fast_s"], "fft_s": r["fft_s"]})
    return tables


def format_scaling(tables: dict[str, list[dict]]) -> str:
    out = []
    for name, rows in tables.items():
        if not rows:
            continue
        keys = list(rows[0])
        out.append(f"{name}:")
        out.append("| " + " | ".join(keys) + " |")
        out.append("|" + " --- |" * len(keys))
        for r in rows:
            out.append("| " + " | ".join(f"{r[k]:.4g}" if isinstance(r[k], float) else str(r[k]) for k in keys) + " |")
        out.append("")
    return "\n".join(out)


# --- driver -------------------------------------------------------------------------------------------
class _Clock:
    """Seconds spent in the calls timed through it while ``active``, in all threads (under a lock: the
    pipelined loop and the synthesis's transforms run on several) and in the calling thread alone."""

    def __init__(self, active: bool = False):
        self.seconds = 0.0
        self.active = active
        self._local = threading.local()  # this thread's share of ``seconds``
        self._lock = threading.Lock()

    @property
    def thread_seconds(self) -> float:
        """The seconds timed in the calling thread."""
        return getattr(self._local, "seconds", 0.0)

    def timed(self, func, *args, **kwargs):
        if not self.active:
            return func(*args, **kwargs)
        t0 = time.perf_counter()
        try:
            return func(*args, **kwargs)
        finally:
            dt = time.perf_counter() - t0
            with self._lock:
                self.seconds += dt
            self._local.seconds = self.thread_seconds + dt


class _TimedCaster(_Clock):
    """The ray protocol (cast, occluded) of a caster, timing every call while ``active``; anything else is
    the caster's own."""

    def __init__(self, caster, active: bool = True):
        super().__init__(active)
        self._caster = caster

    def __getattr__(self, name):
        return getattr(self._caster, name)

    def cast(self, origins, directions, *args, **kwargs):
        return self.timed(self._caster.cast, origins, directions, *args, **kwargs)

    def occluded(self, origins, targets):
        return self.timed(self._caster.occluded, origins, targets)


class _TimedPlan:
    """A NUFFT plan of the synthesis (``setpts``, ``execute``), adding the wall time of both to ``clock``
    while it is active."""

    def __init__(self, plan, clock: _Clock):
        self._plan, self._clock = plan, clock

    def setpts(self, *args, **kwargs):
        return self._clock.timed(self._plan.setpts, *args, **kwargs)

    def execute(self, *args, **kwargs):
        return self._clock.timed(self._plan.execute, *args, **kwargs)


@stage("frame")
def _frame(quick: bool) -> dict:
    """The whole radar frame of the shipped urban landing (propagation, IF synthesis, three estimators,
    truth, clearance) over the whole descent, 100 m to touchdown (the quick run: its first 5 frames): frame
    time over its ray-casting time, and the simulated over the wall time of the frames (the FDM stepping
    between them included), the realtime factor; the same for the upper and the lower half of the descent
    (``frame_upper_half_s``, ``frame_lower_half_s`` and their ``_over_rays``), since a frame near the ground,
    among the walls' double bounces, costs several times one at the start.

    The ray-casting time is every ray the radar frame casts: the propagation's (beam, checks, multipath,
    occlusion) through the simulation's caster and the truth's (``agl_true_m``, ``nearest_in_beam_m``)
    through the scene's own; the FDM's terrain-height probes between frames are not radar rays. Reported
    beside it: the frame over the whole ray stage (``radar.propagation.propagate``, the stage that
    ``ray_efficiency`` measures: its rays and the bookkeeping that turns hits into paths),
    ``frame_over_ray_stage``; and the process CPU seconds a frame on all threads (``frame_cpu_s``), the
    cores the frames had on average (``frame_cores_used``) and the CPU over the rays
    (``frame_cpu_over_rays``): divided by the cores, the least ``frame_over_rays`` the work allows; and the
    IF synthesis's transforms a frame (finufft's ``setpts`` and ``execute``, ``frame_transforms_s``) and
    those over the rays (``frame_transforms_over_rays``)."""
    from flightsim.runner import Simulation
    from flightsim.scenario import load_scenario

    path = Path(__file__).resolve().parents[1] / "scenarios" / "earth_landing_urban.toml"
    if not path.exists():
        raise FileNotFoundError(f"{path.name}: the shipped scenario is not next to the package")
    sim = Simulation(load_scenario(path))
    timed = _TimedCaster(sim.caster)
    sim.caster = timed
    truth = _TimedCaster(sim.scene._caster, active=False)
    sim.scene.__dict__["_caster"] = truth  # the truth queries' caster (a cached property of the scene)
    radar_frame = sim._radar_frame

    def timed_frame(*args, **kwargs):
        truth.active = transforms.active = True
        try:
            return radar_frame(*args, **kwargs)
        finally:
            truth.active = transforms.active = False

    sim._radar_frame = timed_frame
    # the synthesis's transforms (finufft's setpts and execute) inside the radar frame: the paths' points and
    # Taylor terms at the library's cost per point and term, which hardly depends on the tolerance
    # (docs/performance.md)
    import radar.synthesis as synthesis

    transforms = _Clock()
    untimed_plan = synthesis._nufft_plan
    synthesis._nufft_plan = lambda *args: _TimedPlan(untimed_plan(*args), transforms)
    # the ray stage as a whole (radar.propagation.propagate: its rays and the bookkeeping that turns the
    # hits into paths), the stage ray_efficiency measures; the runner looks it up at every frame
    import radar.propagation as propagation

    # each ray-stage call's time and the ray seconds inside it, timed where the stage runs (a worker process
    # or thread, or here when serial) and handed back with the frame's paths, in frame order: frame j's is
    # stages[j], whatever the worker does after the last frame
    calls: list[tuple[float, float]] = []  # in the process that runs the ray stage
    stages: list[tuple[float, float]] = []  # here
    untimed = propagation.propagate

    def timed_propagate(*args, **kwargs):
        t, r = time.perf_counter(), timed.thread_seconds
        try:
            return untimed(*args, **kwargs)
        finally:
            calls.append((time.perf_counter() - t, timed.thread_seconds - r))

    # with the worker process's CPU clock, so the frames' CPU holds the child's share
    sim._stage_probe = lambda: (*calls[-1], time.process_time(), os.getpid())
    sim._stage_sink = stages.append
    limit = 5 if quick else None
    frames = sim.frames()
    propagation.propagate = timed_propagate
    # frames, wall and ray seconds of the descent's upper and lower half (AGL above and below half the first
    # frame's)
    halves = {"upper": [0, 0.0, 0.0], "lower": [0, 0.0, 0.0]}
    agls, truth_s = [], []
    try:
        next(frames)  # warm-up (frame 0): the first frame builds the beam rays and the BVHs
        truth.seconds = transforms.seconds = 0.0
        t0, cpu0 = time.perf_counter(), time.process_time()
        first = last = None
        n = 0
        t_frame = t0
        walls = []
        for f in frames:
            n += 1
            first = f.estimates["sim_time_s"] if first is None else first
            last = f.estimates["sim_time_s"]
            agls.append(float(f.estimates.get("agl_true_m", math.nan)))
            now = time.perf_counter()
            walls.append(now - t_frame)
            truth_s.append(truth.seconds)
            t_frame = now
            if limit is not None and n >= limit:
                break
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    finally:
        propagation.propagate = untimed
        synthesis._nufft_plan = untimed_plan
        frames.close()
    frame_calls = stages[1:n + 1]  # frames 1..n (0 was the warm-up)
    if stages and stages[0][3] != os.getpid():  # the ray stages ran in a child: its CPU from frame 1 to n
        cpu += frame_calls[-1][2] - stages[0][2]
    stage = sum(c[0] for c in frame_calls)
    truth_per = np.diff(np.concatenate([[0.0], truth_s]))
    ray_per = np.array([c[1] for c in frame_calls]) + truth_per
    top = agls[0]
    for j in range(n):
        part = halves["lower" if agls[j] < 0.5 * top else "upper"]
        part[0] += 1
        part[1] += walls[j]
        part[2] += ray_per[j]
    sim_span = (last - first) + 1.0 / sim.cfg.radar.frame_rate_hz
    rays = float(np.sum(ray_per))
    out = {"frame_s": wall / n, "frame_ray_s": rays / n, "frame_truth_ray_s": truth.seconds / n,
           "frame_over_rays": wall / max(rays, 1e-12), "realtime_factor": sim_span / wall,
           "frame_ray_stage_s": stage / n, "frame_over_ray_stage": wall / max(stage, 1e-12),
           "frame_count": n, "frame_sim_s": sim_span, "frame_pipelined": bool(sim._pipelined()),
           "frame_ray_stage_worker": sim.ray_stage_worker or "serial",
           # the CPU the frames took on all threads, and the cores they had on average: the pipelined ratio
           # above depends on how much of the second core the machine gives; frame_cpu_over_rays / cores
           # is the least frame_over_rays could be with every core busy all the time
           "frame_cpu_s": cpu / n, "frame_cores_used": cpu / wall, "frame_cpu_over_rays": cpu / max(rays, 1e-12),
           # the IF synthesis's transforms alone, against the same rays
           "frame_transforms_s": transforms.seconds / n,
           "frame_transforms_over_rays": transforms.seconds / max(rays, 1e-12)}
    for name, (k, w, r) in halves.items():
        if k:
            out[f"frame_{name}_half_s"] = w / k
            out[f"frame_{name}_half_over_rays"] = w / max(r, 1e-12)
    return out | {
        "frame_rate_hz": sim.cfg.radar.frame_rate_hz, "frame_beam_rays": int(sim.settings.n_rays),
        "frame_elements": int(sim.front.n_elements)}


@stage("peer")
def _peer(quick: bool) -> dict:
    """Sionna RT side by side, when the optional extra is installed (:mod:`flightsim.bench_peer`)."""
    from flightsim.bench_peer import peer_stage

    return peer_stage(quick)


def _versions() -> dict:
    import importlib.metadata as md

    out = {"python": platform.python_version()}
    for dist in ("numpy", "scipy", "finufft", "jsbsim", "trimesh", "embreex", "python-fcl", "rerun-sdk", "dask"):
        try:
            out[dist] = md.version(dist)
        except md.PackageNotFoundError:
            out[dist] = None
    return out


def run_benchmarks(quick: bool = False, progress: Callable[[str], None] | None = None) -> dict:
    """Run every stage; returns the JSON object of ``flightsim bench --json``."""
    result: dict = {"quick": quick, "cores": os.cpu_count(), "versions": _versions(), "stages": {}}
    for name, func in _STAGES:
        if progress:
            progress(name)
        t0 = time.perf_counter()
        try:
            figures = func(quick)
            result.update(figures)
            result["stages"][name] = {"status": "ok", "seconds": time.perf_counter() - t0}
        except Exception as err:  # a failing stage is reported, the others still run
            result["stages"][name] = {"status": "error", "error": f"{type(err).__name__}: {err}"}
    result["goals"] = [
        {"key": g.key, "goal": f"{g.op} {g.bound:g}", "value": result.get(g.key), "pass": g.check(result.get(g.key))}
        for g in GOALS
    ]
    return result


def format_report(result: dict) -> str:
    lines = [f"flightsim bench ({'quick' if result['quick'] else 'full'}), {result['cores']} cores"]
    skip = {"quick", "cores", "versions", "stages", "goals"}
    for key, value in result.items():
        if key in skip:
            continue
        lines.append(f"  {key:32s} {value:.4g}" if isinstance(value, float) else f"  {key:32s} {value}")
    for name, s in result["stages"].items():
        if s["status"] != "ok":
            lines.append(f"  stage {name}: {s['error']}")
    lines.append("goals:")
    for g in result["goals"]:
        verdict = {True: "pass", False: "fall-short", None: "not measured"}[g["pass"]]
        value = "-" if g["value"] is None else f"{g['value']:.4g}"
        lines.append(f"  {verdict:12s} {g['key']} = {value} (goal {g['goal']})")
    return "\n".join(lines)

