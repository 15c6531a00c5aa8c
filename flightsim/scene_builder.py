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
from flightsim.planned_track import dem_window, scene_frame_of
from flightsim.scenario.schema import BUILDING_LAYERS, ScenarioConfig
from radar.errors import ConfigError
from terrain import generators as gen
from terrain import loaders
from terrain.errors import TerrainError
from terrain.materials import material
from terrain.scene import Scene


@dataclass
class LayerContext:
    """What a layer builder may use: the random stream, the scenario's folder, and the ground height field
    the last ground layer made (city blocks stand on it)."""

    rng: np.random.Generator
    base_dir: Path
    ground_hf: object = None
    cfg: ScenarioConfig | None = None  # the scenario (the georeferenced layers read its origin and plan)
    index: int = 0  # the layer's place in terrain.layers
    dems: dict = None  # layer name -> terrain.dem.DemPatch of the dem layers built so far
    ground: list = None  # the meshes of the ground layers built so far (footprints stand on them)
    lattice: object = None  # the tileable generator of the last streamed ground layer (streamed objects stand on it)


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


def _rocks(layer, ctx):
    if ctx.ground_hf is None:
        raise TerrainError("rocks: they stand on a height field layer listed before them (fractal, craters, "
                           "heightfield_file)")
    hf = ctx.ground_hf
    ny, nx = hf.z.shape
    count = int(round(layer.density_per_km2 * (nx - 1) * (ny - 1) * hf.pixel_m**2 / 1e6))
    return gen.rocks(ctx.rng, hf, count, layer.cumulative_fraction_k, layer.d_min_m, layer.d_max_m)


def _boxes(layer, ctx):
    b = layer.boxes
    return gen.boxes(np.array([x.center_m for x in b]), np.array([x.size_m for x in b]),
                     np.array([x.base_m for x in b]), np.array([x.height_m - x.base_m for x in b]))


def _wall(layer, ctx):
    return gen.vertical_wall(layer.start_m, layer.end_m, layer.height_m, layer.base_m, layer.thickness_m)


def _dem(layer, ctx):
    from terrain.dem import load_dem

    cfg = ctx.cfg
    frame = scene_frame_of(cfg)
    try:
        patch = load_dem(ctx.base_dir / layer.path, cfg.simulation.planet, frame.ecef_to_enu, frame.enu_to_ecef,
                         dem_window(layer, cfg), layer.vertical_datum, layer.datum_height_m, layer.z_scale,
                         layer.band)
    except TerrainError as err:
        raise UserError(f"terrain.layers.{ctx.index} ({layer.name or 'dem'}): {err}") from None
    ctx.dems[layer.name or f"dem_{ctx.index}"] = patch
    return patch.mesh


def _footprints(layer, ctx):
    from terrain.footprints import extrude, project_rings, read_geojson

    cfg = ctx.cfg
    planet = cfg.simulation.planet
    where = f"terrain.layers.{ctx.index} ({layer.name or 'footprints'})"
    if layer.crs is None and planet != "earth":
        raise UserError(f"{where}: crs: required on {planet} (a GeoJSON file without one is WGS84 longitude and "
                        "latitude)")
    if not ctx.ground:
        raise UserError(f"{where}: footprints stand on a ground layer listed before them")
    ground = Scene(seed=0)
    for k, mesh in enumerate(ctx.ground):
        ground.add(f"ground_{k}", mesh, "medium_dry_ground")
    path = ctx.base_dir / layer.path
    try:
        rings, heights = read_geojson(path, layer.height_property, layer.default_height_m)
        xy = project_rings(rings, layer.crs or "EPSG:4326", planet, scene_frame_of(cfg).ecef_to_enu, path)
        return extrude(xy, heights, ground.terrain_height, layer.sink_m, path)
    except TerrainError as err:
        raise UserError(f"{where}: {err}") from None


#: Seconds of flight ahead of the aircraft whose footprint a streamed layer's tiles cover.
LOOKAHEAD_S = 5.0


def footprint_points(position_enu_m, velocity_enu_m_s) -> np.ndarray:
    """(2, 2) scene (x, y): where the aircraft is and where it will be LOOKAHEAD_S on."""
    p = np.asarray(position_enu_m, float)[:2]
    return np.stack([p, p + LOOKAHEAD_S * np.asarray(velocity_enu_m_s, float)[:2]])


