"""Digital elevation models placed in the scene: a georeferenced raster (GeoTIFF or any format GDAL reads)
read with rasterio, its pixels taken through its CRS (pyproj) to the planet's Earth-centred frame and from
there into the scene's East-North-Up patch.

The chain, for every pixel centre of the window read:
raster CRS (x, y) -> the CRS's own geographic coordinates (longitude, latitude on its ellipsoid or sphere;
an IAU planetocentric latitude is turned into the geodetic one, a west-positive longitude into east) ->
the height, raw * z_scale, above the stated vertical datum, plus ``datum_height_m`` (the geoid's or
areoid's height above the CRS's ellipsoid over the scene) when the datum is a geoid or an areoid -> ECEF on
the CRS's ellipsoid (a, b) -> the scene frame through the caller's ``ecef_to_enu``. The CRS's body (from its
ellipsoid: WGS84's 6378.137 km, Mars 2015's 3396.19 km) must be the scene's planet.

Only a window is read: the pixels whose centres cover the ENU rectangle asked for (one pixel more around it),
never the whole file. No-data pixels (the raster's nodata value or mask) leave holes: every triangle touching
one is dropped, and :meth:`DemPatch.has_data` says whether a point lies over one. The mesh's vertices are
the pixel centres themselves, so a pixel's height lands exactly at its ENU position; between pixels the
surface is the two triangles of each pixel square.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from terrain.errors import TerrainError
from terrain.generators import MAX_GRID_SAMPLES

#: The planets a CRS may be on: name -> equatorial radius of their reference ellipsoid, m.
BODIES = {"earth": 6378137.0, "mars": 3396190.0}
VERTICAL_DATUMS = ("ellipsoid", "geoid", "areoid")
#: Points along each side of the ENU window when it is taken into the raster's CRS.
_EDGE_POINTS = 33


def crs_body(crs, path) -> str:
    """"earth" or "mars": the body of a pyproj CRS, from its ellipsoid's equatorial radius (within 0.5 %)."""
    a = float(crs.ellipsoid.semi_major_metre)
    for name, radius in BODIES.items():
        if abs(a - radius) < 0.005 * radius:
            return name
    raise TerrainError(f"{path}: the raster's CRS {crs.name!r} is on a body of equatorial radius {a:.0f} m, "
                       "neither Earth nor Mars")


def geodetic_to_ecef(a: float, b: float, lat_rad, lon_rad, h_m) -> np.ndarray:
    """(n, 3) ECEF, m, of geodetic latitude, longitude and ellipsoidal height on the ellipsoid (a, b)."""
    e2 = 1.0 - (b / a) ** 2
    sl, cl = np.sin(lat_rad), np.cos(lat_rad)
    n = a / np.sqrt(1.0 - e2 * sl * sl)
    return np.column_stack([(n + h_m) * cl * np.cos(lon_rad), (n + h_m) * cl * np.sin(lon_rad),
                            (n * (1.0 - e2) + h_m) * sl])


def ecef_to_geodetic(a: float, b: float, xyz) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Geodetic latitude, longitude (rad) and height (m) on the ellipsoid (a, b) of ECEF points (n, 3)."""
    xyz = np.atleast_2d(np.asarray(xyz, float))
    e2 = 1.0 - (b / a) ** 2
    p = np.hypot(xyz[:, 0], xyz[:, 1])
    lat = np.arctan2(xyz[:, 2], p * (1.0 - e2))
    for _ in range(6):
        n = a / np.sqrt(1.0 - e2 * np.sin(lat) ** 2)
        h = p / np.cos(lat) - n
        lat = np.arctan2(xyz[:, 2], p * (1.0 - e2 * n / (n + h)))
    n = a / np.sqrt(1.0 - e2 * np.sin(lat) ** 2)
    return lat, np.arctan2(xyz[:, 1], xyz[:, 0]), p / np.cos(lat) - n


def _north_first(crs) -> bool:
    """Whether a CRS's first axis is a northing or a latitude (EPSG:4326 is; UTM and the IAU projections not)."""
    return crs.axis_info[0].direction in ("north", "south")


