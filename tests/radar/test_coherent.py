"""The coherent (specular) reflections: the Ament roughness factor on their power.

A rough surface of Gaussian heights (RMS sigma_h) keeps of its coherent reflection the power fraction
exp(-(2 k sigma_h cos theta)^2) = exp(-(4 pi sigma_h cos theta / lambda)^2) (Ament; the Rayleigh roughness
criterion). At 4.3 GHz (lambda 69.7 mm) and sigma_h = 1 cm at normal incidence that is -14.1 dB: a smooth
surface's specular return would be 14 dB too strong.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from radar import presets
from radar.backscatter import ConstantSigma0
from radar.constants import SPEED_OF_LIGHT_M_S as C
from radar.errors import ConfigError
from radar.propagation import Pose, RadarFrontEnd, RadioMaterial, complex_permittivity, propagate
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
