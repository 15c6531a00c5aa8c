"""The coherent (specular) reflections: the Ament roughness factor on their power, and the antenna's
polarization through them.

A rough surface of Gaussian heights (RMS sigma_h) keeps of its coherent reflection the power fraction
exp(-(2 k sigma_h cos theta)^2) = exp(-(4 pi sigma_h cos theta / lambda)^2) (Ament; the Rayleigh roughness
criterion). At 4.3 GHz (lambda 69.7 mm) and sigma_h = 1 cm at normal incidence that is -14.1 dB: a smooth
surface's specular return would be 14 dB too strong.

Polarization: TE and TM Fresnel power against the closed forms of a lossless dielectric (Snell's law) at 0 deg,
45 deg and the Brewster angle atan(sqrt(eps)); on concrete at 4.3 GHz TE is 5.8 dB above TM at 45 deg. A ground
and wall dihedral seen by a linear antenna polarized along the wall is TE on both faces, across it TM on both
(the wall near its Brewster angle, 18 dB weaker), circular the mean |T + P|^2 / 4 of the two chains
(T = Gamma_TE Gamma_TE, P = Gamma_TM Gamma_TM); a conducting dihedral returns circular whole and a single
normal-incidence reflection none of it (the handedness reverses).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from radar import presets
from radar.backscatter import ConstantSigma0
from radar.constants import SPEED_OF_LIGHT_M_S as C
from radar.errors import ConfigError
from radar.propagation import (
    Pose,
    PropagationSettings,
    RadarFrontEnd,
    RadioMaterial,
    complex_permittivity,
    fresnel_coefficients,
    propagate,
)
from radar.propagation.materials import roughness_power_factor
from terrain import generators as g
from terrain.rays import RayCaster
from terrain.scene import Scene

EPS_GROUND = complex_permittivity(15.0, 0.035, 4.3e9)
EPS_WALL = complex_permittivity(5.24, 0.0462 * 4.3**0.7822, 4.3e9)
HEIGHTS_M = [0.0, 0.0025, 0.005, 0.0075, 0.01, 0.0125, 0.015, 0.0175, 0.02]


def _front():
    pre = presets.get("landing_paper")
    tx, rx = pre.budget.antenna_patterns()
    return RadarFrontEnd(pre.fmcw.carrier_hz, pre.budget.tx_power_w, tx, rx)


def _ament_db(sigma_h, cos_t, lam):
    return -10 * math.log10(math.e) * (4 * math.pi * sigma_h * cos_t / lam) ** 2


def test_the_factor_is_the_closed_form():
    lam = C / 4.3e9
    assert 10 * math.log10(roughness_power_factor(0.01, 1.0, lam)) == pytest.approx(-14.11, abs=0.01)
    assert roughness_power_factor(0.0, 0.3, lam) == 1.0
    # grazing incidence keeps the coherent part whatever the roughness (the Rayleigh criterion)
    assert roughness_power_factor(0.05, 0.0, lam) == 1.0
    with pytest.raises(ConfigError, match="rms_height_m"):
        RadioMaterial(ConstantSigma0(-30.0), EPS_GROUND, near_nadir="specular", rms_height_m=-0.01)


def test_nadir_specular_power_against_roughness():
    h = 20.0
    s = Scene(seed=5)
    s.add("ground", g.flat_ground(4000.0), "medium_dry_ground")
    caster, front = RayCaster(s), _front()
    lam = front.wavelength_m

    def below(mat):
        paths = propagate(caster, {0: mat}, front, Pose([0.0, 0.0, h]), 1)
        at = (paths.bounces == 1) & (np.abs(paths.point[:, 0]) < 1e-9) & (np.abs(paths.point[:, 1]) < 1e-9)
        return paths.amplitude[at]

    # the diffuse scatterer below the aircraft sits at the specular point too: the specular path is the other
    (foot,) = below(RadioMaterial(ConstantSigma0(-30.0), EPS_GROUND))
    powers = []
    for sigma_h in HEIGHTS_M:
        a = below(RadioMaterial(ConstantSigma0(-30.0), EPS_GROUND, near_nadir="specular", rms_height_m=sigma_h))
        spec = a[a != foot]
        assert len(a) == 2 and len(spec) == 1
        powers.append(float(np.abs(spec[0]) ** 2))
    rel_db = 10 * np.log10(np.array(powers) / powers[0])
    expected = np.array([_ament_db(x, 1.0, lam) for x in HEIGHTS_M])
    np.testing.assert_allclose(rel_db, expected, rtol=0, atol=0.2)
    assert rel_db[4] == pytest.approx(-14.1, abs=0.1)  # 1 cm
    assert rel_db[-1] < -50.0  # 2 cm: -56.5 dB


def test_dihedral_corner_carries_each_planes_factor():
    """Ground and wall, tx -> ground -> wall -> rx: the two reflections' factors at their own incidences."""
    d_wall, h = 6.0, 12.0
    s = Scene(seed=2)
    s.add("ground", g.flat_ground(600.0), "medium_dry_ground")
    s.add("wall", g.vertical_wall([d_wall, -100.0], [d_wall, 100.0], 40.0), "concrete")
    caster, front = RayCaster(s), _front()
    lam = front.wavelength_m
    cos_g, cos_w = h / math.hypot(d_wall, h), d_wall / math.hypot(d_wall, h)

    def corner_power(sg, sw):
        mats = {0: RadioMaterial(ConstantSigma0(-30.0), EPS_GROUND, near_nadir="specular", rms_height_m=sg),
                1: RadioMaterial(ConstantSigma0(-30.0), EPS_WALL, "building", near_nadir="specular", rms_height_m=sw)}
        paths = propagate(caster, mats, front, Pose([0.0, 0.0, h]), 1)
        corner = ((paths.bounces == 2) & (np.abs(paths.point[:, 0] - d_wall) < 1e-9)
                  & (np.abs(paths.point[:, 2]) < 1e-9))
        assert corner.sum() == 2
        return np.abs(paths.amplitude[corner]) ** 2

    smooth = corner_power(0.0, 0.0)
    for sg, sw in [(0.01, 0.0), (0.0, 0.01), (0.02, 0.005)]:
        rel_db = 10 * np.log10(corner_power(sg, sw) / smooth)
        expected = _ament_db(sg, cos_g, lam) + _ament_db(sw, cos_w, lam)
        np.testing.assert_allclose(rel_db, expected, rtol=0, atol=0.2)


