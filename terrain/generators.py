"""Scene generators: flat ground, tilted plane, fractal height field, Mars-like crater field and rocks,
city blocks. Every random draw takes an explicit ``numpy.random.Generator``; sizes and resolution are
parameters; a triangle budget bounds memory.

Height fields are (ny, nx) arrays of heights in metres on a regular grid: sample [i, j] sits at
x = x0 + j * pixel_m, y = y0 + i * pixel_m (row index along +y, north).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from terrain.errors import TerrainError

#: Largest height field a generator builds (samples); about 80 bytes per sample as a mesh.
MAX_GRID_SAMPLES = 16_000_000


@dataclass(frozen=True)
class HeightField:
    """A regular grid of heights.

    Attributes
    ----------
    z : (ny, nx) float, metres
        Heights; z[i, j] at x = origin[0] + j * pixel_m, y = origin[1] + i * pixel_m.
    origin : (2,) float, metres
        Scene (x, y) of sample [0, 0].
    pixel_m : float, metres
        Grid spacing.
    """

    z: np.ndarray
    origin: tuple[float, float]
    pixel_m: float

    def __post_init__(self) -> None:
        z = np.asarray(self.z, dtype=np.float64)
        if z.ndim != 2 or min(z.shape) < 2:
            raise TerrainError(f"heightfield.z: need a 2-D array of at least 2 x 2 samples, got {z.shape}")
        if not np.all(np.isfinite(z)):
            raise TerrainError("heightfield.z: non-finite heights")
        if not (np.isfinite(self.pixel_m) and self.pixel_m > 0):
            raise TerrainError(f"heightfield.pixel_m: must be positive, got {self.pixel_m}")
        object.__setattr__(self, "z", z)
        object.__setattr__(self, "origin", (float(self.origin[0]), float(self.origin[1])))

    @property
    def x(self) -> np.ndarray:
        return self.origin[0] + self.pixel_m * np.arange(self.z.shape[1])

    @property
    def y(self) -> np.ndarray:
        return self.origin[1] + self.pixel_m * np.arange(self.z.shape[0])

    def sample(self, xy: np.ndarray) -> np.ndarray:
        """Bilinear height at (n, 2) positions (clamped to the grid), metres."""
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        fx = np.clip((xy[:, 0] - self.origin[0]) / self.pixel_m, 0, self.z.shape[1] - 1 - 1e-9)
        fy = np.clip((xy[:, 1] - self.origin[1]) / self.pixel_m, 0, self.z.shape[0] - 1 - 1e-9)
        j, i = np.floor(fx).astype(int), np.floor(fy).astype(int)
        ax, ay = fx - j, fy - i
        z = self.z
        return ((1 - ay) * ((1 - ax) * z[i, j] + ax * z[i, j + 1])
                + ay * ((1 - ax) * z[i + 1, j] + ax * z[i + 1, j + 1]))

    def to_mesh(self) -> trimesh.Trimesh:
        """Two triangles per grid cell, normals up (counter-clockwise seen from +z)."""
        ny, nx = self.z.shape
        xx, yy = np.meshgrid(self.x, self.y)
        vertices = np.column_stack([xx.ravel(), yy.ravel(), self.z.ravel()])
        idx = np.arange(ny * nx).reshape(ny, nx)
        a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
        c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
        faces = np.concatenate([np.column_stack([a, b, d]), np.column_stack([a, d, c])])
        return trimesh.Trimesh(vertices, faces, process=False)


def _grid_shape(size_m, pixel_m) -> tuple[int, int]:
    sx, sy = _pair(size_m, "size_m")
    if not (np.isfinite(pixel_m) and pixel_m > 0):
        raise TerrainError(f"pixel_m: must be positive, got {pixel_m}")
    nx, ny = int(round(sx / pixel_m)) + 1, int(round(sy / pixel_m)) + 1
    if nx < 2 or ny < 2:
        raise TerrainError(f"pixel_m: {pixel_m} m leaves fewer than 2 samples across {size_m}")
    if nx * ny > MAX_GRID_SAMPLES:
        raise TerrainError(f"pixel_m: {nx} x {ny} samples exceed the limit of {MAX_GRID_SAMPLES}")
    return ny, nx


def _pair(value, name) -> tuple[float, float]:
    v = np.broadcast_to(np.asarray(value, dtype=float), (2,))
    if not np.all(np.isfinite(v)) or np.any(v <= 0):
        raise TerrainError(f"{name}: must be positive, got {value}")
    return float(v[0]), float(v[1])


# ------------------------------------------------------------------------------------------ planes
def flat_ground(size_m=1000.0, height_m: float = 0.0, center=(0.0, 0.0), pixel_m: float | None = None
                ) -> trimesh.Trimesh:
    """A horizontal square (or rectangle ``size_m = (sx, sy)``) at z = height_m centred on ``center``.

    Two triangles unless ``pixel_m`` asks for a grid.
    """
    return tilted_plane(size_m, 0.0, 0.0, height_m, center, pixel_m)


def tilted_plane(size_m=1000.0, slope_rad: float = 0.0, aspect_rad: float = 0.0, height_m: float = 0.0,
                 center=(0.0, 0.0), pixel_m: float | None = None) -> trimesh.Trimesh:
    """A plane of slope ``slope_rad`` whose downhill direction has azimuth ``aspect_rad`` (from north, +y,
    towards east, +x), passing through (center, height_m):

        z = height_m - tan(slope) * ((x - cx) sin(aspect) + (y - cy) cos(aspect))
    """
    if not (0.0 <= slope_rad < np.pi / 2):
        raise TerrainError(f"slope_rad: must lie in [0, pi/2), got {slope_rad}")
    sx, sy = _pair(size_m, "size_m")
    cx, cy = float(center[0]), float(center[1])
    ny, nx = (2, 2) if pixel_m is None else _grid_shape((sx, sy), pixel_m)
    xs = cx - sx / 2 + np.linspace(0, sx, nx)
    ys = cy - sy / 2 + np.linspace(0, sy, ny)
    xx, yy = np.meshgrid(xs, ys)
    z = height_m - np.tan(slope_rad) * ((xx - cx) * np.sin(aspect_rad) + (yy - cy) * np.cos(aspect_rad))
    hf = HeightField(z, (xs[0], ys[0]), 1.0)
    mesh = hf.to_mesh()
    mesh.vertices[:, 0] = np.tile(xs, ny)
    mesh.vertices[:, 1] = np.repeat(ys, nx)
    return mesh


def vertical_wall(start_xy, end_xy, height_m: float, base_m: float = 0.0, thickness_m: float = 0.0
                  ) -> trimesh.Trimesh:
    """A vertical wall from ``start_xy`` to ``end_xy`` (a single quad when thickness is 0, else a box)."""
    a = np.asarray(start_xy, dtype=float)
    b = np.asarray(end_xy, dtype=float)
    if np.linalg.norm(b - a) == 0 or height_m <= 0:
        raise TerrainError("vertical_wall: needs distinct end points and a positive height")
    if thickness_m > 0:
        length = float(np.linalg.norm(b - a))
        box = trimesh.creation.box((length, thickness_m, height_m))
        ang = np.arctan2(*(b - a)[::-1])
        box.apply_transform(trimesh.transformations.rotation_matrix(ang, [0, 0, 1]))
        box.apply_translation([*(a + b) / 2, base_m + height_m / 2])
        return box
    v = np.array([[*a, base_m], [*b, base_m], [*b, base_m + height_m], [*a, base_m + height_m]])
    return trimesh.Trimesh(v, np.array([[0, 1, 2], [0, 2, 3]]), process=False)


# ------------------------------------------------------------------------------------ fractal field
def fractal_heightfield(rng: np.random.Generator, size_m=1000.0, pixel_m: float = 2.0, hurst: float = 0.8,
                        rms_height_m: float | None = None, rms_slope: float | None = None,
                        origin=None) -> HeightField:
    """Fractional-Brownian height field by spectral synthesis.

    A 2-D fBm surface of Hurst exponent H has the isotropic power spectrum P(k) ~ k^-(2H + 2)
    (e.g. Saupe, "Algorithms for random fractals", in The Science of Fractal Images, 1988). White complex
    Gaussian noise is shaped by k^-(H + 1), transformed back, and scaled to the asked RMS height or RMS
    slope (sqrt(mean |grad z|^2), finite differences at the grid spacing); 1 m RMS height when neither
    is given. The field is periodic.
    """
    if not isinstance(rng, np.random.Generator):
        raise TerrainError("rng: must be a numpy.random.Generator")
    if not 0.0 < hurst < 1.0:
        raise TerrainError(f"hurst: must lie in (0, 1), got {hurst}")
    if rms_height_m is not None and rms_slope is not None:
        raise TerrainError("rms_height_m/rms_slope: give one, not both")
    if rms_height_m is None and rms_slope is None:
        rms_height_m = 1.0
    ny, nx = _grid_shape(size_m, pixel_m)
    kx = np.fft.rfftfreq(nx, d=pixel_m)
    ky = np.fft.fftfreq(ny, d=pixel_m)
    k = np.hypot(*np.meshgrid(kx, ky))
    amp = np.zeros_like(k)
    amp[k > 0] = k[k > 0] ** (-(hurst + 1.0))
    noise = rng.standard_normal(k.shape) + 1j * rng.standard_normal(k.shape)
    z = np.fft.irfft2(noise * amp, s=(ny, nx))
    z -= z.mean()
    if rms_height_m is not None:
        if rms_height_m < 0:
            raise TerrainError(f"rms_height_m: must be >= 0, got {rms_height_m}")
        z *= rms_height_m / np.sqrt(np.mean(z**2))
    else:
        if rms_slope < 0:
            raise TerrainError(f"rms_slope: must be >= 0, got {rms_slope}")
        gy, gx = np.gradient(z, pixel_m)
        z *= rms_slope / np.sqrt(np.mean(gx**2 + gy**2))
    if origin is None:
        origin = (-(nx - 1) * pixel_m / 2, -(ny - 1) * pixel_m / 2)
    return HeightField(z, origin, pixel_m)


# ------------------------------------------------------------------------------------- crater field
def crater_diameters(rng: np.random.Generator, area_m2: float, d_min_m: float, d_max_m: float,
                     density_per_km2_above_d_min: float, slope: float = 2.0, max_craters: int = 100_000
                     ) -> np.ndarray:
    """Crater diameters from a power-law cumulative size-frequency distribution N(>D) ~ D^-slope.

    The cumulative slope of about 2 fits small fresh Martian craters (Hartmann, "Martian cratering 8",
    Icarus 174, 2005). The count is Poisson with mean density * area; diameters are drawn by inverting
    the truncated power law between d_min and d_max. Returns (n,) float, metres, largest first.
    """
    if not (0 < d_min_m < d_max_m) or slope <= 0 or density_per_km2_above_d_min < 0:
        raise TerrainError("crater_diameters: need 0 < d_min_m < d_max_m, slope > 0, density >= 0")
    n = rng.poisson(density_per_km2_above_d_min * area_m2 / 1e6)
    if n > max_craters:
        raise TerrainError(f"crater density: {n} craters exceed the limit of {max_craters}")
    u = rng.random(n)
    a, b = d_min_m ** -slope, d_max_m ** -slope
    d = (a - u * (a - b)) ** (-1.0 / slope)
    return np.sort(d)[::-1]


def add_craters(hf: HeightField, rng: np.random.Generator, diameters_m: np.ndarray,
                depth_ratio: float = 0.2, rim_ratio: float = 0.04) -> HeightField:
    """Stamp fresh craters at uniform random centres onto a height field.

    Profile (r = distance / radius R, D = 2R): a parabolic bowl of depth ``depth_ratio`` D below the rim
    crest inside (z = h_rim - (h_rim + d_floor) (1 - r^2)), a raised rim of height ``rim_ratio`` D at
    r = 1, and an ejecta blanket decaying as r^-3 outside (Pike 1977; fresh simple craters have
    depth/diameter about 0.2 and rim height about 0.04 D). Each crater touches only its own window
    (radius 3 R), so memory stays that of the grid.
    """
    if not (0 < depth_ratio < 1) or rim_ratio < 0:
        raise TerrainError("add_craters: need 0 < depth_ratio < 1 and rim_ratio >= 0")
    z = hf.z.copy()
    ny, nx = z.shape
    x0, y0 = hf.origin
    diameters_m = np.asarray(diameters_m, dtype=float)
    cx = x0 + rng.random(len(diameters_m)) * (nx - 1) * hf.pixel_m
    cy = y0 + rng.random(len(diameters_m)) * (ny - 1) * hf.pixel_m
    for d, xc, yc in zip(diameters_m, cx, cy):
        radius = d / 2
        reach = 3.0 * radius
        j0 = max(int((xc - reach - x0) / hf.pixel_m), 0)
        j1 = min(int((xc + reach - x0) / hf.pixel_m) + 2, nx)
        i0 = max(int((yc - reach - y0) / hf.pixel_m), 0)
        i1 = min(int((yc + reach - y0) / hf.pixel_m) + 2, ny)
        if j1 <= j0 or i1 <= i0:
            continue
        xs = x0 + hf.pixel_m * np.arange(j0, j1)
        ys = y0 + hf.pixel_m * np.arange(i0, i1)
        r = np.hypot(xs[None, :] - xc, ys[:, None] - yc) / radius
        z[i0:i1, j0:j1] += crater_profile(r, d, depth_ratio, rim_ratio)
    return HeightField(z, hf.origin, hf.pixel_m)


def crater_profile(r: np.ndarray, d: float, depth_ratio: float, rim_ratio: float) -> np.ndarray:
    """Height change (m) of a fresh crater of diameter ``d`` at distance r radii from its centre (the
    profile of :func:`add_craters`; exactly 0 from 3 radii on)."""
    h_rim, depth = rim_ratio * d, depth_ratio * d
    inside = h_rim - depth * (1 - r**2)
    outside = h_rim * np.clip(r, 1, None) ** -3
    return np.where(r < 1, inside, np.where(r < 3, outside - h_rim / 27 * (r - 1) / 2, 0.0))


def crater_field(rng: np.random.Generator, size_m=2000.0, pixel_m: float = 2.0, d_min_m: float = 10.0,
                 d_max_m: float = 400.0, density_per_km2: float = 50.0, slope: float = 2.0,
                 depth_ratio: float = 0.2, rim_ratio: float = 0.04, base: HeightField | None = None
                 ) -> HeightField:
    """A Mars-like crater field: power-law diameters (:func:`crater_diameters`) stamped onto ``base``
    (flat when None) with :func:`add_craters`."""
    if base is None:
        ny, nx = _grid_shape(size_m, pixel_m)
        base = HeightField(np.zeros((ny, nx)), (-(nx - 1) * pixel_m / 2, -(ny - 1) * pixel_m / 2), pixel_m)
    ny, nx = base.z.shape
    area = (nx - 1) * (ny - 1) * base.pixel_m**2
    d = crater_diameters(rng, area, d_min_m, d_max_m, density_per_km2, slope)
    return add_craters(base, rng, d, depth_ratio, rim_ratio)


def rocks(rng: np.random.Generator, ground: HeightField, count: int, cumulative_fraction_k: float = 0.05,
          d_min_m: float = 0.3, d_max_m: float = 3.0, subdivisions: int = 1) -> trimesh.Trimesh:
    """Rocks as flattened, randomly stretched icospheres resting half buried on ``ground``.

    Diameters follow the exponential rock size-frequency model of Golombek & Rapp (JGR 102, 1997):
    cumulative fractional area F(D) = k exp(-q D), q = 1.79 + 0.152 / k, truncated to [d_min, d_max].
    One mesh holds all rocks (concatenated), built without a Python loop over rocks.
    """
    if count < 1 or count > 100_000:
        raise TerrainError(f"rocks.count: must lie in [1, 100000], got {count}")
    diam = rock_diameters(rng, count, cumulative_fraction_k, d_min_m, d_max_m)
    shape = rock_shapes(rng, count)
    ny, nx = ground.z.shape
    px = ground.origin[0] + rng.random(count) * (nx - 1) * ground.pixel_m
    py = ground.origin[1] + rng.random(count) * (ny - 1) * ground.pixel_m
    pz = ground.sample(np.column_stack([px, py]))
    return rock_mesh(diam, shape, px, py, pz, subdivisions)


def rock_diameters(rng: np.random.Generator, count: int, cumulative_fraction_k: float = 0.05,
                   d_min_m: float = 0.3, d_max_m: float = 3.0) -> np.ndarray:
    """(count,) rock diameters, metres, of the Golombek & Rapp model of :func:`rocks` (rejection sampling)."""
    if not 0 < cumulative_fraction_k < 1 or not 0 < d_min_m < d_max_m:
        raise TerrainError("rocks: need 0 < k < 1 and 0 < d_min_m < d_max_m")
    q = 1.79 + 0.152 / cumulative_fraction_k
    # number density dN/dD ~ -dF/dD / D^2 ~ exp(-q D) / D^2: sample by rejection from a 1/D^2 proposal
    out = np.zeros(0)
    while len(out) < count:
        u = rng.random(4 * count)
        d = 1.0 / (1.0 / d_min_m - u * (1.0 / d_min_m - 1.0 / d_max_m))
        keep = rng.random(len(d)) < np.exp(-q * (d - d_min_m))
        out = np.concatenate([out, d[keep]])
    return out[:count]


def rock_shapes(rng: np.random.Generator, count: int) -> np.ndarray:
    """(count, 4) each rock's stretch of its radius along x, y, z and its yaw (rad), as :func:`rocks` draws them."""
    stretch = np.column_stack([rng.uniform(0.8, 1.2, count), rng.uniform(0.6, 1.0, count),
                               rng.uniform(0.35, 0.6, count)])
    return np.column_stack([stretch, rng.uniform(0, 2 * np.pi, count)])


