"""radar.imaging.altimeter: the array altimeter against the single antenna on the Fig. 12 scene, over
pitched flat ground (moving frames and frozen single looks), with Doppler, and in track mode."""

import numpy as np
import pytest

from radar import imaging as im
from radar import scenes
from radar.antenna import CosinePowerPattern
from radar.array import URA, direction_from_azel
from radar.errors import ConfigError
from radar.frames import body_to_scene, true_nadir_body
from radar.paths import PathSet
from tests.radar.test_imaging import FAR, NEAR, fig12_frame


def test_fig12_single_antenna_reports_the_obstacle():
    _, _, cube = fig12_frame()
    assert im.single_antenna_range(cube) == pytest.approx(2.0, abs=0.1)


def test_fig12_array_altimeter_reports_the_ground_at_10_m():
    ura, _, cube = fig12_frame()
    alt = im.array_altitude(cube, ura)
    assert alt.altitude_m == pytest.approx(10.0, abs=0.1)
    assert alt.discrete


def _pitched_frame(seed, n_ramps, speed_m_s):
    """One frame over flat ground (constant sigma0) at 100 m AGL, pitched 20 deg, flying North at
    ``speed_m_s``: the scatterers stay on the ground and the geometry moves over the frame
    (radar.synthesis with each path's delay rate), so the speckle evolves only as far as the motion makes
    it (0.33 m of travel over 20 ramps at 10 m/s: the first range cell, a disc of 12 m radius, decorrelates
    over lambda h / (4 rho) = 0.15 m, about 2 looks)."""
    from radar.synthesis import beat_signal

    pat = CosinePowerPattern(4.0)  # 10 dBi elements (the paper's antenna), boresight body +z
    ura = URA(3, 3, element_pattern=pat)
    rot = body_to_scene(0.0, np.radians(20.0), 0.0)
    rng = np.random.default_rng(100 + seed)
    paths = scenes.plane_scatterer_paths(ura, rot, 100.0, 30000, rng, max_off_nadir_rad=np.radians(45),
                                         element_pattern=pat, velocity_scene=(0.0, speed_m_s, 0.0))
    noise = np.sum(np.abs(paths.amplitude[paths.element == 0]) ** 2) / 100  # 20 dB per-sample SNR
    x = beat_signal(FAR, paths, n_ramps=n_ramps)
    x = x + (rng.standard_normal(x.shape) + 1j * rng.standard_normal(x.shape)) * np.sqrt(noise / 2)
    return ura, rot, im.range_cube(x, FAR)


def test_pitched_20_deg_at_100_m_one_frame_array_within_0_75_m_single_antenna_off_by_3_m():
    # one frame of the landing radar: 20 ramps of the 300 Hz triangle (33 ms) flying at 10 m/s
    errs_array, errs_single, errs_peak = [], [], []
    for seed in range(4):
        ura, rot, cube = _pitched_frame(seed, 20, 10.0)
        errs_array.append(im.array_altitude(cube, ura, rot).altitude_m - 100.0)
        errs_single.append(im.single_antenna_range(cube, method="centroid") - 100.0)
        errs_peak.append(im.single_antenna_range(cube, method="peak") - 100.0)
    print("array", np.round(errs_array, 2), "single centroid", np.round(errs_single, 2),
          "single peak", np.round(errs_peak, 2))
    # 24 seeds (slow test below): max 0.42 m, RMS 0.17 m
    assert np.max(np.abs(errs_array)) < 0.75
    assert np.sqrt(np.mean(np.square(errs_array))) < 0.35
    # the uncorrected single antenna's power-weighted centroid: 6.6-14 m long over 24 seeds
    assert np.min(errs_single) >= 3.0


@pytest.mark.slow
def test_pitched_20_deg_at_100_m_one_frame_24_seeds():
    errs = []
    for seed in range(24):
        ura, rot, cube = _pitched_frame(seed, 20, 10.0)
        errs.append(im.array_altitude(cube, ura, rot).altitude_m - 100.0)
    assert np.max(np.abs(errs)) < 0.75  # measured 0.42 m
    assert np.sqrt(np.mean(np.square(errs))) < 0.25  # measured 0.17 m


def test_pitched_20_deg_at_100_m_single_look_flat_surface_fit():
    # one ramp, frozen speckle (a hovering aircraft): one look; the flat-surface likelihood fit of the
    # leading edge errs 0.24 m RMS (24 seeds, max 0.56 m); the least-squares step fit errs 0.97 m RMS, max 1.75 m
    errs, errs_step = [], []
    for seed in range(10):
        ura, rot, cube = _pitched_frame(seed, 1, 0.0)
        errs.append(im.array_altitude(cube, ura, rot).altitude_m - 100.0)
        errs_step.append(im.array_altitude(cube, ura, rot, edge_fit="step").altitude_m - 100.0)
    print("flat fit", np.round(errs, 2), "step fit", np.round(errs_step, 2))
    assert np.max(np.abs(errs)) < 0.75
    assert np.sqrt(np.mean(np.square(errs))) < 0.35
    assert np.sqrt(np.mean(np.square(errs_step))) > 0.6  # what the fit buys
    with pytest.raises(ConfigError, match=r"^edge_fit"):
        im.array_altitude(cube, ura, rot, edge_fit="peak")


