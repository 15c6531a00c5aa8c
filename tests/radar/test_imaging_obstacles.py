"""radar.imaging.obstacles: the Fig. 12 returns' directions and classes, the near-field polish, the linear array
refused; and the obstacle test's parts: the direction's Cramer-Rao bound against MUSIC's scatter on the cube, the
one-source SNR of a spread return, the height's deviation, the threshold, and the ground plane's fit."""

import numpy as np
import pytest

from radar import imaging as im
from radar import scenes
from radar.array import URA, azel_from_direction, direction_from_azel
from radar.errors import ConfigError
from radar.imaging import obstacles
from tests.radar.test_imaging import NEAR, angle_deg, fig12_frame


@pytest.mark.parametrize("method", ["music", "esprit"])
def test_fig12_obstacle_directions_within_1_deg_and_classified(method):
    ura, dirs, cube = fig12_frame()
    ret = im.discrete_returns(cube, ura, method=method)
    assert ret.range_m.size == 3
    order = np.argsort(ret.range_m)
    assert np.allclose(ret.range_m[order], [2.0, 5.0, 10.0], atol=0.05)
    truth = dirs[[1, 2, 0]]  # 2 m, 5 m, 10 m
    for k, i in enumerate(order):
        assert angle_deg(ret.direction_body[i], truth[k]) < 1.0
    assert [ret.class_names[i] for i in order] == ["obstacle", "obstacle", "ground"]
    assert ret.height_above_ground_m[order[0]] == pytest.approx(10 - 2 * np.sin(np.radians(50)), abs=0.15)


def test_near_field_polish_on_a_large_array_inside_its_far_field_distance():
    # an 8 x 8 URA at lambda/2 has 2 D^2 / lambda = 3.4 m: an obstacle at 1.2 m is in its near field
    rng = np.random.default_rng(3)
    ura = URA(8, 8)
    assert ura.far_field_distance_m > 3.0
    d_obs = direction_from_azel(np.radians(40), np.radians(50))
    pts = np.array([[0, 0, 10.0], 1.2 * d_obs])
    paths = scenes.point_scatterer_paths(ura, pts, np.sqrt([10.0, 10**2.5]), rng=rng, random_phase=True)
    cube = im.range_cube(scenes.reference_beat_signal(NEAR, paths, 4, 1.0, rng), NEAR)
    near = im.discrete_returns(cube, ura, near_field=True)
    far = im.discrete_returns(cube, ura, near_field=False)
    i = int(np.argmin(near.range_m))
    err_near = angle_deg(near.direction_body[i], d_obs)
    err_far = angle_deg(far.direction_body[int(np.argmin(far.range_m))], d_obs)
    assert err_near < 0.05 < 0.1 < err_far


def test_linear_array_is_refused_for_3d_returns():
    from radar.array import ULA

    _, _, cube = fig12_frame()
    with pytest.raises(ConfigError, match=r"^array"):
        im.discrete_returns(cube, ULA(9))


# ------------------------------------------------------------------------------ the obstacle test's parts
def test_the_bound_is_what_music_attains_on_the_cube():
    """A point scatterer in noise through the range cube (4 ramps, 8-fold zero padding): over 150 frames the
    directions' variance is the deterministic CRB the returns carry (taken at their one-source SNR, with the
    ramps as the independent snapshots: the three bins around the edge are one range cell) within 25 %
    (measured 0.92 in azimuth and 0.97 in elevation of the bound at 10 dB per sample). Counting the three
    oversampled bins as independent would make the bound three times too small."""
    rng = np.random.default_rng(4)
    ura = URA(3, 3)
    az0, el0 = np.radians(30.0), np.radians(60.0)
    point = ura.phase_centre_m + 12.0 * direction_from_azel(az0, el0)
    err, crb, snr = [], [], []
    for _ in range(150):
        paths = scenes.point_scatterer_paths(ura, point[None], np.sqrt([10.0]), rng=rng, random_phase=True)
        cube = im.range_cube(scenes.reference_beat_signal(NEAR, paths, 4, 1.0, rng), NEAR)
        ret = obstacles.discrete_returns(cube, ura, altitude_m=20.0, near_field=False, max_returns=1)
        assert ret.range_m.size == 1 and ret.range_m[0] == pytest.approx(12.0, abs=0.1)
        az, el = azel_from_direction(ret.direction_body[0])
        err.append((az - az0, el - el0))
        crb.append(np.diag(ret.crb_azel_rad2[0]))
        snr.append(ret.snr_db[0])
    ratio = np.mean(np.square(err), axis=0) / np.mean(crb, axis=0)
    assert np.all(np.abs(ratio - 1.0) < 0.25), ratio
    assert obstacles.independent_snapshots(cube) == 4.0
    # the one-source SNR per element and snapshot: 10 dB per sample and the range FFT's gain over 83 samples
    assert np.mean(snr) == pytest.approx(20.6, abs=1.0)