def rock_mesh(diam: np.ndarray, shape: np.ndarray, px: np.ndarray, py: np.ndarray, pz: np.ndarray,
              subdivisions: int = 1) -> trimesh.Trimesh:
    """One mesh of rocks of diameters ``diam`` and shapes ``shape`` (:func:`rock_shapes`) centred at (px, py, pz),
    rock k's faces the k-th block of the icosphere's."""
    count = len(diam)
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    nv = len(sphere.vertices)
    stretch = diam[:, None] / 2 * shape[:, :3]
    c, s = np.cos(shape[:, 3]), np.sin(shape[:, 3])
    v = sphere.vertices[None, :, :] * stretch[:, None, :]
    vx = c[:, None] * v[:, :, 0] - s[:, None] * v[:, :, 1]
    vy = s[:, None] * v[:, :, 0] + c[:, None] * v[:, :, 1]
    verts = np.stack([vx + px[:, None], vy + py[:, None], v[:, :, 2] + pz[:, None]], axis=-1).reshape(-1, 3)
    faces = (sphere.faces[None, :, :] + nv * np.arange(count)[:, None, None]).reshape(-1, 3)
    return trimesh.Trimesh(verts, faces, process=False)


# -------------------------------------------------------------------------------------- city blocks
BOX_FACES = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5],
                      [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])


