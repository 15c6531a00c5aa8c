"""Terrain in tiles: a generated ground defined at every point of one global grid, made tile by tile on demand
around the aircraft and dropped behind it.

:class:`LatticeTerrain` is the height of the scene at global grid node (i, j), at x = i pixel_m, y = j pixel_m:
a base height, fractal relief and craters, each a function of the seed and the node alone, so a tile (the
nodes of its square, edges included) is deterministic from the seed and its index, two tiles share their edge
nodes with the same heights (seams match exactly), and any set of tiles is the untiled field over the same
area.

- Relief: value noise summed over octaves, wavelengths ``largest_m`` / 2^k down to two pixels, amplitudes
  proportional to wavelength^H (a fractional-Brownian spectrum of Hurst exponent H), the values at each
  octave's lattice points a hash (splitmix64) of (seed, octave, lattice point), interpolated with the
  quintic smoothstep; scaled so that its expected RMS over an area is ``rms_height_m``.
- Craters: the plane is cut into cells of ``cell_m``; each cell's craters (a Poisson count of the density
  times the cell's area, power-law diameters, uniform centres: terrain.generators.crater_diameters) come
  from a generator seeded with (seed, the cell's index), and stamp the profile of
  terrain.generators.add_craters (bowl, rim, ejecta to 3 radii). A node adds the craters that reach it in
  one global order (by cell, then in the cell), so its height does not depend on which tiles are made.

:class:`TileStream` keeps the tiles within ``radius_m`` of the points it is given (the aircraft's predicted
footprint) and drops the others: the memory is that of the tiles around the aircraft, whatever the flight's
length. It streams the rocks and buildings of terrain.tiled_objects alike, and keys each face of its mesh by its
tile and its index in the tile (:func:`tile_face_keys`), a key that does not change as tiles come and go (the
scatterers' hashes, terrain.scene.Scene.triangle_key).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh

from terrain.errors import TerrainError
from terrain.generators import HeightField, crater_diameters, crater_profile

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


def _splitmix(x: np.ndarray) -> np.ndarray:
    """splitmix64's finaliser on uint64 arrays (wrapping arithmetic)."""
    with np.errstate(over="ignore"):
        x = x + _GOLDEN
        x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        return x ^ (x >> np.uint64(31))