def test_one_source_snr_of_a_spread_return_is_low_however_strong():
    """One plane wave in noise: its one-source SNR is the per-element SNR (30 dB within 0.3 dB, 400 snapshots).
    Twelve equal scatterers on a ring 40 deg off nadir, their sum frozen over the snapshots (one speckle
    look): 30 dB above the noise, yet a single direction explains under half the power (below 0 dB)."""
    from radar.doa import music_2d

    rng = np.random.default_rng(8)
    ura = URA(3, 3)
    n = 400
    noise = (rng.standard_normal((9, n)) + 1j * rng.standard_normal((9, n))) * np.sqrt(0.5)
    a = ura.steering(direction_from_azel(0.7, 1.1), include_pattern=False)
    s = np.sqrt(1e3) * np.exp(2j * np.pi * rng.random(n))
    x = a[:, None] * s + noise
    assert 10 * np.log10(obstacles.one_source_snr(x[None], a[None])[0]) == pytest.approx(30.0, abs=0.3)
    ring = ura.steering(direction_from_azel(np.linspace(0, 2 * np.pi, 12, endpoint=False), np.radians(50.0)),
                        include_pattern=False)  # (12, M)
    amp = np.sqrt(1e3 / 12) * np.exp(2j * np.pi * rng.random(12))
    y = (amp @ ring)[:, None] * np.exp(2j * np.pi * rng.random(n)) + noise
    d = music_2d(y, ura, 1, return_directions=True)[0]
    one = ura.steering(d, include_pattern=False)
    assert 10 * np.log10(obstacles.one_source_snr(y[None], one[None])[0]) < 0.0


def test_height_sigma_is_the_bound_along_the_ground_normal():
    """Level flight heading North (array x North, y East, z down): a height moves with the elevation only, by
    r cos(el) per radian, so sigma = r cos(el) sigma_el; over a plane z = a x + b y the azimuth enters too,
    through the gradient (-a, -b, 1) (by hand: g_az = r cos(el) (b sin(az) - a cos(az)))."""
    rot = im.body_to_scene()
    r, az, el = 20.0, np.radians(30.0), np.radians(60.0)
    d = direction_from_azel(az, el)[None]
    crb = np.diag([np.radians(2.0) ** 2, np.radians(1.0) ** 2])[None]
    level = obstacles.height_sigma_m([r], d, crb, rot, np.array([0.0, 0.0, 1.0]))
    assert level[0] == pytest.approx(r * np.cos(el) * np.radians(1.0), rel=1e-9, abs=0)
    a, b = 0.2, -0.1
    tilted = obstacles.height_sigma_m([r], d, crb, rot, np.array([-a, -b, 1.0]))
    # array y is East (scene x), array x North (scene y): d/daz of the scene point is r cos(el) (cos az, -sin az)
    g_az = r * np.cos(el) * (b * np.sin(az) - a * np.cos(az))
    g_el = r * (-(-np.sin(el) * np.sin(az)) * a - (-np.sin(el) * np.cos(az)) * b - np.cos(el))
    assert tilted[0] == pytest.approx(np.hypot(g_az * np.radians(2.0), g_el * np.radians(1.0)), rel=1e-9, abs=0)


