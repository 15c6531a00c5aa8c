import math

import numpy as np
import pytest

from radar.antenna import (
    CosinePowerPattern,
    GaussianBeam,
    IsotropicElement,
    gaussian_beamwidth_from_gain,
    gaussian_gain_from_beamwidth,
    half_power_beamwidth_rad,
    kraus_gain_from_beamwidth,
    off_boresight_rad,
    two_way_half_angle_rad,
)
from radar.errors import ConfigError


def test_gaussian_beam_half_power_and_two_way_angles():
    beam = GaussianBeam(32.0, math.radians(5.1))
    assert beam.peak_gain == pytest.approx(10**3.2)
    assert beam.gain(math.radians(2.55)) == pytest.approx(beam.peak_gain / 2, rel=1e-12, abs=0)
    assert half_power_beamwidth_rad(beam) == pytest.approx(math.radians(5.1), rel=1e-9, abs=0)
    # two-way: G^2 halves where G is -1.5 dB, at Phi / (2 sqrt 2)
    psi2 = two_way_half_angle_rad(beam)
    assert psi2 == pytest.approx(math.radians(5.1) / (2 * math.sqrt(2)), rel=1e-9, abs=0)
    assert beam.two_way_half_angle_rad == pytest.approx(psi2, rel=1e-9, abs=0)
    assert (beam.gain(psi2) / beam.peak_gain) ** 2 == pytest.approx(0.5, rel=1e-9, abs=0)
    assert beam.gain(2.0) == 0.0  # nothing behind the antenna


def test_gaussian_gain_from_beamwidth_matches_integrated_directivity():
    phi = math.radians(5.1)
    beam = GaussianBeam.from_beamwidth(phi)
    # directivity = 4 pi / integral of the normalized pattern over the sphere
    psi = np.linspace(0, math.pi / 2, 200001)
    omega = np.trapezoid(beam.gain(psi) / beam.peak_gain * 2 * math.pi * np.sin(psi), psi)
    assert 4 * math.pi / omega == pytest.approx(beam.peak_gain, rel=2e-3, abs=0)
    # Table II: 5.1 deg is 32.0 dBi by Kraus, 31.5 dBi as a Gaussian beam; the paper prints 32 dBi
    assert 10 * math.log10(kraus_gain_from_beamwidth(phi)) == pytest.approx(32.0, abs=0.05)
    assert 10 * math.log10(gaussian_gain_from_beamwidth(phi)) == pytest.approx(31.46, abs=0.05)
    assert gaussian_beamwidth_from_gain(gaussian_gain_from_beamwidth(phi)) == pytest.approx(phi)


def test_cos_n_pattern():
    pat = CosinePowerPattern(4.0)
    assert pat.peak_gain == pytest.approx(10.0)  # 2 (n + 1): radiates into the front hemisphere
    psi = np.linspace(0, math.pi / 2, 100001)
    total = np.trapezoid(pat.gain(psi) * 2 * math.pi * np.sin(psi), psi)
    assert total == pytest.approx(4 * math.pi, rel=1e-6, abs=0)
    hp = math.acos(2 ** (-1 / 4))
    assert pat.half_power_beamwidth_rad == pytest.approx(2 * hp)
    assert half_power_beamwidth_rad(pat) == pytest.approx(2 * hp, rel=1e-9, abs=0)
    assert two_way_half_angle_rad(pat) == pytest.approx(pat.two_way_half_angle_rad, rel=1e-9, abs=0)
    p2 = CosinePowerPattern.from_beamwidth(math.radians(40.0))
    assert p2.half_power_beamwidth_rad == pytest.approx(math.radians(40.0))