def lattice_values(seed: int, octave: int, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Uniform values in [-1, 1) at integer lattice points (i, j) of an octave, from the seed alone."""
    salt = np.uint64((int(seed) * 0x632BE59BD9B4E019 + octave) & 0xFFFFFFFFFFFFFFFF)
    h = _splitmix(np.full(np.shape(i), salt, np.uint64))
    h = _splitmix(h ^ np.asarray(i, np.int64).view(np.uint64))
    h = _splitmix(h ^ np.asarray(j, np.int64).view(np.uint64))
    return (h >> np.uint64(11)).astype(np.float64) * (2.0 / 2**53) - 1.0


def _smooth(t: np.ndarray) -> np.ndarray:
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


def _noise_variance_factor() -> float:
    """E[((1 - s)^2 + s^2)]^2 for t uniform in [0, 1) and s the quintic smoothstep: the variance of value noise
    over that of its lattice values."""
    t = (np.arange(100_000) + 0.5) / 100_000
    s = _smooth(t)
    return float(np.mean((1 - s) ** 2 + s**2) ** 2)


_NOISE_VAR = _noise_variance_factor()


@dataclass(frozen=True)
class CraterSpec:
    """Crater population of a :class:`LatticeTerrain` (the fields of terrain.generators.crater_field)."""

    d_min_m: float = 10.0
    d_max_m: float = 400.0
    density_per_km2: float = 50.0
    slope: float = 2.0
    depth_ratio: float = 0.2
    rim_ratio: float = 0.04


@dataclass(frozen=True)
class LatticeTerrain:
    """Heights at the nodes of one global grid (see the module's docstring)."""

    seed: int
    pixel_m: float
    height_m: float = 0.0
    rms_height_m: float = 0.0
    hurst: float = 0.8
    largest_m: float = 2048.0
    craters: CraterSpec | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.pixel_m) and self.pixel_m > 0):
            raise TerrainError(f"pixel_m: must be positive, got {self.pixel_m}")
        if not 0.0 < self.hurst < 1.0:
            raise TerrainError(f"hurst: must lie in (0, 1), got {self.hurst}")

    @property
    def cell_m(self) -> float:
        """Side of a crater cell: at least the largest crater's reach (3 radii) across, 1 km at least."""
        return max(1000.0, 1.5 * self.craters.d_max_m) if self.craters else 1000.0

    def _relief(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        z = np.zeros(np.broadcast(x, y).shape)
        if self.rms_height_m <= 0:
            return z
        waves = []
        w = self.largest_m
        while w >= 2.0 * self.pixel_m:
            waves.append(w)
            w /= 2.0
        amps = np.array(waves) ** self.hurst
        scale = self.rms_height_m / math.sqrt(float(np.sum(amps**2)) * _NOISE_VAR / 3.0)
        for k, (wave, amp) in enumerate(zip(waves, amps, strict=True)):
            u, v = x / wave, y / wave
            i0, j0 = np.floor(u), np.floor(v)
            su, sv = _smooth(u - i0), _smooth(v - j0)
            i0, j0 = i0.astype(np.int64), j0.astype(np.int64)
            v00 = lattice_values(self.seed, k, i0, j0)
            v10 = lattice_values(self.seed, k, i0 + 1, j0)
            v01 = lattice_values(self.seed, k, i0, j0 + 1)
            v11 = lattice_values(self.seed, k, i0 + 1, j0 + 1)
            z = z + (scale * amp) * ((1 - sv) * ((1 - su) * v00 + su * v10) + sv * ((1 - su) * v01 + su * v11))
        return z

    def craters_near(self, x0: float, x1: float, y0: float, y1: float) -> np.ndarray:
        """(n, 3) craters (centre x, y, diameter, m) whose reach meets the rectangle, in the global order."""
        c = self.craters
        if c is None or c.density_per_km2 <= 0:
            return np.zeros((0, 3))
        cell = self.cell_m
        reach = 1.5 * c.d_max_m
        out = []
        for ci in range(math.floor((x0 - reach) / cell), math.floor((x1 + reach) / cell) + 1):
            for cj in range(math.floor((y0 - reach) / cell), math.floor((y1 + reach) / cell) + 1):
                rng = np.random.default_rng([int(self.seed), 0xC7A7, ci + 2**31, cj + 2**31])
                d = crater_diameters(rng, cell * cell, c.d_min_m, c.d_max_m, c.density_per_km2, c.slope)
                cx = (ci + rng.random(len(d))) * cell
                cy = (cj + rng.random(len(d))) * cell
                out.append(np.column_stack([cx, cy, d]))
        craters = np.concatenate(out) if out else np.zeros((0, 3))
        r3 = 1.5 * craters[:, 2]
        keep = ((craters[:, 0] + r3 >= x0) & (craters[:, 0] - r3 <= x1) & (craters[:, 1] + r3 >= y0)
                & (craters[:, 1] - r3 <= y1))
        return craters[keep]

    def heightfield(self, i0: int, i1: int, j0: int, j1: int) -> HeightField:
        """The nodes i0..i1 (x) by j0..j1 (y), both ends included, as a HeightField."""
        p = self.pixel_m
        x = np.arange(i0, i1 + 1) * p
        y = np.arange(j0, j1 + 1) * p
        z = self.height_m + self._relief(x[None, :], y[:, None])
        c = self.craters
        for xc, yc, d in self.craters_near(x[0], x[-1], y[0], y[-1]):
            reach = 1.5 * d
            a0, a1 = np.searchsorted(x, xc - reach), np.searchsorted(x, xc + reach, side="right")
            b0, b1 = np.searchsorted(y, yc - reach), np.searchsorted(y, yc + reach, side="right")
            if a1 <= a0 or b1 <= b0:
                continue
            r = np.hypot(x[None, a0:a1] - xc, y[b0:b1, None] - yc) / (d / 2)
            z[b0:b1, a0:a1] += crater_profile(r, d, c.depth_ratio, c.rim_ratio)
        return HeightField(z, (float(x[0]), float(y[0])), p)


@dataclass(frozen=True)
class Tiling:
    """Square tiles of ``tile_px`` pixels of a LatticeTerrain: tile (a, b) holds nodes a tile_px .. (a + 1) tile_px
    in x and the same in y."""

    terrain: LatticeTerrain
    tile_px: int

    @property
    def tile_m(self) -> float:
        return self.tile_px * self.terrain.pixel_m

    def tile(self, a: int, b: int) -> HeightField:
        n = self.tile_px
        return self.terrain.heightfield(a * n, (a + 1) * n, b * n, (b + 1) * n)

    def tile_mesh(self, a: int, b: int) -> trimesh.Trimesh:
        return self.tile(a, b).to_mesh()

    def tiles_near(self, points_xy: np.ndarray, radius_m: float) -> set[tuple[int, int]]:
        return tiles_near(points_xy, radius_m, self.tile_m)


def tiles_near(points_xy: np.ndarray, radius_m: float, tile_m: float) -> set[tuple[int, int]]:
    """The square tiles of side ``tile_m`` (tile (a, b) from a tile_m to (a + 1) tile_m in x, b in y) with a point
    within ``radius_m`` (a square's half side) of any of the points (n, 2)."""
    pts = np.atleast_2d(np.asarray(points_xy, float))
    lo = np.floor((pts - radius_m) / tile_m).astype(int)
    hi = np.floor((pts + radius_m) / tile_m).astype(int)
    out = set()
    for (a0, b0), (a1, b1) in zip(lo, hi, strict=True):
        out.update((a, b) for a in range(a0, a1 + 1) for b in range(b0, b1 + 1))
    return out


def tile_face_keys(a: int, b: int, n_faces: int) -> np.ndarray:
    """(n_faces,) int64 keys of the faces of tile (a, b), a hash (splitmix64) of (a, b, the face's index in the
    tile): the same whenever the tile is made, whatever else is loaded."""
    h = _splitmix(np.full(n_faces, np.uint64(a & 0xFFFFFFFFFFFFFFFF), np.uint64))
    h = _splitmix(h ^ np.uint64(b & 0xFFFFFFFFFFFFFFFF))
    return _splitmix(h ^ np.arange(n_faces, dtype=np.uint64)).view(np.int64)


class TileStream:
    """The tiles of a Tiling (or any object with ``tile_mesh(a, b)``, a mesh or None where there is no terrain,
    and ``tiles_near(points, radius_m)``: terrain.dem.DemTiling) kept around the points it is updated with;
    :meth:`mesh` is their union."""

    def __init__(self, tiling: Tiling, radius_m: float, max_tiles: int = 64):
        self.tiling, self.radius_m, self.max_tiles = tiling, float(radius_m), int(max_tiles)
        self.tiles: dict[tuple[int, int], trimesh.Trimesh] = {}
        self.made = 0  # tiles made so far (a tile dropped and needed again is made again)

    def update(self, points_xy) -> bool:
        """Keep the tiles near the points, make the missing ones; whether the set changed."""
        want = self.tiling.tiles_near(points_xy, self.radius_m)
        if len(want) > self.max_tiles:
            raise TerrainError(f"tiles: {len(want)} tiles around the aircraft exceed the limit of {self.max_tiles}")
        if want == set(self.tiles):
            return False
        for key in set(self.tiles) - want:
            del self.tiles[key]
        for key in sorted(want - set(self.tiles)):
            self.tiles[key] = self.tiling.tile_mesh(*key)
            self.made += 1
        return True

    @property
    def objects(self) -> bool:
        """Whether the tiles hold objects (rocks, buildings: terrain.tiled_objects), which a tile may lack: the
        stream's mesh is then empty rather than None."""
        return bool(getattr(self.tiling, "objects", False))

    def loaded(self) -> list[tuple[tuple[int, int], trimesh.Trimesh]]:
        """The loaded tiles that hold a mesh, in tile order: (index, mesh), the order of :meth:`mesh`'s faces."""
        return [(k, self.tiles[k]) for k in sorted(self.tiles) if self.tiles[k] is not None]

    def face_keys(self) -> np.ndarray:
        """(n_faces,) int64 of :meth:`mesh`: each face's :func:`tile_face_keys`, fixed by its tile and its place in
        it, so a face keeps its key whichever tiles are loaded beside it."""
        parts = [tile_face_keys(a, b, len(m.faces)) for (a, b), m in self.loaded()]
        return np.concatenate(parts) if parts else np.zeros(0, np.int64)

    def part_of_face(self, face: int) -> str | None:
        """The name of the object that face ``face`` of :meth:`mesh` belongs to, from its tile and its index in the
        tile (``"a_b/k"``, the tiling's ``part``), None for a tiling without parts (a ground)."""
        part = getattr(self.tiling, "part", None)
        if part is None or face < 0:
            return None
        for (a, b), m in self.loaded():
            if face < len(m.faces):
                return part(a, b, face)
            face -= len(m.faces)
        return None

    def mesh(self) -> trimesh.Trimesh:
        """The loaded tiles as one mesh, in tile order (shared edge nodes appear once per tile); None when no
        loaded tile has terrain (an empty mesh for a stream of :attr:`objects`)."""
        meshes = [m for _, m in self.loaded()]
        if not meshes:
            if self.objects:
                return trimesh.Trimesh(np.zeros((0, 3)), np.zeros((0, 3), np.int64), process=False)
            return None
        offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
        return trimesh.Trimesh(np.concatenate([m.vertices for m in meshes]),
                               np.concatenate([m.faces + o for m, o in zip(meshes, offsets, strict=True)]),
                               process=False)