def test_obstacle_test_is_three_sigma_plus_the_range_resolution():
    """Two returns in the same direction, 1 cm either side of kappa sigma + delta_r above a known level plane:
    the higher one is the obstacle; the threshold is 3 sqrt(sigma_dir^2 + v) + delta_r exactly."""
    rot = im.body_to_scene()
    r, el = 20.0, np.radians(60.0)
    d = np.repeat(direction_from_azel(0.0, el)[None], 2, axis=0)
    crb = np.repeat(np.diag([1e-4, np.radians(1.0) ** 2])[None], 2, axis=0)
    ground = obstacles.GroundPlane(np.zeros(3), np.zeros(3), np.diag([0.04, 0.0, 0.0]))
    sigma = np.hypot(r * np.cos(el) * np.radians(1.0), 0.2)
    thr = obstacles.OBSTACLE_SIGMAS * sigma + 1.3
    pts = np.array([[5.0, 5.0, thr - 0.01], [5.0, 5.0, thr + 0.01]])
    obst, height, sig, threshold = obstacles.obstacle_test(pts, [r, r], d, crb, rot, ground, 1.3)
    assert obst.tolist() == [False, True]
    np.testing.assert_allclose(threshold, thr, rtol=1e-12)
    np.testing.assert_allclose(sig, sigma, rtol=1e-12)
    np.testing.assert_allclose(height, pts[:, 2], rtol=1e-12)


def test_ground_plane_follows_a_slope_and_leaves_the_obstacle_out():
    """Eight ground returns on a 15 deg slope rising East, 10 to 40 m from the anchor, each known to 0.1 m, and
    a 12 m mast among them: the fitted plane has the slope within 2.5 deg (measured 13.4 deg: the returns
    are allowed to depart from a plane by rho tan 7.5 deg, and the prior 0 +- 10 deg pulls a little) and
    leaves the mast out (it stands out by 12 m); with no returns the plane is level and its variance grows
    as rho^2 (tan^2 10 deg + tan^2 7.5 deg), the slope's prior and the ground's departure from any plane."""
    rot = im.body_to_scene()
    rng = np.random.default_rng(3)
    slope = np.tan(np.radians(15.0))
    xy = rng.uniform(-30.0, 30.0, (8, 2))
    xy = xy / np.linalg.norm(xy, axis=1, keepdims=True) * rng.uniform(10.0, 40.0, (8, 1))
    pts = np.c_[xy, slope * xy[:, 0]]
    pts = np.vstack([pts, [8.0, 6.0, slope * 8.0 + 12.0]])
    centre = np.array([0.0, 0.0, 50.0])
    rng_m = np.linalg.norm(pts - centre, axis=1)
    d = (pts - centre) / rng_m[:, None] @ rot  # array frame
    crb = np.repeat((np.eye(2) * (0.1 / 50.0) ** 2)[None], 9, axis=0)
    plane = obstacles.fit_ground(pts, rng_m, d, crb, rot, np.zeros(3), 1.0)
    assert np.degrees(plane.slope_rad) == pytest.approx(15.0, abs=2.5)
    obst, height, _, _ = obstacles.obstacle_test(pts, rng_m, d, crb, rot, plane, 1.0)
    assert obst.tolist() == [False] * 8 + [True]
    assert height[-1] == pytest.approx(12.0, abs=0.5)
    empty = obstacles.fit_ground(np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)), np.zeros((0, 2, 2)), rot,
                                 np.zeros(3), 1.0)
    assert np.all(empty.coefficients == 0.0)
    tan2 = np.tan(np.radians(10.0)) ** 2 + np.tan(np.radians(7.5)) ** 2
    assert empty.variance_m2(np.array([30.0, 40.0, 0.0])) == pytest.approx(1.0 / 12 + 2500.0 * tan2, rel=1e-9, abs=0)
