"""The memory a run of a scenario needs, estimated before the run from its sizes, and refused with the number when
it is more than the machine has.

The estimate has three parts (bytes), each a count times a cost measured on this code (tracemalloc peaks of a
frame of the earth quad over flat ground at 4.3 GHz, rounded up):

- the rays: ``n_rays`` x (1 + M) elements x ``max_bounces`` x 300 B, the traced rays and the paths of every
  element (4096 rays, 10 elements, 2 bounces: about 30 MB a frame; 65536 rays: 350 MB);
- the IF cube: the beat samples of every element and ramp (16 B each, complex), their range spectra
  (``oversample`` times as many), and with an array the per-bin covariances of the direction finding
  (bins x M^2 x 16 B; a 6 x 6 array: 270 MB);
- the meshes: 600 B a triangle (the trimesh arrays and the ray caster's tree; a 1 km fractal at 2 m: 500 000
  triangles, 300 MB), a generated layer's triangles from its size and pixel, a ``.npy`` height field's from its
  shape, another loaded file's from 20 times its size.

The machine's memory is the physical memory, or the control group's limit when lower.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from flightsim.errors import UserError

RAY_BYTES = 300
SAMPLE_BYTES = 16
TRIANGLE_BYTES = 600
LOADED_FILE_FACTOR = 20


def machine_memory_bytes() -> int | None:
    """The memory this process may use: the physical memory, or the control group's limit when lower; None
    when unknown."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        total = None
    for limit_file in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = Path(limit_file).read_text().strip()
        except OSError:
            continue
        if text.isdigit():
            limit = int(text)
            total = limit if total is None else min(total, limit)
            break
    return total


def _size_xy(size_m) -> tuple[float, float]:
    return (size_m, size_m) if isinstance(size_m, int | float) else (size_m[0], size_m[1])


def _layer_triangles(layer, base_dir: Path) -> float:
    """About how many triangles a layer's mesh has."""
    t = layer.type
    if t in ("fractal", "craters") or (t in ("flat", "tilted") and layer.pixel_m is not None):
        sx, sy = _size_xy(layer.size_m)
        return 2.0 * (sx / layer.pixel_m + 1) * (sy / layer.pixel_m + 1)
    if t == "city_blocks":
        sx, sy = _size_xy(layer.size_m)
        blocks = (sx / (layer.block_m + layer.street_m) + 1) * (sy / (layer.block_m + layer.street_m) + 1)
        return 12.0 * blocks * layer.lots_per_side**2
    if t == "boxes":
        return 12.0 * len(layer.boxes)
    if t in ("heightfield_file", "mesh_file"):
        path = Path(base_dir) / layer.path
        if path.suffix.lower() == ".npy":
            try:
                import numpy as np

                shape = np.load(path, mmap_mode="r").shape
                return 2.0 * math.prod(shape)
            except Exception:  # an unreadable array is the loader's error, when the scene is built
                return 0.0
        try:
            return LOADED_FILE_FACTOR * path.stat().st_size / TRIANGLE_BYTES
        except OSError:
            return 0.0
    return 2.0  # one quad


def estimate_memory(cfg, setup, base_dir: Path = Path(".")) -> dict[str, float]:
    """The bytes a run needs: ``{"rays", "if_cube", "meshes", "total"}`` (see the module docstring). ``setup`` is
    the run's radar (flightsim.radar_setup.RadarSetup)."""
    p = cfg.processing
    n_elements = 1 + (setup.array.n_elements if setup.array is not None else 0)
    rays = float(p.n_rays) * n_elements * p.max_bounces * RAY_BYTES
    samples = max(m.fmcw.n_samples for m in setup.modes)
    per_element = setup.ramps * samples * SAMPLE_BYTES
    cube = n_elements * per_element * (1 + p.oversample)
    m = n_elements - 1
    if m > 1:
        cube += setup.ramps * samples * p.oversample * m * m * SAMPLE_BYTES
    include = cfg.terrain.include_buildings
    triangles = sum(_layer_triangles(layer, base_dir) for layer in cfg.terrain.layers
                    if include or layer.type not in ("city_blocks", "boxes", "wall"))
    meshes = triangles * TRIANGLE_BYTES
    return {"rays": rays, "if_cube": cube, "meshes": meshes, "total": rays + cube + meshes}


def _gb(x: float) -> str:
    return f"{x / 1e9:.3g} GB"


def check_memory(cfg, setup, src: str, base_dir: Path = Path("."), available: int | None = None) -> dict:
    """Refuse a scenario whose run needs more memory than the machine has (``available`` bytes, default
    :func:`machine_memory_bytes`), naming the estimate, its largest part and the field that sets it."""
    need = estimate_memory(cfg, setup, base_dir)
    have = machine_memory_bytes() if available is None else available
    if have is None or need["total"] <= have:
        return need
    part = max(("rays", "if_cube", "meshes"), key=need.get)
    field = {"rays": f"processing.n_rays = {cfg.processing.n_rays}",
             "if_cube": "radar.samples_per_ramp, radar.array, processing.oversample",
             "meshes": "terrain.layers (size_m / pixel_m)"}[part]
    raise UserError(f"{src}: {field}: the run needs about {_gb(need['total'])} of memory ({part.replace('_', ' ')} "
                    f"{_gb(need[part])}), more than this machine's {_gb(have)}")