def test_direction_input_and_boresight():
    beam = GaussianBeam(20.0, math.radians(10.0))
    dirs = np.array([[0, 0, 1.0], [math.sin(0.05), 0, math.cos(0.05)], [0, 1.0, 0]])
    psi = off_boresight_rad(dirs)
    np.testing.assert_allclose(psi, [0, 0.05, math.pi / 2], atol=1e-12)
    np.testing.assert_allclose(beam.gain_direction(dirs * 3.0), beam.gain(psi))
    fwd = GaussianBeam(20.0, math.radians(10.0), boresight=(1.0, 0.0, 0.0))
    assert fwd.gain_direction([1.0, 0, 0]) == pytest.approx(100.0)
    # shapes are kept
    assert beam.gain(np.zeros((2, 3))).shape == (2, 3)
    assert beam.gain_direction(np.ones((4, 5, 3))).shape == (4, 5)


def test_isotropic_and_bad_input():
    iso = IsotropicElement()
    np.testing.assert_allclose(iso.gain(np.array([0.0, 1.0, 3.0])), 1.0)
    with pytest.raises(ConfigError, match=r"^beamwidth_rad"):
        GaussianBeam(10.0, 0.0)
    with pytest.raises(ConfigError, match=r"^exponent"):
        CosinePowerPattern(-1.0)
    with pytest.raises(ConfigError, match=r"^boresight"):
        GaussianBeam(10.0, 0.1, boresight=(0, 0, 0))


def test_two_way_cone_at_any_level_matches_the_gaussian_closed_form():
    """G^2 falls L dB at psi = Phi sqrt(L ln 10 / (80 ln 2)) for a Gaussian beam: 21.3 deg at 3 dB and
    60.2 deg at 24 dB for a 60.3 deg beam; a level that is not a positive number is refused."""
    phi = math.radians(60.34)
    beam = GaussianBeam(10.0, phi)
    for level in (3.0, 10.0, 24.0):
        psi = two_way_half_angle_rad(beam, beam, level_db=level)
        assert psi == pytest.approx(phi * math.sqrt(level * math.log(10) / (80 * math.log(2))), rel=1e-9, abs=0)
        assert two_way_half_angle_rad(beam, level_db=level) == pytest.approx(psi, rel=1e-9, abs=0)
    assert math.degrees(two_way_half_angle_rad(beam, beam, 24.0)) == pytest.approx(60.2, abs=0.1)
    with pytest.raises(ConfigError, match="level_db"):
        two_way_half_angle_rad(beam, level_db=-3.0)


@pytest.mark.parametrize("pattern", [GaussianBeam(20.0, np.radians(30.0)), CosinePowerPattern(4.0),
                                     CosinePowerPattern.from_beamwidth(np.radians(60.0), 9.0, (0.3, 0.0, 1.0))])
def test_gain_rotated_turns_the_boresight_not_the_directions(pattern):
    # gain_rotated(d, R) is gain_direction(d @ R): the same gains to rounding, behind the antenna included
    rng = np.random.default_rng(4)
    a, b, c = rng.uniform(-np.pi, np.pi, 3)
    rot = (np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
           @ np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
           @ np.array([[np.cos(c), 0, np.sin(c)], [0, 1, 0], [-np.sin(c), 0, np.cos(c)]]))
    d = rng.standard_normal((500, 3)) * rng.uniform(0.5, 3.0, (500, 1))
    ref = pattern.gain_direction(d @ rot)
    got = pattern.gain_rotated(d, rot)
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-15 * pattern.peak_gain)
    assert np.sum(ref == 0) > 100  # half the directions lie behind the antenna


def test_gain_rotated_keeps_a_non_circular_pattern():
    """A pattern with a gain_direction of its own (gain by body x only) is evaluated on the rotated
    directions, not on the angle to the boresight."""
    from radar.antenna import _Pattern

    class XOnly(_Pattern):
        boresight = (0.0, 0.0, 1.0)
        peak_gain = 1.0

        def gain(self, psi):
            return np.ones_like(np.asarray(psi, dtype=float))

        def gain_direction(self, directions):
            return np.abs(np.asarray(directions)[..., 0])

    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # body x -> scene y
    dirs = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    assert np.allclose(XOnly().gain_rotated(dirs, rot), [1.0, 0.0])
