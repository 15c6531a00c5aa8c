"""Clutter texture and temporal decorrelation (radar.propagation.texture).

K-distributed clutter: a patch's intensity is tau S, tau Gamma(nu, 1/nu) and S the exponential speckle of many
scatterers, so <I^2> / <I>^2 = 2 (1 + 1/nu); over 10 000 looks (one texture patch each) the simulated intensity
must give it within 5 % (measured 2.867 for nu = 2, -4.4 %, where a look's statistical spread is 6 %; 2.350 for
nu = 5, -2.1 %). Without texture it is 2 (exponential speckle; measured 1.988). Decorrelation: the field of a hovering
aircraft's scatterers keeps exp(-(dt / T_c)^2) of its correlation after dt.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from radar import presets
from radar.backscatter import ConstantSigma0
from radar.errors import ConfigError
from radar.propagation import Pose, RadarFrontEnd, RadioMaterial, cell_hash, complex_permittivity, propagate
from radar.propagation.texture import texture_factor
from terrain import generators as g
from terrain.rays import RayCaster
from terrain.scene import Scene

EPS = complex_permittivity(15.0, 0.035, 4.3e9)
LOOKS, PER_LOOK, CELL_M = 10_000, 64, 10.0


def _looks(shape, seed=7):
    """The intensity of 10 000 looks, each PER_LOOK scatterers inside one texture patch: their phases from the
    scatterers' cell hash, their power from the simulator's texture at their positions."""
    rng = np.random.default_rng(seed)
    look = np.repeat(np.arange(LOOKS), PER_LOOK)
    pos = np.column_stack([(look + rng.uniform(0.01, 0.99, look.size)) * CELL_M,
                           rng.uniform(0.01, 0.99, look.size) * CELL_M, np.zeros(look.size)])
    idx = np.arange(look.size)
    phase = 2 * math.pi * cell_hash(seed, idx, np.zeros_like(idx), idx, idx, 2)
    amp = np.exp(1j * phase)
    if shape is not None:
        amp = amp * np.sqrt(texture_factor(seed, pos, shape, CELL_M, 0))
    field = np.bincount(look, amp.real, LOOKS) + 1j * np.bincount(look, amp.imag, LOOKS)
    return np.abs(field) ** 2 / PER_LOOK


@pytest.mark.parametrize("shape", [2.0, 5.0, None])
def test_k_distributed_intensity_second_moment(shape):
    i = _looks(shape)
    m2 = np.mean(i**2) / np.mean(i) ** 2
    expected = 2.0 * (1.0 + 1.0 / shape) if shape is not None else 2.0
    assert m2 == pytest.approx(expected, rel=0.05, abs=0)


def test_texture_is_gamma_of_mean_one_and_fixed_by_the_seed():
    rng = np.random.default_rng(1)
    pos = rng.uniform(-5e4, 5e4, (200_000, 3))
    tau = texture_factor(3, pos, 2.5, 1.0, 4)
    assert np.mean(tau) == pytest.approx(1.0, abs=0.01)
    assert np.var(tau) == pytest.approx(1 / 2.5, rel=0.03, abs=0)
    np.testing.assert_array_equal(tau, texture_factor(3, pos, 2.5, 1.0, 4))
    # one draw per patch: points of a patch share it
    same = texture_factor(3, np.array([[0.1, 0.2, 0.0], [0.9, 0.7, 0.3]]), 2.5, 1.0, 4)
    assert same[0] == same[1]
    with pytest.raises(ConfigError, match="texture_shape"):
        RadioMaterial(ConstantSigma0(-10.0), EPS, texture_shape=0.0)


def _frame(material, time_s=0.0, h=30.0):
    pre = presets.get("landing_paper")
    tx, rx = pre.budget.antenna_patterns()
    front = RadarFrontEnd(pre.fmcw.carrier_hz, pre.budget.tx_power_w, tx, rx)
    s = Scene(seed=5)
    s.add("ground", g.flat_ground(2000.0), "medium_dry_ground")
    return propagate(RayCaster(s), {0: material}, front, Pose([0.0, 0.0, h], time_s=time_s), 5)


def test_textured_scatterers_carry_tau_on_their_power():
    plain = _frame(RadioMaterial(ConstantSigma0(-10.0), EPS))
    rough = _frame(RadioMaterial(ConstantSigma0(-10.0), EPS, texture_shape=1.5, texture_cell_m=4.0))
    np.testing.assert_array_equal(plain.point, rough.point)
    tau = texture_factor(5, plain.point, 1.5, 4.0, 0)
    np.testing.assert_allclose(np.abs(rough.amplitude) ** 2, tau * np.abs(plain.amplitude) ** 2, rtol=1e-9, atol=0)
    np.testing.assert_allclose(np.angle(rough.amplitude * np.conj(plain.amplitude)), 0.0, atol=1e-9)


def test_decorrelating_speckle_keeps_the_gaussian_correlation():
    t_c = 0.2
    mat = RadioMaterial(ConstantSigma0(-10.0), EPS, correlation_time_s=t_c)
    a0 = _frame(mat, 1.0).amplitude
    assert np.mean(np.abs(a0) ** 2 / np.abs(_frame(RadioMaterial(ConstantSigma0(-10.0), EPS)).amplitude) ** 2) \
        == pytest.approx(1.0, abs=0.05)  # mean power kept
    for dt in (0.5 * t_c, t_c, 2.0 * t_c):
        a1 = _frame(mat, 1.0 + dt).amplitude
        rho = abs(np.sum(a0 * np.conj(a1))) / math.sqrt(np.sum(np.abs(a0) ** 2) * np.sum(np.abs(a1) ** 2))
        assert rho == pytest.approx(math.exp(-((dt / t_c) ** 2)), abs=0.05)
    # a frozen material's speckle does not change with time
    still = RadioMaterial(ConstantSigma0(-10.0), EPS)
    np.testing.assert_array_equal(_frame(still, 0.0).amplitude, _frame(still, 3.0).amplitude)