def tile_stream(layer, cfg: ScenarioConfig, index: int, ground=None):
    """The terrain.tiles.TileStream of a layer with ``tile_m``: the tileable generator of its fields, seeded with
    the scenario's seed and the layer's index; rocks and city blocks (terrain.tiled_objects) stand on ``ground``
    (the last streamed ground layer's terrain.tiles.LatticeTerrain, a HeightField, or None: flat at 0 m)."""
    from terrain.tiled_objects import CityTiling, RockTiling
    from terrain.tiles import CraterSpec, LatticeTerrain, TileStream, Tiling

    seed = int(np.random.SeedSequence([cfg.simulation.seed, index]).generate_state(1)[0])
    if layer.type == "rocks":
        tiling = RockTiling(seed, layer.tile_m, layer.density_per_km2, layer.cumulative_fraction_k, layer.d_min_m,
                            layer.d_max_m, ground)
        return TileStream(tiling, radius_m=layer.tile_m / 2)
    if layer.type == "city_blocks":
        tiling = CityTiling(seed, layer.tile_m, layer.block_m, layer.street_m, layer.lots_per_side, layer.fill,
                            layer.height_median_m, layer.height_sigma, layer.max_height_m, layer.occupancy,
                            tuple(layer.center_m), ground)
        return TileStream(tiling, radius_m=layer.tile_m / 2)
    n = layer.tile_m / layer.pixel_m
    if abs(n - round(n)) > 1e-9 * n or round(n) < 1:
        raise UserError(f"terrain.layers.{index}.tile_m: {layer.tile_m} m is not a whole number of pixels of "
                        f"{layer.pixel_m} m")
    if layer.type == "craters":
        craters = CraterSpec(layer.d_min_m, layer.d_max_m, layer.density_per_km2, layer.slope, layer.depth_ratio,
                             layer.rim_ratio)
        terrain = LatticeTerrain(seed, layer.pixel_m, 0.0, layer.base_rms_height_m, 0.8, craters=craters)
    else:
        terrain = LatticeTerrain(seed, layer.pixel_m, layer.height_m, layer.rms_height_m, layer.hurst)
    return TileStream(Tiling(terrain, int(round(n))), radius_m=layer.tile_m / 2)


def dem_stream(layer, cfg: ScenarioConfig, index: int, base_dir: Path):
    """The terrain.tiles.TileStream of a dem layer with ``tile_px``: blocks of the raster read on demand (the file
    stays open for the run), kept within half a block of the aircraft's predicted footprint."""
    from terrain.dem import DemSource, DemTiling
    from terrain.tiles import TileStream

    frame = scene_frame_of(cfg)
    where = f"terrain.layers.{index} ({layer.name or 'dem'})"
    try:
        src = DemSource(base_dir / layer.path, cfg.simulation.planet, frame.ecef_to_enu, frame.enu_to_ecef,
                        layer.vertical_datum, layer.datum_height_m, layer.z_scale, layer.band)
        c, r = (int(v) for v in np.clip(np.floor(src.pixel_of([[0.0, 0.0]])[0]), 0, [src.width - 2, src.height - 2]))
        probe = src.read(c, r, c + 2, r + 2)
    except TerrainError as err:
        raise UserError(f"{where}: {err}") from None
    pixel_m = probe.pixel_m if probe is not None else 1.0
    return TileStream(DemTiling(src, layer.tile_px), radius_m=layer.tile_px * pixel_m / 2)


def _initial_footprint(cfg: ScenarioConfig) -> np.ndarray:
    i = cfg.aircraft.initial
    if i is None:
        return np.zeros((1, 2))
    h = math.radians(i.heading_deg)
    return footprint_points(i.position_enu_m, (i.airspeed_m_s * math.sin(h), i.airspeed_m_s * math.cos(h)))


#: layer type -> builder ``(layer, LayerContext) -> trimesh.Trimesh``
LAYER_BUILDERS = {
    "flat": _flat, "tilted": _tilted, "fractal": _fractal, "craters": _craters,
    "heightfield_file": _heightfield_file, "mesh_file": _mesh_file, "city_blocks": _city_blocks,
    "boxes": _boxes, "wall": _wall, "dem": _dem, "footprints": _footprints, "rocks": _rocks,
}


