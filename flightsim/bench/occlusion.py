"""``radar.occlusion = "array_hull"`` against ``"per_element"`` on the shipped urban landing's geometry: the
visibility of every (scatterer, element) pair, the occlusion rays and the paths of both, at heights along the
descent over the street (level, 2.5 m/s down). ``python -m flightsim.bench.occlusion [HEIGHT_M ...]``
prints a line a height and the totals (docs/performance.md)."""

from __future__ import annotations

import sys
import time
from dataclasses import replace

import numpy as np

from flightsim.allocator import frame_settings

HEIGHTS_M = (100.0, 80.0, 60.0, 45.0, 35.0, 25.0, 18.0, 12.0, 6.0, 3.0, 1.0)


@frame_settings()
def compare(heights_m=HEIGHTS_M, out=print) -> dict:
    """Both modes at each height: the pairs whose visibility differs, the occlusion rays, whether the paths
    are the same bit for bit, and the propagation time of each mode (summed)."""
    import radar.propagation.direct as direct
    from flightsim.runner import Simulation
    from flightsim.scenario import load_scenario
    from flightsim.shipped import scenario
    from radar.frames import body_to_scene
    from radar.propagation import Pose, propagate

    sim = Simulation(load_scenario(scenario("earth_landing_urban.toml")))
    s, mode = sim.setup, sim.mode
    seen: dict = {}
    original = direct.visible_pairs

    def spy(*args, **kwargs):
        seen[args[4]] = v = original(*args, **kwargs)
        return v

    totals = {"pairs": 0, "differing": 0, "rays_per_element": 0, "rays_array_hull": 0, "identical": True,
              "seconds_per_element": 0.0, "seconds_array_hull": 0.0}
    direct.visible_pairs = spy
    try:
        for h in heights_m:
            pose = Pose(np.array([0.3, -0.2, h + 0.1]), body_to_scene(0.01, -0.008, 0.0) @ s.r_mount,
                        np.array([0.0, 0.0, -2.5]))
            got = {}
            for m in ("per_element", "array_hull"):
                t0 = time.perf_counter()
                got[m] = propagate(s.caster, mode.materials, mode.front, pose, sim.scene.seed,
                                   replace(s.settings, occlusion=m), return_stats=True)
                totals[f"seconds_{m}"] += time.perf_counter() - t0
                totals[f"rays_{m}"] += got[m][1]["occlusion_rays"]
            a, b = seen["per_element"], seen["array_hull"]
            pa, pb = got["per_element"][0], got["array_hull"][0]
            same = pa.n_paths == pb.n_paths and all(np.array_equal(getattr(pa, k), getattr(pb, k)) for k in (
                "element", "delay_s", "delay_rate", "amplitude"))
            diff = int(np.sum(a != b))
            totals["pairs"] += a.size
            totals["differing"] += diff
            totals["identical"] &= same
            out(f"{h:5.0f} m: {a.size} pairs, {diff} differ; occlusion rays {got['per_element'][1]['occlusion_rays']}"
                f" -> {got['array_hull'][1]['occlusion_rays']}; {pa.n_paths} paths, the same bit for bit: {same}")
    finally:
        direct.visible_pairs = original
    out(f"total: {totals['differing']} of {totals['pairs']} pairs differ; occlusion rays "
        f"{totals['rays_per_element']} -> {totals['rays_array_hull']}; propagate {totals['seconds_per_element']:.2f}"
        f" s -> {totals['seconds_array_hull']:.2f} s")
    return totals


if __name__ == "__main__":
    compare(tuple(float(a) for a in sys.argv[1:]) or HEIGHTS_M)
