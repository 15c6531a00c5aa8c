"""The array altimeter and mapping on analytic scenes (point paths, random-scatterer planes, the specular
return of a smooth plane), through the reference beat signal."""

import numpy as np
import pytest

from radar import imaging as im
from radar.antenna import CosinePowerPattern
from radar.array import URA, direction_from_azel
from radar.errors import ConfigError
from radar.paths import PathSet
from radar.waveform import FMCWParams

# the landing paper's sweep (+/-100 MHz at 4.3 GHz, f_m = 300 Hz: 800 Hz/m), I/Q samples
NEAR = FMCWParams(4.3e9, 200e6, 300.0, 50e3, shape="triangle", sampling="iq", max_range_m=30.0)
FAR = FMCWParams(4.3e9, 200e6, 300.0, 400e3, shape="triangle", sampling="iq", max_range_m=200.0)


@pytest.fixture(autouse=True, scope="module")
def _one_blas_thread():
    # the plane-model fit multiplies many 9 x 9 to 36 x 36 matrices: BLAS threads only contend for the
    # cores (much slower on a loaded machine)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


def _angle_deg(a, b):
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))))


@pytest.fixture(scope="module")
def fig12_cube():
    rng = np.random.default_rng(12)
    ura = URA(3, 3)
    paths, dirs = im.fig12_paths(ura, rng)
    x = im.reference_beat_signal(NEAR, paths, 4, 1.0, rng)
    return ura, dirs, im.range_cube(x, NEAR)


def test_fig12_single_antenna_reports_the_obstacle(fig12_cube):
    _, _, cube = fig12_cube
    assert im.single_antenna_range(cube) == pytest.approx(2.0, abs=0.1)


def test_fig12_array_altimeter_reports_the_ground_at_10_m(fig12_cube):
    ura, _, cube = fig12_cube
    alt = im.array_altitude(cube, ura)
    assert alt.altitude_m == pytest.approx(10.0, abs=0.1)
    assert alt.discrete


@pytest.mark.parametrize("method", ["music", "esprit"])
def test_fig12_obstacle_directions_within_1_deg_and_classified(fig12_cube, method):
    ura, dirs, cube = fig12_cube
    ret = im.discrete_returns(cube, ura, method=method)
    assert ret.range_m.size == 3
    order = np.argsort(ret.range_m)
    assert np.allclose(ret.range_m[order], [2.0, 5.0, 10.0], atol=0.05)
    truth = dirs[[1, 2, 0]]  # 2 m, 5 m, 10 m
    for k, i in enumerate(order):
        assert _angle_deg(ret.direction_body[i], truth[k]) < 1.0
    assert [ret.class_names[i] for i in order] == ["obstacle", "obstacle", "ground"]
    assert ret.height_above_ground_m[order[0]] == pytest.approx(10 - 2 * np.sin(np.radians(50)), abs=0.15)


def test_near_field_polish_on_a_large_array_inside_its_far_field_distance():
    # an 8 x 8 URA at lambda/2 has 2 D^2 / lambda = 3.4 m: an obstacle at 1.2 m is in its near field
    rng = np.random.default_rng(3)
    ura = URA(8, 8)
    assert ura.far_field_distance_m > 3.0
    d_obs = direction_from_azel(np.radians(40), np.radians(50))
    pts = np.array([[0, 0, 10.0], 1.2 * d_obs])
    paths = im.point_scatterer_paths(ura, pts, np.sqrt([10.0, 10**2.5]), rng=rng, random_phase=True)
    cube = im.range_cube(im.reference_beat_signal(NEAR, paths, 4, 1.0, rng), NEAR)
    near = im.discrete_returns(cube, ura, near_field=True)
    far = im.discrete_returns(cube, ura, near_field=False)
    i = int(np.argmin(near.range_m))
    err_near = _angle_deg(near.direction_body[i], d_obs)
    err_far = _angle_deg(far.direction_body[int(np.argmin(far.range_m))], d_obs)
    assert err_near < 0.05 < 0.1 < err_far


