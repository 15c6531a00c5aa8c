"""The array altimeter and terrain mapping (landing paper, Sec. IV and Figs. 3-4, 12, 14).

From the beat signals of every receive element over a frame's ramps, (elements, ramps, samples) =
(M, R, N), each step in the module named beside it:

1. :func:`range_cube` (:mod:`radar.imaging.cube`): a windowed, zero-padded range FFT per element and ramp, the
   range cube (elements, ramps, bins) = (M, R, F); per range bin the column across elements is the spatial
   snapshot (the ramps are its snapshots).
2. :func:`beam_profiles` (:mod:`radar.imaging.beams`): a digital beam steered to any set of look directions
   (Fig. 4's sweep); per look direction the range profile of the beam's output power and its *directivity
   ratio* rho (beam power over the total power the array receives in that bin, 1 for a lone scatterer on the
   beam axis, about the sidelobe level for a return leaking in from elsewhere).
   Under interference, :mod:`radar.imaging.adaptive` makes MVDR or LCMV beams from the frame's
   interference-plus-noise covariance (``beamformer=``): the conventional response toward the look
   direction, nulls toward the interferers.
3. :func:`first_return` (:mod:`radar.imaging.beams`): the first strong return of a profile (strong: above the
   threshold and arriving through the main lobe, rho >= ``min_rho``). Its range comes from a least-squares fit
   of the two shapes a return can have: a point scatterer, A K(r - r0), K the window's power response, and the
   edge of a surface, A C(r - r0), C the cumulative of K (the expected profile of uniform scatterers starting
   at r0). The point fit must be clearly better (residual under a quarter) to win, because speckle makes a
   surface's edge ragged.
4. :func:`array_altitude` (:mod:`radar.imaging.altimeter`): the leading edge of the beam steered along true
   nadir (pitch and roll from the attitude given from outside), each candidate return checked by its
   direction, and measured on up and down ramps separately so that Doppler cancels (and gives the radial
   velocity). A surface's edge is refined by a maximum-likelihood fit (exponential speckle statistics) of the
   profile a level plane gives in that beam (:func:`flat_surface_profile`), which holds on a single look.
   Given a ground plane's normal (``ground_normal``, fitted by :func:`ground_inclination`), the beam is
   steered at the plane's foot instead and the range divided by the normal's vertical component: the
   vertical height on a slope.
5. :func:`discrete_returns` (:mod:`radar.imaging.obstacles`): the strong peaks of the element-averaged range
   profile, each located in direction by 2-D MUSIC or ESPRIT on its range bin's snapshots, then classified
   ground or obstacle by its height above the ground the array altimeter measured.
6. :func:`beam_sweep` (3-D points, :mod:`radar.imaging.beams`), :func:`fit_plane` / :func:`ground_inclination`
   (:mod:`radar.imaging.inclination`; slope, aspect: by default :func:`fit_plane_model`, a maximum-likelihood
   fit of a tilted plane's expected range-angle covariance, :func:`plane_covariance_model`, to the cube, with
   its Cramer-Rao bound; or from the direction of the ground's first return, the foot of the perpendicular, or
   from a plane fit to sweep points) and :func:`height_map` (:mod:`radar.imaging.mapping`; a gridded terrain
   height map with its seen cells).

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
pitch, yaw in the aerospace z-y-x order, yaw from North towards East); it and :func:`true_nadir_body` live
in :mod:`radar.frames`, :func:`azel_from_direction` and :func:`direction_from_azel` in :mod:`radar.array`,
and all four are re-exported here. Units, FM-CW symbols, Doppler signs and truths: docs/conventions.md.
"""

from radar.array import azel_from_direction, direction_from_azel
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
from radar.imaging.mapping import TerrainMap, height_map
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
