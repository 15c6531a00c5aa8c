"""Objects in tiles: rocks and city blocks made tile by tile around the aircraft (terrain.tiles.TileStream), each
tile's objects drawn from the seed and the tile's index alone.

An object belongs to the tile that holds its centre (tile (a, b) holds a tile_m <= x < (a + 1) tile_m and the same
in y), so none is drawn twice or lost at a seam, and the objects over an area are the same whichever tiles were
made before, in whatever order. A tile's random draws come from ``numpy.random.default_rng([seed, kind, a, b])``;
the ground the objects stand on is the streamed ground's tileable generator (a terrain.tiles.LatticeTerrain, read
over the tile and a margin around it), or flat at 0 m.

- :class:`RockTiling`: a Poisson number of rocks of the layer's density over the tile's area, uniform centres,
  diameters and shapes of terrain.generators.rocks (Golombek & Rapp's size-frequency model), resting half buried
  on the ground at their centres.
- :class:`CityTiling`: the street grid of terrain.generators.city_blocks, one global grid anchored at ``center_m``
  (a block's lower-left corner at center_m + street_m / 2 + k (block_m + street_m)), its lots built or not and
  their heights drawn per tile, in the order of the lots' global indices; building k of tile (a, b) is named
  ``"a_b/k"`` (:meth:`CityTiling.names`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh

from terrain.errors import TerrainError
from terrain.generators import HeightField, boxes, lot_buildings, rock_diameters, rock_mesh, rock_shapes
from terrain.tiles import tiles_near

#: Objects a tile may hold (a rock is 80 triangles, a building 12).
MAX_TILE_OBJECTS = 100_000
_ROCK_FACES = 80  # the faces of a rock: an icosphere of one subdivision


def ground_patch(ground, x0: float, x1: float, y0: float, y1: float) -> HeightField | None:
    """The ground's nodes covering the rectangle: a terrain.tiles.LatticeTerrain's, a HeightField itself (a ground
    that is not streamed), None for flat ground at 0 m."""
    if ground is None or isinstance(ground, HeightField):
        return ground
    p = ground.pixel_m
    i0, j0 = math.floor(x0 / p), math.floor(y0 / p)
    i1, j1 = max(math.ceil(x1 / p), i0 + 1), max(math.ceil(y1 / p), j0 + 1)
    return ground.heightfield(i0, i1, j0, j1)


def _tile_rng(seed: int, kind: int, a: int, b: int) -> np.random.Generator:
    return np.random.default_rng([int(seed), kind, a + 2**31, b + 2**31])


@dataclass(frozen=True)
class _ObjectTiling:
    seed: int
    tile_m: float

    #: a stream of these tiles may be empty (no object around the aircraft): its scene object is then empty
    objects = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.tile_m) and self.tile_m > 0):
            raise TerrainError(f"tile_m: must be positive, got {self.tile_m}")

    def tiles_near(self, points_xy: np.ndarray, radius_m: float) -> set[tuple[int, int]]:
        return tiles_near(points_xy, radius_m, self.tile_m)

    def _square(self, a: int, b: int) -> tuple[float, float, float, float]:
        t = self.tile_m
        return a * t, (a + 1) * t, b * t, (b + 1) * t


@dataclass(frozen=True)
class RockTiling(_ObjectTiling):
    """Rocks in tiles (the module's docstring): ``density_per_km2`` rocks per km² of diameters in
    [d_min_m, d_max_m] with Golombek & Rapp's cumulative fractional area k."""

    density_per_km2: float = 1000.0
    cumulative_fraction_k: float = 0.05
    d_min_m: float = 0.3
    d_max_m: float = 3.0
    ground: object = None

    def rocks(self, a: int, b: int) -> np.ndarray:
        """(n, 9) rocks of tile (a, b): centre x, y, z, diameter, stretch x, y, z, yaw; in the tile's order."""
        x0, x1, y0, y1 = self._square(a, b)
        rng = _tile_rng(self.seed, 0x50C5, a, b)
        n = int(rng.poisson(self.density_per_km2 * self.tile_m**2 / 1e6))
        if n > MAX_TILE_OBJECTS:
            raise TerrainError(f"rocks: {n} rocks in a tile exceed the limit of {MAX_TILE_OBJECTS} (lower tile_m or "
                               "density_per_km2)")
        if n == 0:
            return np.zeros((0, 9))
        diam = rock_diameters(rng, n, self.cumulative_fraction_k, self.d_min_m, self.d_max_m)
        shape = rock_shapes(rng, n)
        px = x0 + rng.random(n) * self.tile_m
        py = y0 + rng.random(n) * self.tile_m
        hf = ground_patch(self.ground, x0, x1, y0, y1)
        pz = np.zeros(n) if hf is None else hf.sample(np.column_stack([px, py]))
        return np.column_stack([px, py, pz, diam, shape])

    def part(self, a: int, b: int, face: int) -> str:
        """The name of the rock that face ``face`` of tile (a, b)'s mesh belongs to: ``"a_b/k"``."""
        return f"{a}_{b}/{face // _ROCK_FACES}"

    def tile_mesh(self, a: int, b: int) -> trimesh.Trimesh | None:
        r = self.rocks(a, b)
        return rock_mesh(r[:, 3], r[:, 4:], r[:, 0], r[:, 1], r[:, 2]) if len(r) else None


@dataclass(frozen=True)
class CityTiling(_ObjectTiling):
    """City blocks in tiles (the module's docstring); the fields of terrain.generators.city_blocks."""

    block_m: float = 60.0
    street_m: float = 15.0
    lots_per_side: int = 2
    fill: float = 0.8
    height_median_m: float = 15.0
    height_sigma: float = 0.5
    max_height_m: float = 150.0
    occupancy: float = 0.9
    center: tuple[float, float] = (0.0, 0.0)
    ground: object = None

    def _lots(self, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
        """The centres (x, y) of the lots whose centre lies in tile (a, b), by their global (block, lot) index."""
        x0, x1, y0, y1 = self._square(a, b)
        pitch, lot = self.block_m + self.street_m, self.block_m / self.lots_per_side
        ox, oy = self.center[0] + self.street_m / 2, self.center[1] + self.street_m / 2
        k = np.arange(self.lots_per_side)

        def axis(lo, hi, o):
            blocks = np.arange(math.floor((lo - o) / pitch) - 1, math.floor((hi - o) / pitch) + 2)
            c = (o + blocks[:, None] * pitch + (k[None, :] + 0.5) * lot).ravel()
            return c[(c >= lo) & (c < hi)]

        cx, cy = axis(x0, x1, ox), axis(y0, y1, oy)
        gx, gy = np.meshgrid(cx, cy, indexing="ij")
        return gx.ravel(), gy.ravel()

    def buildings(self, a: int, b: int):
        """The buildings of tile (a, b) as the arguments of terrain.generators.boxes, None when none is built."""
        cx, cy = self._lots(a, b)
        if len(cx) > MAX_TILE_OBJECTS:
            raise TerrainError(f"city_blocks: {len(cx)} lots in a tile exceed the limit of {MAX_TILE_OBJECTS}")
        if not len(cx):
            return None
        side = self.fill * self.block_m / self.lots_per_side
        x0, x1, y0, y1 = self._square(a, b)
        hf = ground_patch(self.ground, x0 - side, x1 + side, y0 - side, y1 + side)
        return lot_buildings(_tile_rng(self.seed, 0xC17, a, b), cx, cy, side, self.occupancy, self.height_median_m,
                             self.height_sigma, self.max_height_m, hf, MAX_TILE_OBJECTS)

    def names(self, a: int, b: int) -> list[str]:
        """The names of tile (a, b)'s buildings, ``"a_b/k"``, k in the order of their boxes in the tile's mesh."""
        built = self.buildings(a, b)
        return [] if built is None else [f"{a}_{b}/{k}" for k in range(len(built[0]))]

    def part(self, a: int, b: int, face: int) -> str:
        """The name of the building that face ``face`` of tile (a, b)'s mesh belongs to (:meth:`names`)."""
        return f"{a}_{b}/{face // 12}"

    def tile_mesh(self, a: int, b: int) -> trimesh.Trimesh | None:
        built = self.buildings(a, b)
        return None if built is None else boxes(*built)
