"""Buildings from footprints: the polygons and heights of a GeoJSON file, placed in the scene through their CRS
and extruded onto the ground under them.

A GeoJSON file holds longitude and latitude on WGS84 (RFC 7946); a file of Mars footprints names its CRS (an
IAU Mars 2015 one) in the layer, its coordinates in that CRS's (x, y) order. Each Polygon or MultiPolygon
feature is one building of the height in its ``height_property`` (metres from the ground), or the layer's
default; its outer ring is extruded and its inner rings (courtyards) cut out of the prism, walls facing into
them: each inner ring is bridged to a vertex of the outer ring it can see (the nearest), and the resulting ring
is ear clipped into the roof and the floor (Eberly, "Triangulation by Ear Clipping", Geometric Tools 2002,
sec. 3, takes the bridge's vertex by a ray cast instead of the nearest one it sees). A building stands on the
lowest ground under its corners, its walls sunk ``sink_m`` into it so that no gap opens on a slope, and its roof
is flat at that ground plus its height. Every failure is a :class:`TerrainError` naming the file and the feature.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import trimesh

from terrain.dem import CrsGeodetic, crs_body, geodetic_to_ecef
from terrain.errors import TerrainError


def read_geojson(path, height_property: str = "height", default_height_m: float | None = None):
    """The polygons and heights (m) of a GeoJSON file's Polygon and MultiPolygon features: each polygon a list of
    its rings, the outer first, then its inner rings (holes), each (n, 2) in the file's coordinates, unclosed."""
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
                poly_rings = [np.asarray(r, float)[:, :2] for r in poly]
            except (TypeError, IndexError, ValueError):
                poly_rings = []
            if not poly_rings:
                raise TerrainError(f"{path}: features.{k}.geometry: not a polygon's coordinates")
            out = []
            for ring in poly_rings:
                if len(ring) > 1 and np.all(ring[0] == ring[-1]):
                    ring = ring[:-1]
                if len(ring) < 3 or not np.all(np.isfinite(ring)):
                    raise TerrainError(f"{path}: features.{k}.geometry: a ring needs three finite corners")
                out.append(ring)
            for ring in out[1:]:
                if not np.all(_in_ring(ring, out[0])):
                    raise TerrainError(f"{path}: features.{k}.geometry: an inner ring leaves its outer ring")
            rings.append(out)
            heights.append(h)
    if not rings:
        raise TerrainError(f"{path}: no Polygon or MultiPolygon feature")
    return rings, np.asarray(heights)


def project_rings(rings, crs, body: str, ecef_to_enu, path) -> list:
    """Rings in ``crs`` (a pyproj CRS or its name; x, y in GDAL's order) as scene (x, y) metres; polygons (lists of
    rings, :func:`read_geojson`) come back as polygons."""
    from pyproj import CRS

    if rings and isinstance(rings[0], list | tuple):
        flat = project_rings([r for poly in rings for r in poly], crs, body, ecef_to_enu, path)
        ends = np.cumsum([len(poly) for poly in rings])
        return [flat[e - len(poly):e] for poly, e in zip(rings, ends, strict=True)]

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
    return _clip(ring, idx)


def _clip(ring: np.ndarray, idx: list) -> np.ndarray:
    """Ear clipping of the polygon ``ring[idx]`` (counter-clockwise; a bridged ring repeats the points at its
    bridges' ends, which do not block an ear whose corner they are): triangles of indices into ``ring``."""
    idx = list(idx)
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
            others = others[~(np.all(others == a, axis=1) | np.all(others == b, axis=1) | np.all(others == c, axis=1))]
            if len(others) and np.any(_inside(others, a, b, c)):
                continue
            tris.append((i0, i1, i2))
            del idx[k]
            break
        else:  # no ear (a degenerate ring): fan the rest
            break
    tris.extend((idx[0], idx[j], idx[j + 1]) for j in range(1, len(idx) - 1))
    return np.asarray(tris, int)


