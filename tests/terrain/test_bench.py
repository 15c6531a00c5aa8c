"""Benchmark helpers run and report sane numbers (the benchmark itself is not a test)."""

import numpy as np

from terrain.bench import (
    heightfield_city_load_seconds,
    raw_embree_rays_per_second,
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