# ------------------------------------------------------------------------------------------ polarization
def test_fresnel_te_tm_power_against_snell_closed_forms():
    eps = 5.24  # concrete's real part, lossless: Gamma_TE = -sin(t - t_t) / sin(t + t_t), TM = tan(.) / tan(.)
    brewster = math.atan(math.sqrt(eps))
    for t in (1e-6, math.radians(45.0), brewster):
        t_t = math.asin(math.sin(t) / math.sqrt(eps))
        te_closed = (math.sin(t - t_t) / math.sin(t + t_t)) ** 2
        tm_closed = (math.tan(t - t_t) / math.tan(t + t_t)) ** 2
        te, tm = fresnel_coefficients(np.array([math.cos(t)]), complex(eps, 0.0))
        assert abs(te[0]) ** 2 == pytest.approx(te_closed, rel=1e-9, abs=0)
        assert abs(tm[0]) ** 2 == pytest.approx(tm_closed, rel=1e-9, abs=1e-20)
    # normal incidence: ((sqrt eps - 1) / (sqrt eps + 1))^2 for both
    te0, tm0 = fresnel_coefficients(np.array([1.0]), complex(eps, 0.0))
    assert abs(te0[0]) ** 2 == pytest.approx(((math.sqrt(eps) - 1) / (math.sqrt(eps) + 1)) ** 2, rel=1e-12, abs=0)
    assert abs(tm0[0]) ** 2 == pytest.approx(abs(te0[0]) ** 2, rel=1e-12, abs=0)
    # TM's minimum is the Brewster angle, within 0.1 deg, lossless and on lossy concrete at 4.3 GHz
    grid = np.radians(np.arange(40.0, 89.0, 0.005))
    for e in (complex(eps, 0.0), EPS_WALL):
        _, tm = fresnel_coefficients(np.cos(grid), e)
        assert math.degrees(grid[np.argmin(np.abs(tm))]) == pytest.approx(math.degrees(brewster), abs=0.1)
    te45, tm45 = fresnel_coefficients(np.array([math.cos(math.radians(45.0))]), EPS_WALL)
    assert 10 * math.log10(abs(te45[0]) ** 2 / abs(tm45[0]) ** 2) == pytest.approx(5.81, abs=0.02)