def _in_ring(p: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """(n,) bool: the points p (n, 2) inside the ring (m, 2) (crossings of a ray towards +x, all edges at once)."""
    a, b = ring, np.roll(ring, -1, axis=0)
    px, py = p[:, :1], p[:, 1:2]
    crosses = (a[None, :, 1] > py) != (b[None, :, 1] > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a[None, :, 0] + (py - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (b[None, :, 1] - a[None, :, 1])
    return np.count_nonzero(crosses & (px < x), axis=1) % 2 == 1


def _signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _crossing(p, q, a, b) -> np.ndarray:
    """(m,) bool: the segment p-q (2,) properly crosses the segments a-b (m, 2) (touching at an end is not)."""
    def orient(u, v, w):
        return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])

    d1, d2 = orient(a, b, p[None]), orient(a, b, q[None])
    d3, d4 = orient(p[None], q[None], a), orient(p[None], q[None], b)
    return (d1 * d2 < 0) & (d3 * d4 < 0)


def _bridge(rings: list[np.ndarray]) -> np.ndarray:
    """The vertex indices (into the rings concatenated: outer counter-clockwise, holes clockwise) of one ring that
    joins each hole to the outer ring (or to a hole joined before) by a bridge there and back: the hole's vertex of
    largest x to the nearest vertex of the ring so far that it sees (the bridge crosses no edge)."""
    starts = np.cumsum([0] + [len(r) for r in rings])
    pts = np.concatenate(rings)
    edges = [(np.arange(s, e), np.roll(np.arange(s, e), -1)) for s, e in itertools.pairwise(starts)]
    ea = np.concatenate([pts[i] for i, _ in edges])
    eb = np.concatenate([pts[j] for _, j in edges])
    merged = list(range(starts[1]))
    for h in sorted(range(1, len(rings)), key=lambda k: -rings[k][:, 0].max()):
        idx = np.arange(starts[h], starts[h + 1])
        m = int(idx[np.argmax(pts[idx, 0])])
        cand = np.array(merged)
        order = cand[np.argsort(np.hypot(*(pts[cand] - pts[m]).T), kind="stable")]
        for v in order:
            if not np.any(_crossing(pts[m], pts[v], ea, eb)):
                break
        else:
            raise TerrainError("an inner ring sees no vertex of its outer ring")
        ea, eb = np.vstack([ea, pts[m]]), np.vstack([eb, pts[v]])  # a later bridge may not cross this one
        at = merged.index(int(v))
        k = int(np.flatnonzero(idx == m)[0])
        hole = list(np.roll(idx, -k)) + [m]
        merged[at + 1:at + 1] = hole + [int(v)]
    return np.asarray(merged, int)


def _inside(p: np.ndarray, a, b, c) -> np.ndarray:
    def side(u, v):
        return (v[0] - u[0]) * (p[:, 1] - u[1]) - (v[1] - u[1]) * (p[:, 0] - u[0])

    return (side(a, b) >= 0) & (side(b, c) >= 0) & (side(c, a) >= 0)


def extrude(rings_xy, heights_m, ground_height, sink_m: float = 0.1, path="footprints") -> trimesh.Trimesh:
    """Closed prisms of the rings (scene (x, y), m) standing on ``ground_height`` ((n, 2) -> (n,) m, NaN off the
    ground): the lowest ground under a ring's corners, minus ``sink_m``, to that ground plus its height. A building
    may be a polygon, a list of its rings (the outer, then holes cut out of the prism)."""
    polys = [[np.asarray(r, float) for r in p] if isinstance(p, list | tuple) else [np.asarray(p, float)]
             for p in rings_xy]
    verts, faces, off = [], [], 0
    ground = np.asarray(ground_height(np.concatenate([p[0] for p in polys])), float)
    starts = np.cumsum([0] + [len(p[0]) for p in polys])
    for k, (poly, h) in enumerate(zip(polys, heights_m, strict=True)):
        g = ground[starts[k]:starts[k + 1]]
        if not np.all(np.isfinite(g)):
            raise TerrainError(f"{path}: building {k} stands off the terrain (no ground under a corner)")
        # the outer ring counter-clockwise, the holes clockwise: every wall's normal points out of the building
        rings = [r[::-1] if (_signed_area(r) < 0) == (q == 0) else r for q, r in enumerate(poly)]
        ring = np.concatenate(rings)
        n = len(ring)
        base, top = float(g.min()) - sink_m, float(g.min()) + float(h)
        v = np.concatenate([np.column_stack([ring, np.full(n, base)]), np.column_stack([ring, np.full(n, top)])])
        try:
            roof = _ear_clip(ring) if len(rings) == 1 else _clip(ring, _bridge(rings))
        except TerrainError as err:
            raise TerrainError(f"{path}: building {k}: {err}") from None
        first = np.cumsum([0] + [len(r) for r in rings])
        i = np.arange(n)
        j = np.concatenate([np.roll(np.arange(a, b), -1) for a, b in itertools.pairwise(first)])
        walls = np.concatenate([np.column_stack([i, j, j + n]), np.column_stack([i, j + n, i + n])])
        faces.append(np.concatenate([roof + n, roof[:, ::-1], walls]) + off)
        verts.append(v)
        off += 2 * n
    return trimesh.Trimesh(np.concatenate(verts), np.concatenate(faces), process=False)