def boxes(centers_xy: np.ndarray, sizes_xy: np.ndarray, base_z: np.ndarray, heights_m: np.ndarray
          ) -> trimesh.Trimesh:
    """Axis-aligned boxes (outward normals) from (n, 2) centres, (n, 2) footprints, (n,) bases and heights.
    No bottom faces are dropped: 12 triangles per box."""
    centers_xy = np.atleast_2d(centers_xy)
    n = len(centers_xy)
    hx, hy = sizes_xy[:, 0] / 2, sizes_xy[:, 1] / 2
    sx = np.array([-1, 1, 1, -1, -1, 1, 1, -1])
    sy = np.array([-1, -1, 1, 1, -1, -1, 1, 1])
    top = np.array([0, 0, 0, 0, 1, 1, 1, 1], dtype=bool)
    vx = centers_xy[:, 0, None] + sx[None, :] * hx[:, None]
    vy = centers_xy[:, 1, None] + sy[None, :] * hy[:, None]
    vz = np.where(top[None, :], (base_z + heights_m)[:, None], base_z[:, None])
    verts = np.stack([vx, vy, vz], axis=-1).reshape(-1, 3)
    faces = (BOX_FACES[None] + 8 * np.arange(n)[:, None, None]).reshape(-1, 3)
    return trimesh.Trimesh(verts, faces, process=False)


