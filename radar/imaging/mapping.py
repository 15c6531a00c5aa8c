"""Terrain mapping: scene points, e.g. the first returns of a beam sweep (:func:`radar.imaging.beams.beam_sweep`),
binned into a gridded terrain height map.

:func:`height_map` -> :class:`TerrainMap`: points (P, 3), metres, East-North-Up scene, binned into square
cells of ``cell_m`` metres over East (x) and North (y); per cell the highest point seen (the first return an
altimeter sees), (nx, ny) metres, NaN where unseen, with the seen mask and the count of points per cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from radar.errors import ConfigError


@dataclass(frozen=True)
class TerrainMap:
    """Gridded terrain heights: ``x_edges`` (nx+1,), ``y_edges`` (ny+1,) metres (scene East, North),
    ``height_m`` (nx, ny) the highest point seen per cell (NaN unseen), ``seen`` (nx, ny) bool,
    ``count`` (nx, ny) int."""

    x_edges: np.ndarray
    y_edges: np.ndarray
    height_m: np.ndarray
    seen: np.ndarray
    count: np.ndarray


def height_map(points_scene, cell_m: float, x_range=None, y_range=None) -> TerrainMap:
    """Bin scene points (P, 3) into square cells of ``cell_m``; the highest point per cell is its height
    (the first return an altimeter sees). NaN points are ignored."""
    if not (cell_m > 0):
        raise ConfigError(f"cell_m: must be positive, got {cell_m!r}")
    p = np.asarray(points_scene, dtype=float)
    p = p[np.all(np.isfinite(p), axis=1)]
    if p.shape[0] == 0:
        raise ConfigError("points_scene: no finite points to map")
    xr = (p[:, 0].min(), p[:, 0].max()) if x_range is None else x_range
    yr = (p[:, 1].min(), p[:, 1].max()) if y_range is None else y_range
    nx = max(1, int(np.ceil((xr[1] - xr[0]) / cell_m)))
    ny = max(1, int(np.ceil((yr[1] - yr[0]) / cell_m)))
    xe = xr[0] + cell_m * np.arange(nx + 1)
    ye = yr[0] + cell_m * np.arange(ny + 1)
    ix = np.floor((p[:, 0] - xr[0]) / cell_m).astype(int)
    iy = np.floor((p[:, 1] - yr[0]) / cell_m).astype(int)
    ok = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
    ix, iy, z = ix[ok], iy[ok], p[ok, 2]
    h = np.full((nx, ny), -np.inf)
    np.maximum.at(h, (ix, iy), z)
    count = np.zeros((nx, ny), dtype=np.int64)
    np.add.at(count, (ix, iy), 1)
    seen = count > 0
    return TerrainMap(xe, ye, np.where(seen, h, np.nan), seen, count)


__all__ = ["TerrainMap", "height_map"]