def _pitched_frame(seed, n_ramps, speed_m_s):
    """One frame over flat ground (constant sigma0) at 100 m AGL, pitched 20 deg, flying North at
    ``speed_m_s``: the scatterers stay on the ground and the geometry moves over the frame
    (radar.synthesis with each path's delay rate), so the speckle evolves only as far as the motion makes
    it (0.33 m of travel over 20 ramps at 10 m/s: the first range cell, a disc of 12 m radius, decorrelates
    over lambda h / (4 rho) = 0.15 m, about 2 looks)."""
    from radar.synthesis import beat_signal

    pat = CosinePowerPattern(4.0)  # 10 dBi elements (the paper's antenna), boresight body +z
    ura = URA(3, 3, element_pattern=pat)
    rot = im.body_to_scene(0.0, np.radians(20.0), 0.0)
    rng = np.random.default_rng(100 + seed)
    paths = im.plane_scatterer_paths(ura, rot, 100.0, 30000, rng, max_off_nadir_rad=np.radians(45),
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

    nadir = im.true_nadir_body(im.body_to_scene(0.0, np.radians(20.0), 0.0))
    delta = np.arange(0.0, 40.0, 0.05)
    for n, peak_m in ((4.0, 0.0), (24.0, 4.5)):
        one = from_positions(np.zeros((1, 3)), element_pattern=CosinePowerPattern(n))
        s = im.flat_surface_profile(one, 4.3e9, nadir, 100.0, delta, None)
        assert delta[np.argmax(s)] == pytest.approx(peak_m, abs=0.2)


def _tilted_plane_cube(seed, tilt_rad, aspect_rad, altitude_m, pitch_rad, looks=16, gamma=1.0, max_off_deg=45.0,
                       n_scatterers=30000, ura=None):
    pat = CosinePowerPattern(4.0)
    ura = URA(3, 3, element_pattern=pat) if ura is None else ura
    rot = im.body_to_scene(0.0, pitch_rad, 0.0)
    # upward normal leaning towards the downhill bearing (from North towards East)
    normal = np.array([np.sin(tilt_rad) * np.sin(aspect_rad), np.sin(tilt_rad) * np.cos(aspect_rad), np.cos(tilt_rad)])
    rng = np.random.default_rng(seed)
    diffuse = im.plane_scatterer_paths(ura, rot, altitude_m, n_scatterers, rng,
                                       max_off_nadir_rad=np.radians(max_off_deg), element_pattern=pat,
                                       normal_scene=normal)
    spec = im.specular_plane_path(ura, rot, altitude_m, normal, gamma, element_pattern=pat)
    paths = PathSet.concatenate([diffuse, spec])
    amps = np.concatenate([im.speckle_looks(diffuse, looks, rng), np.tile(spec.amplitude, (looks, 1))], axis=1)
    noise = np.sum(np.abs(diffuse.amplitude[diffuse.element == 0]) ** 2) / 100
    x = im.reference_beat_signal(FAR, paths, 1, noise, rng, look_amplitudes=amps)
    return ura, rot, im.range_cube(x, FAR)


@pytest.mark.parametrize("seed, altitude_m, pitch_deg", [(1, 20.0, 0.0), (2, 50.0, 15.0)])
def test_plane_tilted_10_deg_inclination_within_half_a_degree(seed, altitude_m, pitch_deg):
    tilt, aspect = np.radians(10.0), np.radians(55.0)
    ura, rot, cube = _tilted_plane_cube(seed, tilt, aspect, altitude_m, np.radians(pitch_deg))
    fit = im.ground_inclination(cube, ura, rot)
    assert np.degrees(abs(fit.slope_rad - tilt)) < 0.5
    assert np.degrees(abs(fit.aspect_rad - aspect)) < 3.0
    # the leading edge along nadir is the nearest point in the beam: the foot, D = h cos(tilt)
    assert im.array_altitude(cube, ura, rot).altitude_m == pytest.approx(altitude_m * np.cos(tilt), abs=0.1)


def _tilted_normal(tilt_rad, aspect_rad):
    return np.array([np.sin(tilt_rad) * np.sin(aspect_rad), np.sin(tilt_rad) * np.cos(aspect_rad), np.cos(tilt_rad)])


def _diffuse_tilted_frame(seed, altitude_m, pitch_rad, n_ramps, speed_m_s, ura=None, n_scatterers=12000,
                          max_off_deg=60.0):
    """A purely diffuse plane tilted 10 deg (aspect 55 deg), constant sigma0, fully developed speckle; one
    frame of ``n_ramps`` flying North at ``speed_m_s`` (radar.synthesis moves the geometry: the
    speckle evolves only as far as the motion makes it; 1 ramp = one frozen look)."""
    from radar.synthesis import beat_signal

    pat = CosinePowerPattern(4.0)
    ura = URA(3, 3, element_pattern=pat) if ura is None else ura
    rot = im.body_to_scene(0.0, pitch_rad, 0.0)
    rng = np.random.default_rng(seed)
    paths = im.plane_scatterer_paths(ura, rot, altitude_m, n_scatterers, rng, max_off_nadir_rad=np.radians(max_off_deg),
                                     element_pattern=pat, normal_scene=_tilted_normal(np.radians(10), np.radians(55)),
                                     velocity_scene=(0.0, speed_m_s, 0.0))
    noise = np.sum(np.abs(paths.amplitude[paths.element == 0]) ** 2) / 100
    x = beat_signal(FAR, paths, n_ramps=n_ramps)
    x = x + (rng.standard_normal(x.shape) + 1j * rng.standard_normal(x.shape)) * np.sqrt(noise / 2)
    return ura, rot, im.range_cube(x, FAR)


def test_diffuse_plane_tilted_10_deg_one_moving_frame_3x3():
    # 3 x 3 URA at 20 m, one frame of 20 ramps (300 Hz triangle, 33 ms) flying at 10 m/s: the rings
    # of the range-angle covariance decorrelate over lambda / (4 sin psi) (3.5 cm at psi = 30 deg), so
    # the frame holds a few looks of them (the one-look bound is 0.89 deg, below). The plane-model fit
    # errs 0.05, 0.73, 0.25 deg in slope on these seeds (max 0.38 deg, RMS 0.23 deg over 6 seeds of a
    # denser scene): the 0.5 deg line is not certain at 20 m with a 3 x 3 URA on one such frame. The
    # first-bins principal direction ("foot") errs up to 5.6 deg.
    tilt, aspect = np.radians(10.0), np.radians(55.0)
    errs, errs_foot = [], []
    for seed in range(3):
        ura, rot, cube = _diffuse_tilted_frame(seed, 20.0, 0.0, 20, 10.0)
        fit = im.ground_inclination(cube, ura, rot)
        foot = im.ground_inclination(cube, ura, rot, method="foot")
        errs.append(np.degrees(fit.slope_rad - tilt))
        errs_foot.append(np.degrees(foot.slope_rad - tilt))
        assert np.degrees(abs(fit.aspect_rad - aspect)) < 3.0
        assert fit.distance_m == pytest.approx(20.0 * np.cos(tilt), abs=0.15)
    print("model", np.round(errs, 2), "foot", np.round(errs_foot, 2))
    assert np.max(np.abs(errs)) < 1.0
    assert np.sqrt(np.mean(np.square(errs))) < 0.5
    assert np.max(np.abs(errs_foot)) > 2 * np.max(np.abs(errs))


def test_diffuse_plane_tilted_10_deg_one_frozen_look_within_half_a_degree_and_cramer_rao():
    # one frozen look (a hovering aircraft, one ramp) at 20 m: the Cramer-Rao bound of the speckle
    # (Gaussian) likelihood on the normal's direction is 0.89 deg RMS for the 3 x 3 URA (so "within
    # 0.5 deg" cannot hold on one look), 0.27 deg for a 6 x 6 URA, whose fit then holds it; at 100 m
    # the 3 x 3 URA's bound is 0.22 deg (pitched 15 deg: 0.3 deg) and its fit holds it too.
    tilt, aspect = np.radians(10.0), np.radians(55.0)
    truth = _tilted_normal(tilt, aspect)
    ura, rot, cube = _diffuse_tilted_frame(0, 20.0, 0.0, 1, 0.0)
    fit = im.ground_inclination(cube, ura, rot)
    assert np.degrees(fit.crb_normal_rad) == pytest.approx(0.89, abs=0.1)
    big = URA(6, 6, element_pattern=CosinePowerPattern(4.0))
    for seed in range(2):
        ura, rot, cube = _diffuse_tilted_frame(seed, 20.0, 0.0, 1, 0.0, ura=big)
        fit = im.ground_inclination(cube, ura, rot)
        assert np.degrees(fit.crb_normal_rad) == pytest.approx(0.27, abs=0.05)
        assert np.degrees(abs(fit.slope_rad - tilt)) < 0.5
        assert np.degrees(np.arccos(min(1.0, fit.normal @ truth))) < 3 * np.degrees(fit.crb_normal_rad)
    # 100 m, pitched 15 deg, 3 x 3 URA, one look: the "foot" start is 35 deg off on this seed
    ura, rot, cube = _diffuse_tilted_frame(0, 100.0, np.radians(15.0), 1, 0.0, n_scatterers=30000, max_off_deg=50.0)
    fit = im.ground_inclination(cube, ura, rot, max_off_foot_rad=np.radians(35.0))
    assert np.degrees(abs(fit.slope_rad - tilt)) < 0.5
    assert np.degrees(fit.crb_normal_rad) < 0.5


@pytest.mark.slow
def test_diffuse_plane_tilted_10_deg_one_frozen_look_over_seeds():
    # the numbers quoted in fit_plane_model: one frozen look, 8 seeds each
    tilt = np.radians(10.0)
    big = URA(6, 6, element_pattern=CosinePowerPattern(4.0))
    # measured slope errors: 100 m 3 x 3 max 0.32 deg (RMS 0.22); 20 m 6 x 6 max 0.18; 20 m 3 x 3 max 1.27
    cases = [(100.0, None, 30000, 50.0, 35.0, 0.5), (20.0, big, 12000, 60.0, 45.0, 0.5),
             (20.0, None, 12000, 60.0, 45.0, 2.5)]
    for altitude, ura, n_sc, cone, fit_deg, limit in cases:
        errs = []
        for seed in range(8):
            u, rot, cube = _diffuse_tilted_frame(seed, altitude, 0.0, 1, 0.0, ura=ura, n_scatterers=n_sc,
                                                 max_off_deg=cone)
            fit = im.ground_inclination(cube, u, rot, max_off_foot_rad=np.radians(fit_deg))
            errs.append(np.degrees(fit.slope_rad - tilt))
        print(altitude, "m", "6x6" if ura is not None else "3x3", np.round(errs, 2))
        assert np.max(np.abs(errs)) < limit


def test_fit_plane_recovers_slope_and_aspect():
    rng = np.random.default_rng(0)
    xy = rng.uniform(-10, 10, (200, 2))
    slope, aspect = np.radians(12.0), np.radians(300.0)
    # height falls towards the bearing 'aspect'
    z = -np.tan(slope) * (xy[:, 0] * np.sin(aspect) + xy[:, 1] * np.cos(aspect)) - 5.0
    fit = im.fit_plane(np.column_stack([xy, z]))
    assert np.degrees(fit.slope_rad) == pytest.approx(12.0, abs=1e-9)
    assert np.degrees(fit.aspect_rad) == pytest.approx(300.0, abs=1e-9)
    with pytest.raises(ConfigError, match=r"^points"):
        im.fit_plane(np.zeros((2, 3)))


def test_body_to_scene_frames():
    level = im.body_to_scene()
    assert np.allclose(level @ [0, 0, 1.0], [0, 0, -1])  # body down is scene down
    assert np.allclose(level @ [1.0, 0, 0], [0, 1, 0])  # heading North
    nose_up = im.body_to_scene(0.0, np.radians(20.0), 0.0)
    assert (nose_up @ [1.0, 0, 0])[2] == pytest.approx(np.sin(np.radians(20.0)))
    assert _angle_deg(im.true_nadir_body(nose_up), [0, 0, 1.0]) == pytest.approx(20.0)


@pytest.mark.parametrize("sampling", ["iq", "real"])
def test_up_and_down_ramps_carry_the_same_spatial_phase(sampling):
    params = FMCWParams(4.3e9, 200e6, 300.0, 50e3, shape="triangle", sampling=sampling, max_range_m=20.0)
    ura = URA(3, 3)
    d = direction_from_azel(np.radians(30), np.radians(60))
    rng = np.random.default_rng(1)
    paths = im.point_scatterer_paths(ura, [12.0 * d], [1.0])
    cube = im.range_cube(im.reference_beat_signal(params, paths, 2, 1e-12, rng), params)
    b = int(np.argmax(cube.element_power()))
    assert cube.range_m[b] == pytest.approx(12.0, abs=cube.bin_m)
    up, down = cube.spectra[:, 0, b], cube.spectra[:, 1, b]
    a = ura.near_field_steering(12.0 * d)
    for v in (up, down):
        assert abs(np.vdot(a, v)) / (np.linalg.norm(a) * np.linalg.norm(v)) > 0.9999


def test_beam_sweep_and_height_map_over_flat_ground():
    pat = CosinePowerPattern(4.0)
    ura = URA(3, 3, element_pattern=pat)
    rot = im.body_to_scene()
    rng = np.random.default_rng(5)
    paths = im.plane_scatterer_paths(ura, rot, 20.0, 30000, rng, max_off_nadir_rad=np.radians(45), element_pattern=pat)
    x = im.reference_beat_signal(FAR, paths, 1, 1e-3 * np.sum(np.abs(paths.amplitude[paths.element == 0]) ** 2),
                                 rng, look_amplitudes=im.speckle_looks(paths, 8, rng))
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


def test_linear_array_is_refused_for_3d_returns(fig12_cube):
    from radar.array import ULA

    _, _, cube = fig12_cube
    with pytest.raises(ConfigError, match=r"^array"):
        im.discrete_returns(cube, ULA(9))


def test_reference_beat_signal_equals_radar_synthesis_and_the_chain_runs_on_it():
    from radar.synthesis import beat_signal

    rng = np.random.default_rng(21)
    ura = URA(3, 3)
    paths, dirs = im.fig12_paths(ura, rng)
    clean = beat_signal(NEAR, paths, n_ramps=4)
    ref = im.reference_beat_signal(NEAR, paths, 4, 0.0, rng)
    assert np.max(np.abs(clean - ref)) < 1e-7 * np.max(np.abs(ref))
    noisy = clean + (rng.standard_normal(clean.shape) + 1j * rng.standard_normal(clean.shape)) * np.sqrt(0.5)
    cube = im.range_cube(noisy, NEAR)
    assert im.array_altitude(cube, ura).altitude_m == pytest.approx(10.0, abs=0.1)
    ret = im.discrete_returns(cube, ura)
    for i in range(3):
        assert min(_angle_deg(ret.direction_body[i], d) for d in dirs) < 1.0


def test_descending_doppler_cancels_between_up_and_down_ramps():
    from radar.constants import SPEED_OF_LIGHT_M_S
    from radar.synthesis import beat_signal

    rng = np.random.default_rng(31)
    ura = URA(3, 3)
    paths, _ = im.fig12_paths(ura, rng)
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
    assert alt.radial_velocity_m_s == pytest.approx(v, rel=0.1)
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
        paths = im.point_scatterer_paths(ura, pts, np.array([100.0]), rng=rng, random_phase=True)
        return im.range_cube(im.reference_beat_signal(FAR, paths, 2, 1.0, rng), FAR)

    cube = cube_at(16.0)
    tol = np.radians(10.0)
    assert np.isnan(im.array_altitude(cube, ura, nadir_tolerance_rad=tol).altitude_m)
    tracked = im.array_altitude(cube, ura, nadir_tolerance_rad=tol, track_m=20.0).altitude_m
    assert tracked == pytest.approx(20.0, abs=0.1)
    assert np.isnan(im.array_altitude(cube, ura, nadir_tolerance_rad=tol, track_m=25.0).altitude_m)
    assert np.isnan(im.array_altitude(cube_at(25.0), ura, nadir_tolerance_rad=tol, track_m=20.0).altitude_m)


def test_beam_profiles_of_a_few_beams_are_kept_on_the_cube(fig12_cube):
    # the nadir beam asked for again (another ramp set, another array object) comes from the cube's store only
    # when everything it depends on is the same; the kept arrays are read-only
    ura, _, cube = fig12_cube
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
