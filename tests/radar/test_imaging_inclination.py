"""radar.imaging.inclination: the slope and aspect of tilted planes (diffuse and specular, moving frames and
frozen single looks, with the Cramer-Rao bound) and the plane fit through points."""

import numpy as np
import pytest

from radar import imaging as im
from radar import scenes
from radar.antenna import CosinePowerPattern
from radar.array import URA
from radar.errors import ConfigError
from radar.frames import body_to_scene
from radar.paths import PathSet
from tests.radar.test_imaging import FAR


@pytest.fixture(autouse=True, scope="module")
def _one_blas_thread():
    # the plane-model fit multiplies many 9 x 9 to 36 x 36 matrices: BLAS threads only contend for the
    # cores (much slower on a loaded machine)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


def _tilted_plane_cube(seed, tilt_rad, aspect_rad, altitude_m, pitch_rad, looks=16, gamma=1.0, max_off_deg=45.0,
                       n_scatterers=30000, ura=None):
    pat = CosinePowerPattern(4.0)
    ura = URA(3, 3, element_pattern=pat) if ura is None else ura
    rot = body_to_scene(0.0, pitch_rad, 0.0)
    # upward normal leaning towards the downhill bearing (from North towards East)
    normal = np.array([np.sin(tilt_rad) * np.sin(aspect_rad), np.sin(tilt_rad) * np.cos(aspect_rad), np.cos(tilt_rad)])
    rng = np.random.default_rng(seed)
    diffuse = scenes.plane_scatterer_paths(ura, rot, altitude_m, n_scatterers, rng,
                                           max_off_nadir_rad=np.radians(max_off_deg), element_pattern=pat,
                                           normal_scene=normal)
    spec = scenes.specular_plane_path(ura, rot, altitude_m, normal, gamma, element_pattern=pat)
    paths = PathSet.concatenate([diffuse, spec])
    amps = np.concatenate([scenes.speckle_looks(diffuse, looks, rng), np.tile(spec.amplitude, (looks, 1))], axis=1)
    noise = np.sum(np.abs(diffuse.amplitude[diffuse.element == 0]) ** 2) / 100
    x = scenes.reference_beat_signal(FAR, paths, 1, noise, rng, look_amplitudes=amps)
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


@pytest.mark.parametrize("seed, altitude_m, pitch_deg", [(1, 20.0, 0.0), (2, 50.0, 15.0)])
def test_plane_tilted_30_deg_fitted_normal_makes_the_array_altitude_vertical(seed, altitude_m, pitch_deg):
    # the fitted plane's normal turns the foot's range D = h cos 30 deg into the vertical D / cos 30 deg: the
    # closed form h within 1 % (0.2 m at 20 m, a fifth of the 2.7 m correction; measured 0.02 % and 0.01 %,
    # and under 0.1 % at 30 and 40 m); the nadir beam alone reads 1-9 % short on these frames
    tilt, aspect = np.radians(30.0), np.radians(250.0)
    ura, rot, cube = _tilted_plane_cube(seed, tilt, aspect, altitude_m, np.radians(pitch_deg), max_off_deg=60.0)
    fit = im.ground_inclination(cube, ura, rot)
    assert np.degrees(abs(fit.slope_rad - tilt)) < 0.5
    est = im.array_altitude(cube, ura, rot, ground_normal=fit.normal)
    assert est.range_m == pytest.approx(altitude_m * np.cos(tilt), rel=0.01, abs=0)
    assert est.altitude_m == pytest.approx(est.range_m / fit.normal[2], rel=1e-12, abs=0)
    assert est.altitude_m == pytest.approx(altitude_m, rel=0.01, abs=0)
    assert im.array_altitude(cube, ura, rot).altitude_m < altitude_m * (1 - 0.01)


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
    rot = body_to_scene(0.0, pitch_rad, 0.0)
    rng = np.random.default_rng(seed)
    paths = scenes.plane_scatterer_paths(ura, rot, altitude_m, n_scatterers, rng,
                                         max_off_nadir_rad=np.radians(max_off_deg), element_pattern=pat,
                                         normal_scene=_tilted_normal(np.radians(10), np.radians(55)),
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