def build_scene(cfg: ScenarioConfig, rng: np.random.Generator, base_dir: Path, source: str = "<scenario>"):
    """The terrain Scene of ``[terrain]`` and the names of its building objects. An error of a generator, loader
    or material is a UserError naming ``source`` (the scenario file) and the layer's or material's field path."""
    t = cfg.terrain
    scene = Scene(seed=cfg.simulation.seed, ray_backend=t.ray_backend)
    mats = {}
    for name, m in t.materials.items():
        changes = {k: v for k, v in (("backscatter", m.backscatter), ("near_nadir", m.near_nadir),
                                     ("target_class", m.target_class), ("rms_height_m", m.rms_height_m),
                                     ("texture_shape", m.texture_shape), ("texture_cell_m", m.texture_cell_m),
                                     ("correlation_time_s", m.correlation_time_s))
                   if v is not None}
        try:
            mats[name] = material(m.base).with_(name=name, **changes)
        except (TerrainError, ConfigError) as err:
            raise UserError(f"{source}: terrain.materials.{name}: {err}") from None
    ctx = LayerContext(rng, base_dir, cfg=cfg, dems={}, ground=[])
    buildings = []
    for i, layer in enumerate(t.layers):
        ctx.index = i
        if layer.type in BUILDING_LAYERS and not t.include_buildings:
            continue
        name = layer.name or f"{layer.type}_{i}"
        mars = cfg.simulation.planet == "mars"
        default_mat = "concrete" if layer.type in BUILDING_LAYERS else (
            ("mars_rock" if mars else "very_dry_ground") if layer.type == "rocks" else (
                "mars_regolith" if mars else "medium_dry_ground"))
        mat_name = layer.material or default_mat
        build = LAYER_BUILDERS.get(layer.type)
        if build is None:  # pragma: no cover - the schema lists every type
            raise UserError(f"terrain.layers.{i}.type: unknown layer {layer.type!r}")
        if getattr(layer, "tile_m", None) is not None or getattr(layer, "tile_px", None) is not None:
            if layer.type in ("rocks", "city_blocks") and ctx.lattice == "dem":
                raise UserError(f"{source}: terrain.layers.{i} ({name}): tile_m: streamed {layer.type} stand on a "
                                "streamed fractal or craters layer, not on a streamed dem")
            try:
                stream = (dem_stream(layer, cfg, i, base_dir) if layer.type == "dem" else
                          tile_stream(layer, cfg, i, ctx.lattice if ctx.lattice is not None else ctx.ground_hf))
                scene.stream(name, stream, mats.get(mat_name, mat_name), _initial_footprint(cfg))
            except (TerrainError, ConfigError) as err:
                raise UserError(f"{source}: terrain.layers.{i} ({name}): {' '.join(str(err).split())}") from None
            if layer.type in BUILDING_LAYERS:
                buildings.append(name)
            elif not stream.objects:
                ctx.ground.append(scene.objects[-1].mesh)  # footprints stand on the first tiles
                ctx.lattice = "dem" if layer.type == "dem" else stream.tiling.terrain
            continue
        try:
            mesh = build(layer, ctx)
            scene.add(name, mesh, mats.get(mat_name, mat_name))
        except (TerrainError, ConfigError) as err:
            raise UserError(f"{source}: terrain.layers.{i}: {' '.join(str(err).split())}") from None
        if layer.type not in (*BUILDING_LAYERS, "rocks") and not (layer.type == "mesh_file" and layer.building):
            ctx.ground.append(mesh)
        if layer.type in BUILDING_LAYERS or (layer.type == "mesh_file" and layer.building):
            buildings.append(name)
    _check_landing_over_data(cfg, ctx.dems)
    return scene, tuple(buildings)


def _check_landing_over_data(cfg: ScenarioConfig, dems: dict) -> None:
    """A plan that ends over a dem layer's no-data hole is refused before the run, naming the layer."""
    if not dems or cfg.aircraft.initial is None:
        return
    from flightsim.flying import planned_landing_point

    point = planned_landing_point(build_plan(cfg), cfg.aircraft.initial.position_enu_m)
    if point is None:
        return
    for i, layer in enumerate(cfg.terrain.layers):
        patch = dems.get(layer.name or f"dem_{i}")
        if patch is None:
            continue
        xy = np.asarray(point, float)[None]
        if patch.covers(xy)[0] and not patch.has_data(xy)[0]:
            raise UserError(f"terrain.layers.{i} ({layer.name or 'dem'}): the plan descends to ({point[0]:.1f}, "
                            f"{point[1]:.1f}) m over a no-data hole of {layer.path}")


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
