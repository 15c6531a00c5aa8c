"""Buildings from footprints: the polygons and heights of a GeoJSON file, placed in the scene through their CRS
and extruded onto the ground under them.

A GeoJSON file holds longitude and latitude on WGS84 (RFC 7946); a file of Mars footprints names its CRS (an
IAU Mars 2015 one) in the layer, its coordinates in that CRS's (x, y) order. Each Polygon or MultiPolygon
feature is one building of the height in its ``height_property`` (metres from the ground), or the layer's
default; its outer ring is extruded (inner rings, courtyards, are not cut out). A building stands on the
lowest ground under its corners, its walls sunk ``sink_m`` into it so that no gap opens on a slope, and its roof
is flat at that ground plus its height. Every failure is a :class:`TerrainError` naming the file and the feature.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import trimesh

from terrain.dem import CrsGeodetic, crs_body, geodetic_to_ecef
from terrain.errors import TerrainError


def read_geojson(path, height_property: str = "height", default_height_m: float | None = None):
    """The outer rings (each (n, 2) in the file's coordinates, unclosed) and heights (m) of a GeoJSON file's
    Polygon and MultiPolygon features."""
    path = Path(path)
    if not path.is_file():
        raise TerrainError(f"{path}: no such file")
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise TerrainError(f"{path}: cannot read GeoJSON ({type(exc).__name__}: {exc})") from None
    feats = data.get("features") if isinstance(data, dict) else None
    if data.get("type") == "Feature" if isinstance(data, dict) else False:
        feats = [data]
    if not isinstance(feats, list):
        raise TerrainError(f"{path}: not a GeoJSON FeatureCollection")
    rings, heights = [], []
    for k, f in enumerate(feats):
        geom = (f or {}).get("geometry") or {}
        kind = geom.get("type")
        if kind not in ("Polygon", "MultiPolygon"):
            continue
        props = f.get("properties") or {}
        h = props.get(height_property, default_height_m)
        try:
            h = float(h)
        except (TypeError, ValueError):
            raise TerrainError(f"{path}: features.{k}.properties.{height_property}: need a height in metres, "
                               f"got {h!r}") from None
        if not (np.isfinite(h) and h > 0):
            raise TerrainError(f"{path}: features.{k}.properties.{height_property}: must be a positive height, "
                               f"got {h}")
        polys = [geom.get("coordinates")] if kind == "Polygon" else geom.get("coordinates")
        for poly in polys or []:
            try:
                ring = np.asarray(poly[0], float)[:, :2]
            except (TypeError, IndexError, ValueError):
                raise TerrainError(f"{path}: features.{k}.geometry: not a polygon's coordinates") from None
            if len(ring) > 1 and np.all(ring[0] == ring[-1]):
                ring = ring[:-1]
            if len(ring) < 3 or not np.all(np.isfinite(ring)):
                raise TerrainError(f"{path}: features.{k}.geometry: a ring needs three finite corners")
            rings.append(ring)
            heights.append(h)
    if not rings:
        raise TerrainError(f"{path}: no Polygon or MultiPolygon feature")
    return rings, np.asarray(heights)


def project_rings(rings, crs, body: str, ecef_to_enu, path) -> list[np.ndarray]:
    """Rings in ``crs`` (a pyproj CRS or its name; x, y in GDAL's order) as scene (x, y) metres."""
    from pyproj import CRS

    crs = CRS(crs)
    raster_body = crs_body(crs, path)
    if raster_body != body:
        raise TerrainError(f"{path}: the footprints' CRS {crs.name!r} is on {raster_body.capitalize()}, the "
                           f"scenario flies on {body.capitalize()}")
    geo = CrsGeodetic(crs, path)
    pts = np.concatenate(rings)
    lat, lon = geo.to_geodetic(pts[:, 0], pts[:, 1])
    xy = np.asarray(ecef_to_enu(geodetic_to_ecef(geo.a, geo.b, lat, lon, np.zeros(len(pts)))), float)[:, :2]
    return np.split(xy, np.cumsum([len(r) for r in rings])[:-1])


def _ear_clip(ring: np.ndarray) -> np.ndarray:
    """(n - 2, 3) triangles of a simple counter-clockwise polygon (n, 2), by ear clipping."""
    idx = list(range(len(ring)))
    tris = []
    guard = 0
    while len(idx) > 3 and guard < 10 * len(ring) ** 2:
        guard += 1
        n = len(idx)
        for k in range(n):
            i0, i1, i2 = idx[k - 1], idx[k], idx[(k + 1) % n]
            a, b, c = ring[i0], ring[i1], ring[i2]
            if (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) <= 0:
                continue  # reflex corner
            others = ring[[j for j in idx if j not in (i0, i1, i2)]]
            if len(others) and np.any(_inside(others, a, b, c)):
                continue
            tris.append((i0, i1, i2))
            del idx[k]
            break
        else:  # no ear (a degenerate ring): fan the rest
            break
    tris.extend((idx[0], idx[j], idx[j + 1]) for j in range(1, len(idx) - 1))
    return np.asarray(tris, int)


def _inside(p: np.ndarray, a, b, c) -> np.ndarray:
    def side(u, v):
        return (v[0] - u[0]) * (p[:, 1] - u[1]) - (v[1] - u[1]) * (p[:, 0] - u[0])

    return (side(a, b) >= 0) & (side(b, c) >= 0) & (side(c, a) >= 0)


def extrude(rings_xy, heights_m, ground_height, sink_m: float = 0.1, path="footprints") -> trimesh.Trimesh:
    """Closed prisms of the rings (scene (x, y), m) standing on ``ground_height`` ((n, 2) -> (n,) m, NaN off the
    ground): the lowest ground under a ring's corners, minus ``sink_m``, to that ground plus its height."""
    verts, faces, off = [], [], 0
    ground = np.asarray(ground_height(np.concatenate(rings_xy)), float)
    starts = np.cumsum([0] + [len(r) for r in rings_xy])
    for k, (ring, h) in enumerate(zip(rings_xy, heights_m, strict=True)):
        g = ground[starts[k]:starts[k + 1]]
        if not np.all(np.isfinite(g)):
            raise TerrainError(f"{path}: building {k} stands off the terrain (no ground under a corner)")
        ring = np.asarray(ring, float)
        x, y = ring[:, 0], ring[:, 1]
        if 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0:
            ring = ring[::-1]
        n = len(ring)
        base, top = float(g.min()) - sink_m, float(g.min()) + float(h)
        v = np.concatenate([np.column_stack([ring, np.full(n, base)]), np.column_stack([ring, np.full(n, top)])])
        roof = _ear_clip(ring)
        i = np.arange(n)
        j = (i + 1) % n
        walls = np.concatenate([np.column_stack([i, j, j + n]), np.column_stack([i, j + n, i + n])])
        faces.append(np.concatenate([roof + n, roof[:, ::-1], walls]) + off)
        verts.append(v)
        off += 2 * n
    return trimesh.Trimesh(np.concatenate(verts), np.concatenate(faces), process=False)
