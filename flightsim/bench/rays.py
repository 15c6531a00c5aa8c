"""Benchmark helpers (for ``flightsim bench``): raw Embree first-hit rays per second on a reference scene,
and the load time of a large generated scene. :func:`ray_stage_benchmark` measures raw Embree and the
propagation stage (a frame built by the radar side, e.g. :func:`flightsim.bench.kernels.benchmark_frame`) on the same
scene in one run, back to back, so ray_efficiency = stage / raw holds on a shared machine.
"""

from __future__ import annotations

import time

import numpy as np

from terrain import generators as g
from terrain.rays import RayCaster
from terrain.scene import Scene


def reference_scene(seed: int = 0, size_m: float = 1000.0, pixel_m: float = 4.0) -> Scene:
    """The benchmark scene: a fractal height field (1 m RMS) with city blocks on it."""
    rng = np.random.default_rng(seed)
    ground = g.fractal_heightfield(rng, size_m, pixel_m, hurst=0.8, rms_height_m=1.0)
    s = Scene(seed=seed)
    s.add("ground", ground.to_mesh(), "medium_dry_ground")
    s.add("city", g.city_blocks(rng, 0.8 * size_m, ground=ground), "concrete")
    return s


def reference_rays(n: int, seed: int = 0, size_m: float = 1000.0) -> tuple[np.ndarray, np.ndarray]:
    """n incoherent rays over the reference scene: origins 5-150 m up, directions in the lower hemisphere."""
    rng = np.random.default_rng(seed)
    half = 0.4 * size_m
    o = np.column_stack([rng.uniform(-half, half, n), rng.uniform(-half, half, n), rng.uniform(5.0, 150.0, n)])
    d = rng.normal(size=(n, 3))
    d[:, 2] = -np.abs(d[:, 2])
    d /= np.linalg.norm(d, axis=1)[:, None]
    return o, d


def raw_embree_rays_per_second(caster: RayCaster, n_rays: int = 200_000, repeats: int = 3, seed: int = 0) -> float:
    """First-hit rays per second of Embree itself (no float64 refinement), best of ``repeats``."""
    if caster.backend != "embree":
        raise ValueError("caster: raw Embree throughput needs the embree backend")
    o, d = reference_rays(n_rays, seed, float(np.max(caster.bounds[1, :2] - caster.bounds[0, :2])))
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        caster._embree.run(o, d)
        best = min(best, time.perf_counter() - t0)
    return n_rays / best


def refined_rays_per_second(caster: RayCaster, n_rays: int = 200_000, repeats: int = 3, seed: int = 0) -> float:
    """First-hit rays per second of :meth:`RayCaster.cast` (Embree plus float64 refinement), best of repeats."""
    o, d = reference_rays(n_rays, seed, float(np.max(caster.bounds[1, :2] - caster.bounds[0, :2])))
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        caster.cast(o, d)
        best = min(best, time.perf_counter() - t0)
    return n_rays / best