def city_blocks(rng: np.random.Generator, size_m=500.0, block_m: float = 60.0, street_m: float = 15.0,
                lots_per_side: int = 2, fill: float = 0.8, height_median_m: float = 15.0,
                height_sigma: float = 0.5, max_height_m: float = 150.0, occupancy: float = 0.9,
                ground: HeightField | None = None, center=(0.0, 0.0), max_buildings: int = 100_000
                ) -> trimesh.Trimesh:
    """Box buildings on a street grid.

    The square of side ``size_m`` is cut into blocks of ``block_m`` separated by streets of ``street_m``;
    each block holds lots_per_side^2 lots, each lot is built with probability ``occupancy`` as a box
    covering ``fill`` of the lot (side), with a log-normal height (median ``height_median_m``, log-sd
    ``height_sigma``, capped). Bases sit at the lowest ground height under the footprint (bilinear samples at
    the corners) so no gap opens on sloped ground.
    """
    sx, sy = _pair(size_m, "size_m")
    if block_m <= 0 or street_m < 0 or not 0 < fill <= 1 or lots_per_side < 1 or not 0 <= occupancy <= 1:
        raise TerrainError("city_blocks: need block_m > 0, street_m >= 0, 0 < fill <= 1, lots_per_side >= 1")
    pitch = block_m + street_m
    nbx, nby = max(int(sx // pitch), 1), max(int(sy // pitch), 1)
    lot = block_m / lots_per_side
    bi, bj, li, lj = np.meshgrid(np.arange(nbx), np.arange(nby), np.arange(lots_per_side),
                                 np.arange(lots_per_side), indexing="ij")
    cx = center[0] - nbx * pitch / 2 + street_m / 2 + bi * pitch + (li + 0.5) * lot
    cy = center[1] - nby * pitch / 2 + street_m / 2 + bj * pitch + (lj + 0.5) * lot
    built = lot_buildings(rng, cx.ravel(), cy.ravel(), fill * lot, occupancy, height_median_m, height_sigma,
                          max_height_m, ground, max_buildings)
    if built is None:
        raise TerrainError("city_blocks: no building placed (size too small or occupancy 0)")
    return boxes(*built)


def lot_buildings(rng: np.random.Generator, cx: np.ndarray, cy: np.ndarray, side_m: float, occupancy: float,
                  height_median_m: float, height_sigma: float, max_height_m: float, ground: HeightField | None,
                  max_buildings: int = 100_000):
    """The buildings of the lots centred at (cx, cy), as :func:`city_blocks` draws them: each lot built with
    probability ``occupancy`` (one draw a lot, in order), then a log-normal height a building; a square of
    ``side_m`` standing 0.1 m below the lowest ground under its corners (-0.1 m without a ground). The arguments
    of :func:`boxes` (centres, sizes, bases, heights), or None when no lot is built."""
    built = rng.random(len(cx)) < occupancy
    cx, cy = cx[built], cy[built]
    n = len(cx)
    if n == 0:
        return None
    if n > max_buildings:
        raise TerrainError(f"city_blocks: {n} buildings exceed the limit of {max_buildings}")
    heights = np.minimum(height_median_m * np.exp(height_sigma * rng.standard_normal(n)), max_height_m)
    side = np.full((n, 2), side_m)
    if ground is None:
        base = np.full(n, -0.1)
    else:
        corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * side_m / 2
        pts = (np.column_stack([cx, cy])[:, None, :] + corners[None]).reshape(-1, 2)
        base = ground.sample(pts).reshape(n, 4).min(axis=1) - 0.1
    return np.column_stack([cx, cy]), side, base, heights + 0.1
