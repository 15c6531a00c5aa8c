"""The imaging package as a whole: every public name of the former single module, re-exported from its one
home; the frames' rotations it hands on; the reference beat signal of :mod:`radar.scenes` against
:mod:`radar.synthesis`, with the chain run on it. Also the FM-CW parameters and the Fig. 12 frame that the
per-module tests (test_imaging_*.py) share."""

import functools

import numpy as np
import pytest

from radar import frames, scenes
from radar import imaging as im
from radar.array import URA, azel_from_direction, direction_from_azel
from radar.waveform import FMCWParams

# the landing paper's sweep (+/-100 MHz at 4.3 GHz, f_m = 300 Hz: 800 Hz/m), I/Q samples
NEAR = FMCWParams(4.3e9, 200e6, 300.0, 50e3, shape="triangle", sampling="iq", max_range_m=30.0)
FAR = FMCWParams(4.3e9, 200e6, 300.0, 400e3, shape="triangle", sampling="iq", max_range_m=200.0)

#: radar.imaging's public names when it was one module: every one of them stays importable from the package
PUBLIC_NAMES = (
    "FIG12_AZEL_DEG", "FIG12_RANGES_M", "FIG12_SNR_DB", "RETURN_CLASSES", "AltitudeEstimate", "DiscreteReturns",
    "PlaneFit", "RangeCube", "SweepPoints", "TerrainMap", "array_altitude", "azel_from_direction", "beam_profiles",
    "beam_sweep", "body_to_scene", "direction_from_azel", "discrete_returns", "fig12_paths", "first_return",
    "fit_plane", "fit_plane_model", "flat_surface_profile", "ground_inclination", "height_map", "look_directions",
    "noise_floor", "plane_covariance_model", "plane_scatterer_paths", "point_scatterer_paths", "range_cube",
    "reference_beat_signal", "single_antenna_range", "speckle_looks", "specular_plane_path", "true_nadir_body",
)


def angle_deg(a, b):
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))))


@functools.cache
def fig12_frame():
    """The Fig. 12 geometry seen by a 3 x 3 URA over 4 ramps: (array, true directions (3, 3) LOS first, range
    cube), built once for every test that reads it (the cube keeps the beams asked of it)."""
    rng = np.random.default_rng(12)
    ura = URA(3, 3)
    paths, dirs = scenes.fig12_paths(ura, rng)
    x = scenes.reference_beat_signal(NEAR, paths, 4, 1.0, rng)
    return ura, dirs, im.range_cube(x, NEAR)


def test_every_public_name_of_the_module_stays_importable_from_the_package():
    assert sorted(im.__all__) == sorted(PUBLIC_NAMES)
    # each name is its home module's object, and every home's public names are re-exported
    homes = (im.altimeter, im.beams, im.cube, im.inclination, im.mapping, im.obstacles, scenes)
    for home in homes:
        for name in home.__all__:
            assert name in im.__all__
            assert getattr(im, name) is getattr(home, name)
    assert im.body_to_scene is frames.body_to_scene and im.true_nadir_body is frames.true_nadir_body
    assert im.azel_from_direction is azel_from_direction and im.direction_from_azel is direction_from_azel
    re_exported = {n for home in homes for n in home.__all__}
    re_exported |= {"azel_from_direction", "body_to_scene", "direction_from_azel", "true_nadir_body"}
    assert re_exported == set(PUBLIC_NAMES)


def test_body_to_scene_frames():
    level = im.body_to_scene()
    assert np.allclose(level @ [0, 0, 1.0], [0, 0, -1])  # body down is scene down
    assert np.allclose(level @ [1.0, 0, 0], [0, 1, 0])  # heading North
    nose_up = im.body_to_scene(0.0, np.radians(20.0), 0.0)
    assert (nose_up @ [1.0, 0, 0])[2] == pytest.approx(np.sin(np.radians(20.0)))
    assert angle_deg(im.true_nadir_body(nose_up), [0, 0, 1.0]) == pytest.approx(20.0)


def test_reference_beat_signal_equals_radar_synthesis_and_the_chain_runs_on_it():
    from radar.synthesis import beat_signal

    rng = np.random.default_rng(21)
    ura = URA(3, 3)
    paths, dirs = scenes.fig12_paths(ura, rng)
    clean = beat_signal(NEAR, paths, n_ramps=4)
    ref = scenes.reference_beat_signal(NEAR, paths, 4, 0.0, rng)
    assert np.max(np.abs(clean - ref)) < 1e-7 * np.max(np.abs(ref))
    noisy = clean + (rng.standard_normal(clean.shape) + 1j * rng.standard_normal(clean.shape)) * np.sqrt(0.5)
    cube = im.range_cube(noisy, NEAR)
    assert im.array_altitude(cube, ura).altitude_m == pytest.approx(10.0, abs=0.1)
    ret = im.discrete_returns(cube, ura)
    for i in range(3):
        assert min(angle_deg(ret.direction_body[i], d) for d in dirs) < 1.0
