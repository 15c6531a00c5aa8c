"""Benchmark helpers run and report sane numbers (the benchmark itself is not a test)."""

import numpy as np

from flightsim.bench.rays import (
    heightfield_city_load_seconds,
    raw_embree_rays_per_second,
    ray_stage_benchmark,
    reference_scene,
    refined_rays_per_second,
)
from terrain.rays import RayCaster


def test_bench_helpers_small():
    s = reference_scene(size_m=200.0, pixel_m=10.0)
    rc = RayCaster(s)
    raw = raw_embree_rays_per_second(rc, n_rays=5000, repeats=1)
    refined = refined_rays_per_second(rc, n_rays=5000, repeats=1)
    assert raw > 1e4 and refined > 1e4
    r = heightfield_city_load_seconds(n=64, pixel_m=4.0, n_buildings=16)
    assert r["triangles"] == 2 * 63 * 63 + 12 * r["buildings"]
    assert r["buildings"] == 16
    assert np.isfinite(r["total_s"]) and r["total_s"] > 0


def test_ray_stage_benchmark_keys_and_counts():
    """The one-run ray benchmark reports every key, finite, and the frame's ray count is the stage's own."""
    import math

    from flightsim.bench.kernels import benchmark_frame
    from radar.propagation import PropagationSettings

    calls = []

    def make(scene, caster):
        frame, n_e = benchmark_frame(caster, scene.material_specs(), scene.seed, n_elements=4,
                                     settings=PropagationSettings(n_rays=256))
        calls.append(n_e)
        return frame, n_e

    r = ray_stage_benchmark(make, quick=True, repeats=1, load=False)
    for key in ("raw_embree_rays_per_s", "propagation_rays_per_s", "ray_efficiency", "rays_per_frame"):
        assert math.isfinite(r[key]) and r[key] > 0
    assert r["n_elements"] == 4 and calls == [4]
    assert r["rays_per_frame"] > 256  # beam rays plus checks and occlusion rays
    assert r["ray_efficiency"] == r["propagation_rays_per_s"] / r["raw_embree_rays_per_s"]
