"""The array altimeter and terrain mapping (landing paper, Sec. IV and Figs. 3-4, 12, 14).

From the beat signals of every receive element over a frame's ramps:

1. :func:`range_cube`: a windowed, zero-padded range FFT per element and ramp; per range bin the column
   across elements is the spatial snapshot (the ramps are its snapshots).
2. :func:`beam_profiles`: a digital beam steered to any set of look directions (Fig. 4's sweep); per look
   direction the range profile of the beam's output power and its *directivity ratio* rho (beam power over
   the total power the array receives in that bin, 1 for a lone scatterer on the beam axis, about the
   sidelobe level for a return leaking in from elsewhere).
3. :func:`first_return`: the first strong return of a profile (strong: above the threshold and arriving
   through the main lobe, rho >= ``min_rho``). Its range comes from a least-squares fit of the two
   shapes a return can have: a point scatterer, A K(r - r0), K the window's power response, and the
   edge of a surface, A C(r - r0), C the cumulative of K (the expected profile of uniform scatterers
   starting at r0). The point fit must be clearly better (residual under a quarter) to win, because
   speckle makes a surface's edge ragged.
4. :func:`array_altitude`: the leading edge of the beam steered along true nadir (pitch and roll from
   the attitude given from outside), each candidate return checked by its direction, and measured on
   up and down ramps separately so that Doppler cancels (and gives the radial velocity). A surface's
   edge is refined by a maximum-likelihood fit (exponential speckle statistics) of the profile a level
   plane gives in that beam (:func:`flat_surface_profile`), which holds on a single look.
5. :func:`discrete_returns`: the strong peaks of the element-averaged range profile, each located in
   direction by 2-D MUSIC or ESPRIT on its range bin's snapshots, then classified ground or obstacle by
   its height above the ground the array altimeter measured.
6. :func:`beam_sweep` (3-D points), :func:`fit_plane` / :func:`ground_inclination` (slope, aspect: by
   default :func:`fit_plane_model`, a maximum-likelihood fit of a tilted plane's expected range-angle
   covariance, :func:`plane_covariance_model`, to the cube, with its Cramer-Rao bound; or from the
   direction of the ground's first return, the foot of the perpendicular, or from a plane fit to sweep
   points) and :func:`height_map` (a gridded terrain height map with its seen cells).

Looks: a frame's ramps are independent speckle looks only as far as the geometry changes over the
frame. Scatterers belong to the terrain; for a hovering aircraft the speckle of a frame is frozen (one
look). :func:`radar.scenes.plane_scatterer_paths` takes the aircraft's velocity, and
:func:`radar.synthesis.beat_signal` then moves the geometry over the frame (each path's delay rate).

The analytic scenes for tests and figures and the reference beat signal live in :mod:`radar.scenes`;
they are re-exported here for the callers that import them from this package (new code imports them from
:mod:`radar.scenes`).

Near-field geometry: the beams and the DOA search steer plane waves; a discrete return's direction is
polished with the spherical-wave steering at its range (:mod:`radar.imaging.obstacles`).

Phase convention: the spatial phase of a bin and the cube's ``carrier_hz``, up and down ramps, I/Q and
real samples, as :mod:`radar.imaging.cube` states it.

Frames: body FRD; scene East-North-Up. :func:`body_to_scene` is the rotation from the attitude (roll,
pitch, yaw in the aerospace z-y-x order, yaw from North towards East).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from radar.array import azel_from_direction, direction_from_azel
from radar.errors import ConfigError
from radar.frames import body_to_scene, true_nadir_body
from radar.imaging.altimeter import AltitudeEstimate, array_altitude, flat_surface_profile, single_antenna_range
from radar.imaging.beams import (
    SweepPoints,
    beam_profiles,
    beam_sweep,
    first_return,
    look_directions,
    noise_floor,
)
from radar.imaging.cube import RangeCube, range_cube
from radar.imaging.inclination import (
    PlaneFit,
    fit_plane,
    fit_plane_model,
    ground_inclination,
    plane_covariance_model,
)
from radar.imaging.obstacles import RETURN_CLASSES, DiscreteReturns, discrete_returns
from radar.scenes import (
    FIG12_AZEL_DEG,
    FIG12_RANGES_M,
    FIG12_SNR_DB,
    fig12_paths,
    plane_scatterer_paths,
    point_scatterer_paths,
    reference_beat_signal,
    speckle_looks,
    specular_plane_path,
)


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


__all__ = [
    "FIG12_AZEL_DEG",
    "FIG12_RANGES_M",
    "FIG12_SNR_DB",
    "RETURN_CLASSES",
    "AltitudeEstimate",
    "DiscreteReturns",
    "PlaneFit",
    "RangeCube",
    "SweepPoints",
    "TerrainMap",
    "array_altitude",
    "azel_from_direction",
    "beam_profiles",
    "beam_sweep",
    "body_to_scene",
    "direction_from_azel",
    "discrete_returns",
    "fig12_paths",
    "first_return",
    "fit_plane",
    "fit_plane_model",
    "flat_surface_profile",
    "ground_inclination",
    "height_map",
    "look_directions",
    "noise_floor",
    "plane_covariance_model",
    "plane_scatterer_paths",
    "point_scatterer_paths",
    "range_cube",
    "reference_beat_signal",
    "single_antenna_range",
    "speckle_looks",
    "specular_plane_path",
    "true_nadir_body",
]
