"""Benchmarks of the radar frame pipeline, taken as ratios in one run so they hold on a noisy machine
(``flightsim bench``; docs/performance.md gives the current figures).

Every stage is measured as the median of repeated runs after a warm-up. A stage is a function
``(quick: bool) -> dict`` in :data:`STAGES`; it returns its figures under their JSON keys. The goals are
checked at the end and printed as pass or fall-short lines. Modules: :mod:`~flightsim.bench.timing` (clocks),
:mod:`~flightsim.bench.stages` (the stages), :mod:`~flightsim.bench.frame` (the whole frame),
:mod:`~flightsim.bench.scaling` (cost against size), :mod:`~flightsim.bench.kernels`,
:mod:`~flightsim.bench.rays`, :mod:`~flightsim.bench.doa`, :mod:`~flightsim.bench.fdm`,
:mod:`~flightsim.bench.sweep` (each library's own benchmark), :mod:`~flightsim.bench.peer` (Sionna RT, and our
solve's growth with the rays), :mod:`~flightsim.bench.landing` (urban landings per hour through ``flightsim
sweep``).
"""

from __future__ import annotations

import math
import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass

from flightsim.bench import stages
from flightsim.bench.frame import frame
from flightsim.bench.scaling import format_scaling, scaling_tables
from flightsim.bench.timing import median_time

StageFunc = Callable[[bool], dict]
#: The stages in the order they run: (name, function).
STAGES: tuple[tuple[str, StageFunc], ...] = (
    ("rays", stages.rays), ("synthesis", stages.synthesis), ("telemetry", stages.telemetry),
    ("rerun", stages.rerun), ("doa", stages.doa), ("detection", stages.detection), ("fdm", stages.fdm),
    ("sweep", stages.sweep), ("frame", frame), ("peer", stages.peer), ("ray_scaling", stages.ray_scaling),
    ("landing", stages.landing),
)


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
    Goal("ray_scaling_4k_64k", "<=", 1.1, "our solve at 64 k beam rays at most 1.1 x 16 solves at 4 k (peer scene)"),
)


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
    for name, func in STAGES:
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
        if value is None:
            value = "not measured"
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


__all__ = ["GOALS", "STAGES", "Goal", "format_report", "format_scaling", "median_time", "run_benchmarks",
           "scaling_tables"]
