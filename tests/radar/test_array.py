"""Arrays: geometry, the paper's ULA convention, near-field phases, array factor and beamwidths."""

import numpy as np
import pytest

from radar.array import (
    ULA,
    URA,
    azel_from_direction,
    cross_array,
    direction_from_azel,
    from_positions,
)
from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError

LAM = SPEED_OF_LIGHT_M_S / 4.3e9


def test_ula_positions_are_centred_at_half_wavelength_along_y():
    ula = ULA(8)
    assert np.allclose(np.diff(ula.positions_m[:, 1]), LAM / 2)
    assert np.allclose(ula.positions_m[:, [0, 2]], 0)
    assert np.allclose(ula.phase_centre_m, 0)
    # 2 D^2 / lambda of 8 elements at lambda/2 and 4.3 GHz: 2 (3.5 lambda)^2 / lambda = 24.5 lambda
    assert ula.far_field_distance_m == pytest.approx(24.5 * LAM, rel=1e-12, abs=0)
    assert ula.far_field_distance_m == pytest.approx(1.708, abs=0.005)


def test_spacing_over_half_wavelength_is_refused_with_the_reason():
    with pytest.raises(ConfigError, match=r"^spacing_wavelengths: .*grating lobes"):
        ULA(4, 0.6)
    with pytest.raises(ConfigError, match=r"^spacing_wavelengths"):
        URA(2, 2, (0.5, 0.7))
    assert ULA(4, 0.6, allow_grating_lobes=True).spacing_wavelengths == 0.6
    with pytest.raises(ConfigError, match=r"^n_elements"):
        ULA(0)


def test_azel_convention_nadir_is_plus_90_deg_elevation():
    assert np.allclose(direction_from_azel(0.0, np.pi / 2), [0, 0, 1])
    assert np.allclose(direction_from_azel(np.pi / 2, 0.0), [0, 1, 0])
    assert np.allclose(direction_from_azel(0.0, 0.0), [1, 0, 0])
    rng = np.random.default_rng(0)
    az, el = rng.uniform(-np.pi, np.pi, 50), rng.uniform(-1.5, 1.5, 50)
    az2, el2 = azel_from_direction(direction_from_azel(az, el))
    assert np.allclose(az2, az) and np.allclose(el2, el)


def test_ula_steering_is_eq_16_up_to_a_common_phase():
    ula = ULA(8)
    theta = np.radians(np.linspace(-80, 80, 33))
    a = ula.steering_theta(theta)
    paper = ula.paper_steering(theta)
    mu = 2 * np.pi * 0.5 * np.sin(theta)
    assert np.allclose(paper, np.exp(-1j * mu[:, None] * np.arange(8)))
    assert np.allclose(a, paper * np.exp(1j * mu[:, None] * 3.5), atol=1e-12)
    # element 2 lags element 1 by mu for theta > 0 (towards +y): eq. (15)'s sign
    assert np.allclose(np.angle(paper[:, 1] / paper[:, 0]), -mu)


