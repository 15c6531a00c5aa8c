"""Loaders: mesh files through trimesh (OBJ, STL, PLY, GLB) and height rasters (``.npy``, 16-bit PNG,
GeoTIFF) with an origin and a pixel size. Every failure raises :class:`TerrainError` naming the file.

Raster convention: row 0 is the northern edge (as images and GeoTIFFs store it), so a raster of shape
(ny, nx) with ``origin`` = scene (x, y) of the centre of its upper-left pixel covers
x = origin_x + j * pixel_m, y = origin_y - i * pixel_m. The returned :class:`HeightField` is flipped to
rows along +y.

Meshes are cleaned of degenerate and duplicate faces (terrain.scene.clean_mesh, with a warning counting
them), and a binary STL's length is checked against the triangle count in its header before trimesh reads
it, so a truncated file is named as such.

GeoTIFFs are read with Pillow (single-band 16-bit integer or 32-bit float, uncompressed or with a codec
Pillow has); the GeoTIFF tags ModelPixelScale (33550) and ModelTiepoint (33922) give the pixel size and
origin when the caller gives none. Projections are not interpreted: coordinates are taken as metres.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import trimesh

from terrain.errors import TerrainError
from terrain.generators import MAX_GRID_SAMPLES, HeightField
from terrain.scene import clean_mesh

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".glb", ".gltf", ".off")
RASTER_SUFFIXES = (".npy", ".png", ".tif", ".tiff")
_TAG_PIXEL_SCALE = 33550
_TAG_TIEPOINT = 33922
_TAG_GDAL_NODATA = 42113


def load_mesh(path) -> trimesh.Trimesh:
    """A triangle mesh from a file (all geometry of a multi-mesh file such as GLB, concatenated)."""
    path = Path(path)
    if not path.is_file():
        raise TerrainError(f"{path}: no such file")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise TerrainError(f"{path}: unknown mesh format {path.suffix!r}; expected one of {MESH_SUFFIXES}")
    if path.suffix.lower() == ".stl":
        _check_stl(path)
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except ImportError:  # trimesh reaching for an optional decoder: the file is not what its suffix says
        raise TerrainError(f"{path}: cannot read mesh (corrupt, or not a {path.suffix} file)") from None
    except Exception as exc:  # trimesh raises many types for corrupt files
        raise TerrainError(f"{path}: cannot read mesh ({type(exc).__name__}: {exc})") from None
    if not isinstance(mesh, trimesh.Trimesh):
        raise TerrainError(f"{path}: no triangle mesh in the file")
    return clean_mesh(mesh, str(path))


def _check_stl(path: Path) -> None:
    """A binary STL is an 80-byte header, a uint32 triangle count n and 50 bytes a triangle: a file that does
    not start with ``solid`` (ASCII STL) must be exactly 84 + 50 n bytes long."""
    size = path.stat().st_size
    with open(path, "rb") as f:
        head = f.read(84)
    if size >= 84:
        (n,) = struct.unpack_from("<I", head, 80)
        if size == 84 + 50 * n:
            return  # binary, whole (some binary headers start with "solid" too)
    if head.lstrip()[:5].lower() == b"solid":
        return  # ASCII: trimesh's parser names what is wrong
    if size < 84:
        raise TerrainError(f"{path}: truncated binary STL ({size} bytes, shorter than its 84-byte header)")
    raise TerrainError(f"{path}: truncated binary STL (its header counts {n} triangles, {84 + 50 * n} bytes; "
                       f"the file has {size})")


def load_heightfield(path, pixel_m: float | None = None, origin=None, z_scale: float = 1.0,
                     z_offset_m: float = 0.0, nodata: float | None = None) -> HeightField:
    """A height raster as a :class:`HeightField`.

    Parameters
    ----------
    path : str or Path
        ``.npy`` (2-D numeric array), ``.png`` (16-bit or 8-bit greyscale), ``.tif``/``.tiff``.
    pixel_m : float, metres
        Grid spacing; required unless a GeoTIFF carries ModelPixelScale.
    origin : (2,) float, metres
        Scene (x, y) of the centre of the upper-left pixel; default from GeoTIFF tags, else (0, 0).
    z_scale, z_offset_m : float
        Height = raw * z_scale + z_offset_m (e.g. z_scale = 0.1 for decimetre PNGs).
    nodata : float or None
        Raw value meaning "no data" (GDAL_NODATA is honoured for GeoTIFFs); any such sample is an error.
    """
    path = Path(path)
    if not path.is_file():
        raise TerrainError(f"{path}: no such file")
    suffix = path.suffix.lower()
    tags: dict = {}
    if suffix == ".npy":
        try:
            raw = np.load(path, allow_pickle=False)
        except Exception as exc:
            raise TerrainError(f"{path}: cannot read array ({type(exc).__name__}: {exc})") from None
    elif suffix in (".png", ".tif", ".tiff"):
        raw, tags = _read_image(path)
    else:
        raise TerrainError(f"{path}: unknown raster format {suffix!r}; expected one of {RASTER_SUFFIXES}")
    if raw.ndim != 2 or min(raw.shape) < 2:
        raise TerrainError(f"{path}: need a single-band 2-D raster of at least 2 x 2, got shape {raw.shape}")
    if raw.size > MAX_GRID_SAMPLES:
        raise TerrainError(f"{path}: {raw.size} samples exceed the limit of {MAX_GRID_SAMPLES}")
    if not np.issubdtype(raw.dtype, np.number) or np.iscomplexobj(raw):
        raise TerrainError(f"{path}: raster must hold real numbers, got {raw.dtype}")
    z = raw.astype(np.float64)
    if nodata is None and _TAG_GDAL_NODATA in tags:
        try:
            nodata = float(str(tags[_TAG_GDAL_NODATA]).strip("\x00 "))
        except ValueError:
            nodata = None
    if nodata is not None and np.any(z == nodata):
        raise TerrainError(f"{path}: {int(np.sum(z == nodata))} no-data samples (value {nodata})")
    if not np.all(np.isfinite(z)):
        raise TerrainError(f"{path}: {int(np.sum(~np.isfinite(z)))} non-finite heights")
    if pixel_m is None and _TAG_PIXEL_SCALE in tags:
        scale = tags[_TAG_PIXEL_SCALE]
        if abs(float(scale[0]) - float(scale[1])) > 1e-9 * abs(float(scale[0])):
            raise TerrainError(f"{path}: non-square pixels {scale[:2]} are not supported")
        pixel_m = float(scale[0])
    if pixel_m is None:
        raise TerrainError(f"{path}: pixel_m is required (the file does not carry a pixel size)")
    if not (np.isfinite(pixel_m) and pixel_m > 0):
        raise TerrainError(f"pixel_m: must be positive, got {pixel_m}")
    if origin is None and _TAG_TIEPOINT in tags:
        tp = [float(v) for v in tags[_TAG_TIEPOINT]]
        # tie point (i, j, k) -> (x, y, z) refers to the raster corner; shift to the pixel centre
        origin = (tp[3] + (0.5 - tp[0]) * pixel_m, tp[4] - (0.5 - tp[1]) * pixel_m)
    if origin is None:
        origin = (0.0, 0.0)
    ox, oy = float(origin[0]), float(origin[1])
    z = z[::-1] * z_scale + z_offset_m
    ny = z.shape[0]
    return HeightField(np.ascontiguousarray(z), (ox, oy - (ny - 1) * pixel_m), float(pixel_m))


def _read_image(path: Path):
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - pillow ships with the project's environment
        raise TerrainError(f"{path}: reading PNG/TIFF needs Pillow, which is not installed") from None
    try:
        with Image.open(path) as im:
            im.load()
            tags = dict(getattr(im, "tag_v2", {}) or {})
            if im.mode in ("RGB", "RGBA", "P", "CMYK"):
                raise TerrainError(f"{path}: colour image (mode {im.mode}); need a single-band height raster")
            arr = np.array(im)
    except TerrainError:
        raise
    except Exception as exc:
        raise TerrainError(f"{path}: cannot read image ({type(exc).__name__}: {exc})") from None
    return arr, tags