def test_single_antenna_strongest_peak_is_not_pitch_biased_with_a_10_dbi_element():
    # why the single antenna's *peak* is not the 'uncorrected' error: with the paper's 10 dBi element,
    # pitched 20 deg over flat ground, the speckle-free profile (ring area 2 pi r dr, 1 / r^4, G^2) peaks
    # at the leading edge (nadir, 100 m); a per-frame peak is long only by speckle (0.5-32 m over 24
    # frames). A 17 dBi element (cos^24, 27 deg) puts the expected peak 4.5 m long, 4.8 dB above nadir.
    from radar.array import from_positions

    nadir = true_nadir_body(body_to_scene(0.0, np.radians(20.0), 0.0))
    delta = np.arange(0.0, 40.0, 0.05)
    for n, peak_m in ((4.0, 0.0), (24.0, 4.5)):
        one = from_positions(np.zeros((1, 3)), element_pattern=CosinePowerPattern(n))
        s = im.flat_surface_profile(one, 4.3e9, nadir, 100.0, delta, None)
        assert delta[np.argmax(s)] == pytest.approx(peak_m, abs=0.2)


def test_descending_doppler_cancels_between_up_and_down_ramps():
    from radar.constants import SPEED_OF_LIGHT_M_S
    from radar.synthesis import beat_signal

    rng = np.random.default_rng(31)
    ura = URA(3, 3)
    paths, _ = scenes.fig12_paths(ura, rng)
    v = 5.0  # descending, m/s: each path closes at v times the cosine of its angle to the vertical
    rate = -2 * v * paths.direction[:, 2] / SPEED_OF_LIGHT_M_S
    moving = PathSet(paths.n_elements, paths.element, paths.delay_s, rate, paths.amplitude, paths.direction,
                     target_class=paths.target_class, point=paths.point)
    clean = beat_signal(NEAR, moving, n_ramps=4)
    x = clean + (rng.standard_normal(clean.shape) + 1j * rng.standard_normal(clean.shape)) * np.sqrt(0.5)
    cube = im.range_cube(x, NEAR)
    alt = im.array_altitude(cube, ura)
    f_d = 2 * v * NEAR.carrier_hz / SPEED_OF_LIGHT_M_S
    shift = f_d / NEAR.beat_hz_per_m  # 0.18 m: what one ramp direction alone is off by
    assert shift > 0.15
    assert alt.altitude_m == pytest.approx(10.0, abs=0.03)
    assert alt.radial_velocity_m_s == pytest.approx(v, rel=0.1, abs=0)
    up_only = im.range_cube(x[:, ::2], NEAR)
    assert im.array_altitude(up_only, ura).altitude_m == pytest.approx(10.0 - shift, abs=0.03)


def test_track_gate_accepts_an_off_nadir_return_only_where_the_track_predicts_it():
    """A lone return 16 deg off nadir at 20 m is outside a 10 deg nadir tolerance: rejected without a
    track, accepted with a track at 20 m (inside twice the tolerance and the gate), rejected again when
    the track predicts 25 m (outside the gate) or when it lies 25 deg off (outside twice the tolerance)."""
    ura = URA(3, 3)
    rng = np.random.default_rng(31)

    def cube_at(off_deg):
        d = direction_from_azel(np.radians([0.0]), np.radians([90.0 - off_deg]))
        pts = ura.phase_centre_m + d * 20.0
        paths = scenes.point_scatterer_paths(ura, pts, np.array([100.0]), rng=rng, random_phase=True)
        return im.range_cube(scenes.reference_beat_signal(FAR, paths, 2, 1.0, rng), FAR)

    cube = cube_at(16.0)
    tol = np.radians(10.0)
    assert np.isnan(im.array_altitude(cube, ura, nadir_tolerance_rad=tol).altitude_m)
    tracked = im.array_altitude(cube, ura, nadir_tolerance_rad=tol, track_m=20.0).altitude_m
    assert tracked == pytest.approx(20.0, abs=0.1)
    assert np.isnan(im.array_altitude(cube, ura, nadir_tolerance_rad=tol, track_m=25.0).altitude_m)
    assert np.isnan(im.array_altitude(cube_at(25.0), ura, nadir_tolerance_rad=tol, track_m=20.0).altitude_m)