def test_3d_steering_agrees_with_theta_steering():
    ula = ULA(6)
    rng = np.random.default_rng(1)
    d = rng.standard_normal((40, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    theta = ula.theta_from_direction(d)
    assert np.allclose(ula.steering(d), ula.steering_theta(theta), atol=1e-12)
    # theta = asin(cos(el) sin(az)) for an array along y
    az, el = azel_from_direction(d)
    assert np.allclose(theta, np.arcsin(np.cos(el) * np.sin(az)))
    assert np.allclose(ula.theta_from_direction(ula.direction_from_theta(0.4)), 0.4)


def test_exact_phases_equal_spherical_wave_geometry_and_plane_waves_beyond_1_km():
    ura = URA(4, 2)
    rng = np.random.default_rng(2)
    dirs = rng.standard_normal((200, 3))
    dirs[:, 2] = np.abs(dirs[:, 2])
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    for r in (0.5, 2.0, 5.0, 10.0):
        x = r * dirs
        # independent: receive delays from the geometry, IF phase +2 pi f_c tau, relative to the centre
        tau_m = np.sqrt(((x[:, None, :] - ura.positions_m[None]) ** 2).sum(-1)) / SPEED_OF_LIGHT_M_S
        tau_c = np.linalg.norm(x, axis=1)[:, None] / SPEED_OF_LIGHT_M_S
        expected = 2 * np.pi * 4.3e9 * (tau_m - tau_c)
        assert np.max(np.abs(ura.exact_phases(x) - expected)) < 1e-6
    plane = np.angle(ura.steering(dirs))
    far = np.angle(np.exp(1j * ura.exact_phases(1000.0 * dirs)))
    assert np.max(np.abs(np.angle(np.exp(1j * (far - plane))))) < 1e-3
    near = np.angle(np.exp(1j * ura.exact_phases(1.0 * dirs)))
    assert np.max(np.abs(np.angle(np.exp(1j * (near - plane))))) > 0.05  # near field matters at 1 m


@pytest.mark.parametrize("level_db", [-3.0, -4.0])
def test_beamwidth_equals_brute_force_array_factor_for_2_to_32_elements(level_db):
    step = 4e-6
    t = np.arange(0, np.pi / 2, step)
    for m in range(2, 33):
        ula = ULA(m)
        n = np.arange(m) - (m - 1) / 2
        # brute force: the array factor as an explicit sum over elements on a dense grid, crossing by
        # linear interpolation (broadside beam, symmetric)
        width_guess = 4.0 / m
        tt = t[t < width_guess]
        af = np.abs(np.exp(-1j * np.pi * np.sin(tt)[:, None] * n).sum(1) / m) ** 2
        p_db = 10 * np.log10(af)
        i = np.nonzero(p_db < level_db)[0][0]
        edge = tt[i - 1] + (level_db - p_db[i - 1]) / (p_db[i] - p_db[i - 1]) * step
        assert ula.beamwidth_rad(level_db) == pytest.approx(2 * edge, abs=1e-7)
    # the large-M limit 0.886 lambda / (M Delta) for -3 dB
    assert ULA(32).beamwidth_rad(-3.0) == pytest.approx(0.8859 * 2 / 32, rel=0.01, abs=0)


def test_steered_beamwidth_and_the_generic_cut_agree():
    for m in (3, 8, 16):
        ula = ULA(m)
        for th0 in (0.0, np.radians(30.0)):
            d0 = ula.direction_from_theta(th0)
            cut = ula.beamwidth_cut_rad(-4.0, steer_direction=d0, cut_axis=[1, 0, 0])
            assert cut == pytest.approx(ula.beamwidth_rad(-4.0, th0), rel=1e-9, abs=0)
    # steered off broadside the beam widens roughly as 1 / cos(theta0)
    ula = ULA(16)
    ratio = ula.beamwidth_rad(-3, np.radians(45)) / ula.beamwidth_rad(-3)
    assert ratio == pytest.approx(1 / np.cos(np.radians(45)), rel=0.02, abs=0)


def test_array_factor_is_one_at_the_steering_direction_and_zero_at_the_first_null():
    ula = ULA(8)
    d0 = ula.direction_from_theta(0.2)
    assert abs(ula.array_factor(d0, steer_direction=d0)) == pytest.approx(1.0)
    null = np.arcsin(np.sin(0.2) + 2 / 8)  # psi = 2 pi / M
    assert abs(ula.array_factor(ula.direction_from_theta(null), steer_direction=d0)) < 1e-12
    assert np.allclose(ula.array_factor_theta(np.array([null]), 0.2), 0, atol=1e-12)
    assert ula.beam_pattern_db(d0, steer_direction=d0) == pytest.approx(0.0)


def test_ura_cross_and_arbitrary_arrays():
    ura = URA(4, 2)
    assert ura.n_elements == 8
    assert np.allclose(np.ptp(ura.positions_m, axis=0), [1.5 * LAM, 0.5 * LAM, 0])
    a, b = ura.subarray_indices("x")
    assert np.allclose(ura.positions_m[b] - ura.positions_m[a], [LAM / 2, 0, 0])
    cross = cross_array(3)
    assert cross.n_elements == 13
    assert cross.aperture_m == pytest.approx(3 * LAM)
    arr = from_positions([[0, 0, 0], [0.01, 0.02, 0.0], [0.0, 0.03, 0.01]])
    assert arr.steering(np.array([0, 0, 1.0])).shape == (3,)
    with pytest.raises(ConfigError, match=r"^positions_m"):
        from_positions(np.zeros((3, 2)))


def test_element_pattern_scales_steering_by_sqrt_gain():
    from radar.antenna import CosinePowerPattern

    # cos^2 with unit peak gain: amplitude cos(angle off body +z) = sin(elevation)
    ula = ULA(4, element_pattern=CosinePowerPattern(2.0, peak_gain_dbi=0.0))
    d = direction_from_azel(0.0, np.radians(60))
    assert np.allclose(np.abs(ula.steering(d)), np.sin(np.radians(60)))
    with pytest.raises(ConfigError, match=r"^element_pattern"):
        ULA(4, element_pattern=object())
