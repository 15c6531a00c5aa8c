"""How a frame's cost grows with the beam's rays, the receive elements and the samples per ramp
(``flightsim bench --scaling``)."""

from __future__ import annotations

from flightsim.allocator import frame_settings
from flightsim.bench.timing import median_time


@frame_settings()  # as a run's frames: freed memory kept, one BLAS thread
def scaling_tables(quick: bool = False) -> dict[str, list[dict]]:
    """A frame's cost against beam ray count, element count and samples per ramp (median times).

    - propagation on the reference city scene (landing radar, 60 m up) against the beam ray count (8
      elements) and against the element count (the default ray count);
    - beat synthesis (fast) plus the range FFT of 8 elements against samples per ramp, 1 250 paths an
      element.
    """
    from flightsim.bench.kernels import benchmark_frame, benchmark_synthesis
    from flightsim.bench.rays import reference_scene
    from radar.propagation import PropagationSettings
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