def _dihedral(settings, eps_g=EPS_GROUND, eps_w=EPS_WALL):
    """tx -> ground -> wall -> rx power of the corner paths, and the closed-form Friis power of a unit
    coefficient, the TE and TM products (T, P) of the two faces."""
    d_wall, h = 6.0, 12.0
    s = Scene(seed=2)
    s.add("ground", g.flat_ground(600.0), "medium_dry_ground")
    s.add("wall", g.vertical_wall([d_wall, -100.0], [d_wall, 100.0], 40.0), "concrete")
    mats = {0: RadioMaterial(ConstantSigma0(-30.0), eps_g, near_nadir="specular"),
            1: RadioMaterial(ConstantSigma0(-30.0), eps_w, "building", near_nadir="specular")}
    front = _front()
    paths = propagate(RayCaster(s), mats, front, Pose([0.0, 0.0, h]), 1, settings)
    corner = (paths.bounces == 2) & (np.abs(paths.point[:, 0] - d_wall) < 1e-9) & (np.abs(paths.point[:, 2]) < 1e-9)
    assert corner.sum() == 2
    length = 2 * math.hypot(d_wall, h)
    cos_g, cos_w = h / math.hypot(d_wall, h), d_wall / math.hypot(d_wall, h)
    (te_g,), (tm_g,) = fresnel_coefficients(np.array([cos_g]), eps_g)
    (te_w,), (tm_w,) = fresnel_coefficients(np.array([cos_w]), eps_w)
    gain = front.tx_pattern.gain(math.atan2(d_wall, h))
    unit = front.tx_power_w * gain**2 * front.wavelength_m**2 / ((4 * math.pi) ** 2 * length**2)
    return np.abs(paths.amplitude[corner]) ** 2, unit, te_g * te_w, tm_g * tm_w


def test_dihedral_power_for_each_antenna_polarization():
    # the wall runs North (scene y = radar x at heading 0); the plane of incidence is East-Up
    p, unit, t, q = _dihedral(PropagationSettings(polarization="linear", polarization_angle_rad=0.0))
    np.testing.assert_allclose(p, unit * abs(t) ** 2, rtol=1e-9, atol=0)  # along the wall: TE on both faces
    p_te, *_ = _dihedral(PropagationSettings(polarization="te"))
    np.testing.assert_allclose(p_te, p, rtol=1e-9, atol=0)
    p90, *_ = _dihedral(PropagationSettings(polarization="linear", polarization_angle_rad=math.pi / 2))
    np.testing.assert_allclose(p90, unit * abs(q) ** 2, rtol=1e-9, atol=0)  # across it: TM on both
    assert 10 * math.log10(p[0] / p90[0]) > 15.0  # the wall at 63 deg, near its Brewster angle
    p45, *_ = _dihedral(PropagationSettings(polarization="linear", polarization_angle_rad=math.pi / 4))
    np.testing.assert_allclose(p45, unit * abs(t - q) ** 2 / 4, rtol=1e-9, atol=0)
    pc, *_ = _dihedral(PropagationSettings(polarization="circular"))
    np.testing.assert_allclose(pc, unit * abs(t + q) ** 2 / 4, rtol=1e-9, atol=0)


def test_circular_sees_even_bounces_and_not_odd_ones():
    metal = complex_permittivity(1.0, 1e7, 4.3e9)
    pc, unit, *_ = _dihedral(PropagationSettings(polarization="circular"), metal, metal)
    np.testing.assert_allclose(pc, unit, rtol=2e-3, atol=0)  # a conducting dihedral: all of it
    h = 20.0
    s = Scene(seed=5)
    s.add("ground", g.flat_ground(4000.0), "medium_dry_ground")
    mat = RadioMaterial(ConstantSigma0(-60.0), EPS_GROUND, near_nadir="specular")
    front = _front()
    nadir = {}
    for pol in ("linear", "circular"):
        paths = propagate(RayCaster(s), {0: mat}, front, Pose([0.0, 0.0, h]), 1, PropagationSettings(polarization=pol))
        at = (paths.bounces == 1) & (np.abs(paths.point[:, 0]) < 1e-9) & (np.abs(paths.point[:, 1]) < 1e-9)
        nadir[pol] = float(np.max(np.abs(paths.amplitude[at]) ** 2, initial=0.0))
    gamma = (1 - np.sqrt(EPS_GROUND)) / (1 + np.sqrt(EPS_GROUND))
    g0 = front.tx_pattern.peak_gain
    expected = front.tx_power_w * g0**2 * front.wavelength_m**2 * abs(gamma) ** 2 / ((4 * math.pi) ** 2 * (2 * h) ** 2)
    assert nadir["linear"] == pytest.approx(expected, rel=1e-9, abs=0)
    assert nadir["circular"] < 1e-6 * expected  # only the -60 dB diffuse scatterer below is left
