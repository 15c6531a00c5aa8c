"""radar.imaging.beams: beams kept on their cube, and a beam sweep over flat ground with the height map
(radar.imaging.mapping) its points make."""

import numpy as np

from radar import imaging as im
from radar import scenes
from radar.antenna import CosinePowerPattern
from radar.array import URA
from radar.frames import body_to_scene
from tests.radar.test_imaging import FAR, fig12_frame


def test_beam_profiles_of_a_few_beams_are_kept_on_the_cube():
    # the nadir beam asked for again (another ramp set, another array object) comes from the cube's store only
    # when everything it depends on is the same; the kept arrays are read-only
    ura, _, cube = fig12_frame()
    nadir = np.array([[0.0, 0.0, 1.0]])
    p1, r1 = im.beam_profiles(cube, ura, nadir)
    p2, r2 = im.beam_profiles(cube, ura, nadir.copy())
    assert p2 is p1 and r2 is r1 and not p1.flags.writeable
    fresh = im.RangeCube(cube.spectra, cube.range_m, cube.carrier_hz, cube.kernel_width_m, cube.bin_m,
                         cube.kernel_offset_m, cube.kernel_power, cube.ramp_sign, cube.beat_hz_per_m)
    np.testing.assert_array_equal(im.beam_profiles(fresh, ura, nadir)[0], p1)
    up = cube.ramp_sign > 0
    p_up, _ = im.beam_profiles(cube, ura, nadir, ramps=up)
    assert p_up is not p1 and not np.array_equal(p_up, p1)
    tilted = np.array([[0.3, 0.0, 0.95]])
    p_t, _ = im.beam_profiles(cube, ura, tilted)
    assert not np.array_equal(im.beam_profiles(cube, URA(3, 3, 0.45), tilted)[0], p_t)  # another geometry
    assert im.beam_profiles(cube, ura, nadir, taper=None)[0] is not p1


def test_beam_sweep_and_height_map_over_flat_ground():
    pat = CosinePowerPattern(4.0)
    ura = URA(3, 3, element_pattern=pat)
    rot = body_to_scene()
    rng = np.random.default_rng(5)
    paths = scenes.plane_scatterer_paths(ura, rot, 20.0, 30000, rng, max_off_nadir_rad=np.radians(45),
                                         element_pattern=pat)
    x = scenes.reference_beat_signal(FAR, paths, 1, 1e-3 * np.sum(np.abs(paths.amplitude[paths.element == 0]) ** 2),
                                     rng, look_amplitudes=scenes.speckle_looks(paths, 8, rng))
    cube = im.range_cube(x, FAR)
    dirs = im.look_directions(np.radians(30), np.radians(3))
    sweep = im.beam_sweep(cube, ura, dirs, rot, position_m=(0.0, 0.0, 20.0))
    z = sweep.point_scene[:, 2]
    ok = np.isfinite(z)
    assert ok.mean() >= 0.8  # some edge beams see no return through their main lobe (rho < 0.3)
    off = np.degrees(np.arccos(dirs[:, 2]))
    # leading edges come from the part of a wide beam nearest the foot: points on or above the ground,
    # the more so the further off nadir (a 3 x 3 URA's -3 dB beam is about 35 deg wide)
    near = ok & (off < 8)
    assert np.all(np.abs(z[near]) < 0.5)
    assert np.mean((z[ok] > -1.5) & (z[ok] < 3.0)) >= 0.95
    assert 0.0 < np.median(z[ok]) < 2.0
    tmap = im.height_map(sweep.point_scene, 2.0)
    assert tmap.seen.sum() >= 20 and np.nanmax(tmap.height_m) < 3.5
    assert np.all(np.isnan(tmap.height_m[~tmap.seen]))
    assert tmap.height_m.shape == tmap.seen.shape == (tmap.x_edges.size - 1, tmap.y_edges.size - 1)
