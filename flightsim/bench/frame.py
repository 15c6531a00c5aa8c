"""The whole radar frame of the shipped urban landing, timed against its ray casting: frame_over_rays,
realtime_factor and the figures beside them."""

from __future__ import annotations

import contextlib
import math
import os
import time

import numpy as np

from flightsim.bench.timing import Clock, TimedCaster, TimedPlan


class _TruthCaster(TimedCaster):
    """The scene's caster, its rays timed on ``clock`` (the truth's, while a frame is processed)."""

    def __init__(self, caster, clock: Clock):
        super().__init__(caster)
        self._clock = clock

    def timed(self, func, *args, **kwargs):
        return self._clock.timed(func, *args, **kwargs)


def frame(quick: bool) -> dict:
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
    import radar.synthesis as synthesis
    from flightsim.pipeline import Probes
    from flightsim.runner import Simulation
    from flightsim.scenario import load_scenario
    from flightsim.shipped import scenario

    path = scenario("earth_landing_urban.toml")
    # the propagation's rays (timed always, in whichever process runs the ray stage), the truth's and the IF
    # synthesis's transforms (finufft's setpts and execute: the paths' points and Taylor terms at the library's
    # cost per point and term, which hardly depends on the tolerance, docs/performance.md) while a frame is
    # processed
    casters: list[TimedCaster] = []
    truth = Clock()
    transforms = Clock()

    def timed_caster(caster):
        casters.append(TimedCaster(caster))
        return casters[-1]

    # each ray-stage call's time and the ray seconds inside it, timed where the stage runs (a worker process
    # or thread, or here when serial) with that process's CPU clock, and handed back with the frame's paths in
    # frame order: frame j's is stages[j], whatever the worker does after the last frame
    def timed_stage(stage):
        def run(state):
            t, r = time.perf_counter(), casters[0].thread_seconds
            paths, _ = stage(state)
            return paths, (time.perf_counter() - t, casters[0].thread_seconds - r, time.process_time(), os.getpid())

        return run

    @contextlib.contextmanager
    def processing():
        truth.active = transforms.active = True
        try:
            yield
        finally:
            truth.active = transforms.active = False

    stages: list[tuple[float, float, float, int]] = []
    sim = Simulation(load_scenario(path), probes=Probes(ray_caster=timed_caster, ray_stage=timed_stage,
                                                        on_report=stages.append, around_processing=processing))
    sim.scene.wrap_caster(lambda caster: _TruthCaster(caster, truth))
    untimed_plan = synthesis._nufft_plan
    synthesis._nufft_plan = lambda *args: TimedPlan(untimed_plan(*args), transforms)
    limit = 5 if quick else None
    frames = sim.frames()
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
        "frame_rate_hz": sim.cfg.radar.frame_rate_hz, "frame_beam_rays": int(sim.setup.settings.n_rays),
        "frame_elements": int(sim.mode.front.n_elements)}