def heightfield_city_load_seconds(n: int = 512, pixel_m: float = 2.0, n_buildings: int = 100, seed: int = 0
                                  ) -> dict:
    """Time to build a scene of an n x n fractal height field and about ``n_buildings`` buildings, and to
    make it ray-castable (Embree BVH) and collidable (FCL BVH). Returns seconds per step and the total."""
    from terrain.collision import CollisionWorld

    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    size = (n - 1) * pixel_m
    ground = g.fractal_heightfield(rng, size, pixel_m, hurst=0.8, rms_height_m=2.0)
    side = int(np.ceil(np.sqrt(n_buildings / 4)))  # 4 lots per block
    pitch = 0.85 * size / (side + 0.5)
    city = g.city_blocks(rng, (side + 0.5) * pitch, block_m=0.8 * pitch, street_m=0.2 * pitch, occupancy=1.0,
                         ground=ground)
    s = Scene(seed=seed)
    s.add("ground", ground.to_mesh(), "medium_dry_ground")
    s.add("city", city, "concrete")
    t1 = time.perf_counter()
    RayCaster(s).cast(np.array([[0.0, 0.0, 500.0]]), np.array([[0.0, 0.0, -1.0]]))
    t2 = time.perf_counter()
    CollisionWorld(s)._scene  # noqa: B018 - builds the FCL BVH
    t3 = time.perf_counter()
    return {"generate_s": t1 - t0, "embree_bvh_s": t2 - t1, "fcl_bvh_s": t3 - t2, "total_s": t3 - t0,
            "triangles": s.n_triangles, "buildings": len(city.faces) // 12}


def _embree_prepared(caster: RayCaster, n_rays: int, seed: int):
    """Reference rays already in Embree's float32 frame (so the timing is Embree's own work only)."""
    o, d = reference_rays(n_rays, seed, float(np.max(caster.bounds[1, :2] - caster.bounds[0, :2])))
    wrap = caster._embree
    return (((o - wrap.origin) * wrap.scale).astype(np.float32), d.astype(np.float32))


def ray_stage_benchmark(make_stage, quick: bool = False, seed: int = 0, repeats: int | None = None,
                        load: bool = True) -> dict:
    """Raw Embree and the propagation stage on the reference scene, measured in one run.

    Parameters
    ----------
    make_stage : callable (scene, caster) -> (frame, n_elements)
        Builds one propagation frame on the scene (the radar side supplies it, e.g.
        ``flightsim.bench.kernels.benchmark_frame``); ``frame()`` runs it and returns the rays it handed to the
        scene (beam, checks, multipath and occlusion rays).
    quick : bool
        Fewer repeats, fewer raw rays, and one load of the large scene instead of three.
    repeats : int, optional
        Timed repetitions (after one warm-up of each); default 3 quick, 7 full.
    load : bool
        Also time the 512 x 512 height field with 100 buildings (:func:`heightfield_city_load_seconds`).

    Returns
    -------
    dict with ``raw_embree_rays_per_s`` (first-hit rays per second of Embree's own call on float32 rays
    already in its frame, median), ``propagation_rays_per_s`` (rays per frame / frame time, median),
    ``ray_efficiency`` (median over the repeats of stage / raw, each pair taken back to back, each timed
    run right after an untimed run of the same work),
    ``rays_per_frame``, ``n_elements``, ``heightfield_city_load_s`` (median total) and the medians' inputs.
    """
    import statistics

    repeats = repeats or (3 if quick else 7)
    scene = reference_scene(seed)
    caster = RayCaster(scene)
    frame, n_elements = make_stage(scene, caster)
    o32, d32 = _embree_prepared(caster, 50_000 if quick else 200_000, seed)
    run = caster._embree.scene.run
    run(o32, d32)  # warm-up
    rays = int(frame())
    raw, stage, ratio, frame_s = [], [], [], []
    for _ in range(repeats):
        # each timed run right after an untimed run of the same work (its own warm-up), raw and stage
        # back to back so that both see the same machine load
        run(o32, d32)
        t0 = time.perf_counter()
        run(o32, d32)
        t1 = time.perf_counter()
        frame()
        t2 = time.perf_counter()
        n = int(frame())
        t3 = time.perf_counter()
        if n != rays:
            raise RuntimeError("frame: ray count changed between repeats of the same frame")
        raw.append(len(o32) / (t1 - t0))
        stage.append(rays / (t3 - t2))
        ratio.append(stage[-1] / raw[-1])
        frame_s.append(t3 - t2)
    out = {"raw_embree_rays_per_s": statistics.median(raw), "propagation_rays_per_s": statistics.median(stage),
           "ray_efficiency": statistics.median(ratio), "rays_per_frame": rays, "n_elements": int(n_elements),
           "propagation_frame_s": statistics.median(frame_s), "reference_triangles": scene.n_triangles}
    if load:
        loads = [heightfield_city_load_seconds()["total_s"] for _ in range(1 if quick else 3)]
        out["heightfield_city_load_s"] = statistics.median(loads)
    return out