class CrsGeodetic:
    """A raster CRS and its geographic coordinates: raster (x, y) <-> geodetic (lat, lon) in radians, east-positive.

    Raster coordinates are in GDAL's order (x along the columns, the easting or longitude, then y); each CRS's
    declared axis order is followed explicitly (pyproj's ``always_xy`` does not normalise IAU planetocentric
    CRSs)."""

    def __init__(self, crs, path):
        from pyproj import Transformer

        self.crs = crs
        self.geog = crs.geodetic_crs
        self.a, self.b = float(crs.ellipsoid.semi_major_metre), float(crs.ellipsoid.semi_minor_metre)
        axes = self.geog.axis_info
        self.lat_first = _north_first(self.geog)
        lon_axis = axes[1] if self.lat_first else axes[0]
        self.west = lon_axis.direction == "west"
        self.centric = any("planetocentric" in ax.name.lower() for ax in axes)
        self.swap = _north_first(crs)
        self.fwd = Transformer.from_crs(crs, self.geog)
        self.inv = Transformer.from_crs(self.geog, crs)
        self.path = path

    def to_geodetic(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        x, y = np.asarray(x, float), np.asarray(y, float)
        u, v = self.fwd.transform(*((y, x) if self.swap else (x, y)))
        lat, lon = (u, v) if self.lat_first else (v, u)
        lon, lat = np.radians(lon), np.radians(lat)
        if self.west:
            lon = -lon
        if self.centric:  # planetocentric -> geodetic latitude of the point on the ellipsoid
            lat = np.arctan2(np.sin(lat), (self.b / self.a) ** 2 * np.cos(lat))
        return lat, lon

    def from_geodetic(self, lat, lon) -> tuple[np.ndarray, np.ndarray]:
        if self.centric:
            lat = np.arctan2((self.b / self.a) ** 2 * np.sin(lat), np.cos(lat))
        if self.west:
            lon = -lon
        lat, lon = np.degrees(lat), np.degrees(lon)
        u, v = self.inv.transform(*((lat, lon) if self.lat_first else (lon, lat)))
        x, y = (v, u) if self.swap else (u, v)
        return np.asarray(x, float), np.asarray(y, float)


@dataclass(frozen=True)
class DemPatch:
    """The part of a DEM read into the scene.

    Attributes
    ----------
    mesh : trimesh.Trimesh
        The surface in the scene frame (metres), its vertices the valid pixel centres.
    grid_enu_m : (ny, nx, 3) float
        Every pixel centre of the window in the scene frame (NaN height where no data).
    valid : (ny, nx) bool
        Pixels with data.
    body, crs_name : str
    pixel_m : float
        Mean ground spacing of the pixels, m.
    """

    mesh: trimesh.Trimesh
    grid_enu_m: np.ndarray
    valid: np.ndarray
    body: str
    crs_name: str
    pixel_m: float

    def _indices(self, xy: np.ndarray) -> np.ndarray:
        """Fractional (column, row) of scene points (n, 2): the affine fit of the pixel centres' positions."""
        g = self.grid_enu_m
        ny, nx = self.valid.shape
        rows, cols = np.mgrid[0:ny, 0:nx]
        design = np.column_stack([g[..., 0].ravel(), g[..., 1].ravel(), np.ones(nx * ny)])
        coef, *_ = np.linalg.lstsq(design, np.column_stack([cols.ravel(), rows.ravel()]), rcond=None)
        xy = np.atleast_2d(np.asarray(xy, float))
        return np.column_stack([xy, np.ones(len(xy))]) @ coef

    def covers(self, xy) -> np.ndarray:
        """Whether scene points (n, 2) lie inside the window read (data or not)."""
        ny, nx = self.valid.shape
        ij = self._indices(xy)
        return (ij[:, 0] >= 0) & (ij[:, 0] <= nx - 1) & (ij[:, 1] >= 0) & (ij[:, 1] <= ny - 1)

    def has_data(self, xy) -> np.ndarray:
        """Whether scene points (n, 2) lie inside the window over data: the four pixels around each are valid."""
        ny, nx = self.valid.shape
        ij = self._indices(xy)
        inside = self.covers(xy)
        c0 = np.clip(np.floor(ij[:, 0]).astype(int), 0, nx - 2)
        r0 = np.clip(np.floor(ij[:, 1]).astype(int), 0, ny - 2)
        v = self.valid
        ok = v[r0, c0] & v[r0, c0 + 1] & v[r0 + 1, c0] & v[r0 + 1, c0 + 1]
        return inside & ok


class DemSource:
    """An open DEM: its CRS and geographic chain checked, pixel blocks read on demand (:meth:`read`); closed with
    :meth:`close`. The arguments are :func:`load_dem`'s."""

    def __init__(self, path, body: str, ecef_to_enu, enu_to_ecef, vertical_datum: str, datum_height_m: float = 0.0,
                 z_scale: float = 1.0, band: int = 1):
        import rasterio
        from pyproj import CRS

        path = Path(path)
        if not path.is_file():
            raise TerrainError(f"{path}: no such file")
        if vertical_datum not in VERTICAL_DATUMS:
            raise TerrainError(f"vertical_datum: one of {', '.join(VERTICAL_DATUMS)}, got {vertical_datum!r}")
        if vertical_datum == "ellipsoid" and datum_height_m:
            raise TerrainError("datum_height_m: only with a geoid or areoid vertical datum")
        if (vertical_datum, body) in (("geoid", "mars"), ("areoid", "earth")):
            raise TerrainError(f"vertical_datum: {vertical_datum!r} is not a datum of {body}")
        try:
            src = rasterio.open(path)
        except Exception as exc:  # rasterio raises RasterioIOError and others for unreadable files
            raise TerrainError(f"{path}: cannot read raster ({type(exc).__name__}: {exc})") from None
        try:
            if src.crs is None:
                raise TerrainError(f"{path}: the raster has no CRS; a DEM must be georeferenced")
            if not 1 <= band <= src.count:
                raise TerrainError(f"{path}: band {band} not in 1..{src.count}")
            crs = CRS.from_wkt(src.crs.to_wkt())
            raster_body = crs_body(crs, path)
            if raster_body != body:
                raise TerrainError(f"{path}: the raster's CRS {crs.name!r} is on {raster_body.capitalize()}, "
                                   f"the scenario flies on {body.capitalize()}")
        except TerrainError:
            src.close()
            raise
        self.src, self.crs, self.body, self.path = src, crs, raster_body, path
        self.geo = CrsGeodetic(crs, path)
        self.ecef_to_enu, self.enu_to_ecef = ecef_to_enu, enu_to_ecef
        self.datum_height_m, self.z_scale, self.band = float(datum_height_m), float(z_scale), int(band)
        self.width, self.height = src.width, src.height

    def close(self) -> None:
        self.src.close()

    def pixel_of(self, enu_xy) -> np.ndarray:
        """(n, 2) fractional (column, row) of scene points (n, 2) on the ground (z = 0), pixel centres at .5."""
        xy = np.atleast_2d(np.asarray(enu_xy, float))
        geo = self.geo
        lat, lon, _ = ecef_to_geodetic(geo.a, geo.b, self.enu_to_ecef(np.column_stack([xy, np.zeros(len(xy))])))
        cx, cy = geo.from_geodetic(lat, lon)
        if not (np.all(np.isfinite(cx)) and np.all(np.isfinite(cy))):
            raise TerrainError(f"{self.path}: the scene's window does not project into the raster's CRS "
                               f"{self.crs.name!r}")
        inv = ~self.src.transform
        return np.column_stack([inv.a * cx + inv.b * cy + inv.c, inv.d * cx + inv.e * cy + inv.f])

    def window_for(self, window_enu_m) -> tuple[int, int, int, int]:
        """The pixel block (c_lo, r_lo, c_hi, r_hi), ends excluded, whose centres cover a scene rectangle
        (x0, x1, y0, y1), one pixel more around it, clipped to the raster."""
        x0, x1, y0, y1 = (float(v) for v in window_enu_m)
        s = np.linspace(0.0, 1.0, _EDGE_POINTS)
        ex = np.concatenate([x0 + (x1 - x0) * s, np.full_like(s, x1), x1 - (x1 - x0) * s, np.full_like(s, x0)])
        ey = np.concatenate([np.full_like(s, y0), y0 + (y1 - y0) * s, np.full_like(s, y1), y1 - (y1 - y0) * s])
        cr = self.pixel_of(np.column_stack([ex, ey]))
        c_lo, r_lo = math.floor(cr[:, 0].min() - 0.5) - 1, math.floor(cr[:, 1].min() - 0.5) - 1
        c_hi, r_hi = math.ceil(cr[:, 0].max() - 0.5) + 2, math.ceil(cr[:, 1].max() - 0.5) + 2
        return max(c_lo, 0), max(r_lo, 0), min(c_hi, self.width), min(r_hi, self.height)

    def read(self, c_lo: int, r_lo: int, c_hi: int, r_hi: int) -> DemPatch | None:
        """The pixel block c_lo..c_hi - 1 by r_lo..r_hi - 1 as a DemPatch; None when it holds no pixel square
        with data."""
        from rasterio.windows import Window

        path = self.path
        if c_hi - c_lo < 2 or r_hi - r_lo < 2:
            return None
        if (c_hi - c_lo) * (r_hi - r_lo) > MAX_GRID_SAMPLES:
            raise TerrainError(f"{path}: the window of {c_hi - c_lo} x {r_hi - r_lo} pixels exceeds the limit of "
                               f"{MAX_GRID_SAMPLES}")
        window = Window(c_lo, r_lo, c_hi - c_lo, r_hi - r_lo)
        raw = self.src.read(self.band, window=window, masked=True)
        t = self.src.window_transform(window)
        z = np.ma.filled(raw.astype(np.float64), np.nan)
        valid = ~np.ma.getmaskarray(raw) & np.isfinite(z)
        ny, nx = z.shape
        rows, cols = np.mgrid[0:ny, 0:nx]
        cc, rr = cols.ravel() + 0.5, rows.ravel() + 0.5
        px, py = t.c + t.a * cc + t.b * rr, t.f + t.d * cc + t.e * rr
        geo = self.geo
        lat, lon = geo.to_geodetic(px, py)
        h = np.where(valid.ravel(), z.ravel() * self.z_scale, 0.0) + self.datum_height_m
        enu = np.asarray(self.ecef_to_enu(geodetic_to_ecef(geo.a, geo.b, lat, lon, h)), float).reshape(ny, nx, 3)
        mesh = _grid_mesh(enu, valid)
        if mesh is None:
            return None
        grid = enu.copy()
        grid[..., 2][~valid] = np.nan
        spacing = np.hypot(*(enu[0, 1, :2] - enu[0, 0, :2]))
        return DemPatch(mesh, grid, valid, self.body, self.crs.name, float(spacing))


def load_dem(path, body: str, ecef_to_enu, enu_to_ecef, window_enu_m, vertical_datum: str,
             datum_height_m: float = 0.0, z_scale: float = 1.0, band: int = 1) -> DemPatch:
    """The window of a DEM covering a scene rectangle, as a mesh in the scene frame.

    Parameters
    ----------
    path : str or Path
        A raster GDAL reads (GeoTIFF, ...) with a CRS.
    body : "earth" or "mars"
        The scene's planet; the raster's CRS must be on it.
    ecef_to_enu, enu_to_ecef : callable (n, 3) -> (n, 3)
        The scene frame: metres in the planet's Earth-centred frame to scene metres, and back.
    window_enu_m : (x0, x1, y0, y1)
        Scene rectangle to cover, m.
    vertical_datum : "ellipsoid", "geoid" or "areoid"
        What the raster's heights are above: the CRS's ellipsoid (or sphere), or a geoid or areoid
        ``datum_height_m`` above it over the scene.
    z_scale : float
        Height = raw * z_scale above the datum.
    band : int
        Raster band (1-based).
    """
    src = DemSource(path, body, ecef_to_enu, enu_to_ecef, vertical_datum, datum_height_m, z_scale, band)
    try:
        c_lo, r_lo, c_hi, r_hi = src.window_for(window_enu_m)
        if c_hi - c_lo < 2 or r_hi - r_lo < 2:
            x0, x1, y0, y1 = (float(v) for v in window_enu_m)
            raise TerrainError(f"{src.path}: the raster does not cover the scene's window ({x0:.0f}..{x1:.0f}, "
                               f"{y0:.0f}..{y1:.0f}) m around the origin")
        patch = src.read(c_lo, r_lo, c_hi, r_hi)
        if patch is None:
            raise TerrainError(f"{src.path}: no data in the scene's window")
        return patch
    finally:
        src.close()


class DemTiling:
    """Tiles of ``tile_px`` pixels of an open DEM (a DemSource): tile (a, b) is the pixel block of columns
    a tile_px .. (a + 1) tile_px and rows b tile_px .. (b + 1) tile_px, ends included, so two tiles share their
    edge pixels and the seams match exactly. The interface of terrain.tiles.Tiling."""

    def __init__(self, source: DemSource, tile_px: int):
        self.source, self.tile_px = source, int(tile_px)

    def tile_mesh(self, a: int, b: int) -> trimesh.Trimesh | None:
        n, s = self.tile_px, self.source
        patch = s.read(max(a * n, 0), max(b * n, 0), min((a + 1) * n + 1, s.width), min((b + 1) * n + 1, s.height))
        return None if patch is None else patch.mesh

    def tiles_near(self, points_xy, radius_m: float) -> set[tuple[int, int]]:
        pts = np.atleast_2d(np.asarray(points_xy, float))
        corners = np.concatenate([pts + [dx, dy] for dx in (-radius_m, radius_m) for dy in (-radius_m, radius_m)])
        cr = self.source.pixel_of(corners).reshape(4, len(pts), 2)
        lo = np.floor(cr.min(axis=0) / self.tile_px).astype(int)
        hi = np.floor(cr.max(axis=0) / self.tile_px).astype(int)
        na, nb = (self.source.width - 1) // self.tile_px, (self.source.height - 1) // self.tile_px
        out = set()
        for (a0, b0), (a1, b1) in zip(lo, hi, strict=True):
            out.update((a, b) for a in range(max(a0, 0), min(a1, na) + 1) for b in range(max(b0, 0), min(b1, nb) + 1))
        return out


def _grid_mesh(enu: np.ndarray, valid: np.ndarray) -> trimesh.Trimesh | None:
    """Two triangles per pixel square whose four corners have data, over the pixel centres (ny, nx, 3); None
    without one."""
    ny, nx = valid.shape
    idx = np.arange(ny * nx).reshape(ny, nx)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    v = valid.ravel()
    keep = v[a] & v[b] & v[c] & v[d]
    if not np.any(keep):
        return None
    faces = np.concatenate([np.column_stack([a, c, b])[keep], np.column_stack([b, c, d])[keep]])
    # the raster's rows run south: (a, c, b) turns counter-clockwise seen from above when x east, y north;
    # make every normal point up whatever the raster's orientation
    verts = enu.reshape(-1, 3)
    n = np.cross(verts[faces[:, 1]] - verts[faces[:, 0]], verts[faces[:, 2]] - verts[faces[:, 0]])
    flip = n[:, 2] < 0
    faces[flip] = faces[flip][:, ::-1]
    mesh = trimesh.Trimesh(verts, faces, process=False)
    mesh.remove_unreferenced_vertices()
    return mesh
