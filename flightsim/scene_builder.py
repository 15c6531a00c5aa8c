"""The scene of a scenario's ``[terrain]`` (its layers, each a mesh with a material) and the flight plan of its
``[[aircraft.plan]]``.

:data:`LAYER_BUILDERS` maps a layer type to the function that makes its mesh, ``(layer, ctx) -> trimesh``;
the layers are built in file order from one random stream, so a scenario's seed fixes the scene. A new kind of
terrain is one builder and one schema entry (docs/architecture.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flightsim.errors import UserError
from flightsim.scenario.schema import BUILDING_LAYERS, ScenarioConfig
from terrain import generators as gen
from terrain import loaders
from terrain.materials import material
from terrain.scene import Scene


@dataclass
class LayerContext:
    """What a layer builder may use: the random stream, the scenario's folder, and the ground height field
    the last ground layer made (city blocks stand on it)."""

    rng: np.random.Generator
    base_dir: Path
    ground_hf: object = None


def _ground(ctx: LayerContext, hf):
    ctx.ground_hf = hf
    return hf.to_mesh()


def _flat(layer, ctx):
    return gen.flat_ground(layer.size_m, layer.height_m, layer.center_m, layer.pixel_m)


def _tilted(layer, ctx):
    return gen.tilted_plane(layer.size_m, math.radians(layer.slope_deg), math.radians(layer.aspect_deg),
                            layer.height_m, layer.center_m, layer.pixel_m)


def _fractal(layer, ctx):
    hf = gen.fractal_heightfield(ctx.rng, layer.size_m, layer.pixel_m, layer.hurst, layer.rms_height_m)
    if layer.height_m:
        hf = type(hf)(hf.z + layer.height_m, hf.origin, hf.pixel_m)
    return _ground(ctx, hf)


def _craters(layer, ctx):
    base = None
    if layer.base_rms_height_m > 0:
        base = gen.fractal_heightfield(ctx.rng, layer.size_m, layer.pixel_m, 0.8, layer.base_rms_height_m)
    return _ground(ctx, gen.crater_field(ctx.rng, layer.size_m, layer.pixel_m, layer.d_min_m, layer.d_max_m,
                                         layer.density_per_km2, layer.slope, layer.depth_ratio, layer.rim_ratio, base))


def _heightfield_file(layer, ctx):
    return _ground(ctx, loaders.load_heightfield(ctx.base_dir / layer.path, pixel_m=layer.pixel_m,
                                                 z_scale=layer.z_scale))


def _mesh_file(layer, ctx):
    return loaders.load_mesh(ctx.base_dir / layer.path)


def _city_blocks(layer, ctx):
    return gen.city_blocks(ctx.rng, layer.size_m, layer.block_m, layer.street_m, layer.lots_per_side, layer.fill,
                           layer.height_median_m, layer.height_sigma, layer.max_height_m, layer.occupancy,
                           ctx.ground_hf, layer.center_m)


def _boxes(layer, ctx):
    b = layer.boxes
    return gen.boxes(np.array([x.center_m for x in b]), np.array([x.size_m for x in b]),
                     np.array([x.base_m for x in b]), np.array([x.height_m - x.base_m for x in b]))


def _wall(layer, ctx):
    return gen.vertical_wall(layer.start_m, layer.end_m, layer.height_m, layer.base_m, layer.thickness_m)


#: layer type -> builder ``(layer, LayerContext) -> trimesh.Trimesh``
LAYER_BUILDERS = {
    "flat": _flat, "tilted": _tilted, "fractal": _fractal, "craters": _craters,
    "heightfield_file": _heightfield_file, "mesh_file": _mesh_file, "city_blocks": _city_blocks,
    "boxes": _boxes, "wall": _wall,
}


def build_scene(cfg: ScenarioConfig, rng: np.random.Generator, base_dir: Path):
    """The terrain Scene of ``[terrain]`` and the names of its building objects."""
    t = cfg.terrain
    scene = Scene(seed=cfg.simulation.seed, ray_backend=t.ray_backend)
    mats = {}
    for name, m in t.materials.items():
        changes = {k: v for k, v in (("backscatter", m.backscatter), ("near_nadir", m.near_nadir),
                                     ("target_class", m.target_class), ("rms_height_m", m.rms_height_m),
                                     ("texture_shape", m.texture_shape), ("texture_cell_m", m.texture_cell_m),
                                     ("correlation_time_s", m.correlation_time_s))
                   if v is not None}
        mats[name] = material(m.base).with_(name=name, **changes)
    ctx = LayerContext(rng, base_dir)
    buildings = []
    for i, layer in enumerate(t.layers):
        if layer.type in BUILDING_LAYERS and not t.include_buildings:
            continue
        name = layer.name or f"{layer.type}_{i}"
        default_mat = "concrete" if layer.type in BUILDING_LAYERS else (
            "mars_regolith" if cfg.simulation.planet == "mars" else "medium_dry_ground")
        mat_name = layer.material or default_mat
        build = LAYER_BUILDERS.get(layer.type)
        if build is None:  # pragma: no cover - the schema lists every type
            raise UserError(f"terrain.layers.{i}.type: unknown layer {layer.type!r}")
        scene.add(name, build(layer, ctx), mats.get(mat_name, mat_name))
        if layer.type in BUILDING_LAYERS or (layer.type == "mesh_file" and layer.building):
            buildings.append(name)
    return scene, tuple(buildings)


_SEGMENTS = {
    "cruise": "Cruise", "climb": "Climb", "glide": "Glide", "pitch_step": "PitchStep", "bank_step": "BankStep",
    "approach": "Approach", "hover": "Hover", "translate": "Translate", "vertical_descent": "VerticalDescent",
}


def _deg_to_rad_fields(d: dict) -> dict:
    out = {}
    for k, v in d.items():
        if k.endswith("_deg"):
            out[k[:-4] + "_rad"] = None if v is None else math.radians(v)
        else:
            out[k] = v
    return out


def build_plan(cfg: ScenarioConfig) -> list:
    """The fdm segments of ``[[aircraft.plan]]`` (degrees converted to radians)."""
    import flightsim.fdm as fdm

    plan = []
    for seg in cfg.aircraft.plan:
        kw = seg.model_dump()
        kind = kw.pop("type")
        plan.append(getattr(fdm, _SEGMENTS[kind])(**_deg_to_rad_fields(kw)))
    return plan