def _sloping_frame(seed, altitude_m, slope_deg, aspect_deg, pitch_deg, n_ramps=20, speed_m_s=10.0):
    """One frame (20 ramps flying North at 10 m/s) over a uniform diffuse plane of slope ``slope_deg``
    (constant sigma0, fully developed speckle, 20 dB per-sample SNR), ``altitude_m`` straight below the
    array: its foot lies ``slope_deg`` off nadir at altitude_m cos(slope)."""
    from radar.synthesis import beat_signal

    pat = CosinePowerPattern(4.0)
    ura = URA(3, 3, element_pattern=pat)
    rot = body_to_scene(0.0, np.radians(pitch_deg), 0.0)
    t, a = np.radians(slope_deg), np.radians(aspect_deg)
    normal = np.array([np.sin(t) * np.sin(a), np.sin(t) * np.cos(a), np.cos(t)])
    rng = np.random.default_rng(300 + seed)
    paths = scenes.plane_scatterer_paths(ura, rot, altitude_m, 20000, rng, max_off_nadir_rad=np.radians(60.0),
                                         element_pattern=pat, normal_scene=normal,
                                         velocity_scene=(0.0, speed_m_s, 0.0))
    noise = np.sum(np.abs(paths.amplitude[paths.element == 0]) ** 2) / 100
    x = beat_signal(FAR, paths, n_ramps=n_ramps)
    x = x + (rng.standard_normal(x.shape) + 1j * rng.standard_normal(x.shape)) * np.sqrt(noise / 2)
    return ura, rot, normal, im.range_cube(x, FAR)


@pytest.mark.parametrize("seed, altitude_m, pitch_deg", [(0, 20.0, 0.0), (1, 40.0, 0.0), (2, 40.0, 10.0)])
def test_sloping_plane_30_deg_vertical_altitude_against_the_closed_form(seed, altitude_m, pitch_deg):
    """Over a plane of slope 30 deg the nadir beam's leading edge is the foot of the perpendicular, at
    h cos 30 deg (2.7 m short at 20 m, 5.4 m at 40 m); steered at the foot and divided by |n_z| it is the
    vertical h. 1 % of h (0.2-0.4 m) is under a fifth of the correction h (1 - cos 30 deg): a correction off
    by a factor of two (h cos 30 deg + 2 (h - h cos 30 deg), or half of it) misses it by 1.3-2.7 m. Measured
    over 6 seeds each: the vertical within 0.4 % of h at 20 m, 0.3 % at 40 m (level or pitched 10 deg);
    along nadir 11-13 % short, or off elsewhere when the foot's return fails the nadir tolerance."""
    ura, rot, normal, cube = _sloping_frame(seed, altitude_m, 30.0, 250.0, pitch_deg)
    along_nadir = im.array_altitude(cube, ura, rot)
    est = im.array_altitude(cube, ura, rot, ground_normal=normal)
    cos_t = np.cos(np.radians(30.0))
    correction = altitude_m * (1 - cos_t)
    assert along_nadir.altitude_m < altitude_m - 0.75 * correction  # the foot's range, about h cos 30 deg
    assert along_nadir.ground_normal is None and along_nadir.altitude_m == along_nadir.range_m
    # the conversion is the closed form D / |n_z|: the vertical distance n . (a - p) / |n_z| to the plane
    # through the foot p = a - D n
    assert est.range_m == pytest.approx(altitude_m * cos_t, abs=0.01 * altitude_m)
    assert est.altitude_m == pytest.approx(est.range_m / cos_t, rel=1e-12, abs=0)
    assert abs(est.altitude_m - altitude_m) < 0.01 * altitude_m < 0.2 * correction
    np.testing.assert_allclose(rot @ est.nadir_body, -normal, atol=1e-12)  # steered at the foot
    np.testing.assert_allclose(est.ground_normal, normal, atol=1e-12)


def test_ground_normal_straight_up_is_the_nadir_estimate_bit_for_bit():
    ura, rot, _, cube = _sloping_frame(3, 30.0, 0.0, 0.0, 10.0)
    nadir = im.array_altitude(cube, ura, rot, track_m=30.0)
    level = im.array_altitude(cube, ura, rot, track_m=30.0, ground_normal=(0.0, 0.0, 2.0))
    assert level.altitude_m == nadir.altitude_m and level.range_m == nadir.range_m
    assert level.radial_velocity_m_s == nadir.radial_velocity_m_s
    np.testing.assert_array_equal(level.direction_body, nadir.direction_body)
    assert np.all(np.isfinite(nadir.direction_body))
    with pytest.raises(ConfigError, match=r"^ground_normal"):
        im.array_altitude(cube, ura, rot, ground_normal=(1.0, 0.0, 0.0))
