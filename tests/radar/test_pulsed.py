"""Interrupted FM-CW: the gating model against a brute-force time-domain gating, and its design numbers."""

import numpy as np
import pytest

from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError
from radar.paths import PathSet
from radar.pulsed import InterruptedFMCW
from radar.waveform import FMCWParams

LANDING = FMCWParams(4.3e9, 200e6, 300.0, 50e3, shape="triangle", sampling="iq", max_range_m=30.0)


@pytest.mark.parametrize("duty", [0.25, 0.5, 0.7])
def test_overlap_fraction_equals_brute_force_gating(duty):
    g = InterruptedFMCW(LANDING, duty, 1e-6)
    # time grid of 2000 samples per PRI over 50 PRIs; a slow beat tone, gated by tx(t - tau) rx(t)
    t = np.arange(50 * 2000) * (1e-6 / 2000)
    f_b = 2e3
    taus = np.linspace(0, 2e-6, 41)
    tone = np.exp(2j * np.pi * f_b * t)
    brute = []
    for tau in taus:  # a few dozen delays
        gate = g.transmit_on(t - tau) & g.receive_on(t)
        brute.append(abs(np.vdot(tone, tone * gate)) / t.size)
    assert np.allclose(g.overlap_fraction(taus), brute, atol=2e-3)
    assert g.overlap_fraction(0.0) == 0.0  # the coupling / nearest returns are eclipsed
    assert g.overlap_fraction(1e-6) == pytest.approx(0.0, abs=1e-12)  # first blind range


def test_gated_noise_keeps_one_minus_d_of_its_power():
    g = InterruptedFMCW(LANDING, 0.3, 1e-6)
    rng = np.random.default_rng(0)
    n_per_adc = 4000  # 20 PRIs per ADC sample at 200 fine samples per PRI
    t = np.arange(400 * n_per_adc) * (1e-6 / 200)
    w = rng.standard_normal(t.size)
    lp = lambda x: x.reshape(-1, n_per_adc).mean(axis=1)  # noqa: E731  (ideal low-pass + decimation)
    ratio = np.var(lp(w * g.receive_on(t))) / np.var(lp(w))
    assert ratio == pytest.approx(g.noise_power_factor, rel=0.15, abs=0)


def test_snr_cost_min_range_and_blind_ranges():
    g = InterruptedFMCW.for_range(LANDING, 10.0, 0.5)  # plateau (a point for d = 1/2) at 10 m
    tau10 = 2 * 10.0 / SPEED_OF_LIGHT_M_S
    assert g.pri_s == pytest.approx(4 * 10.0 / SPEED_OF_LIGHT_M_S, rel=1e-12, abs=0)
    assert g.eclipsing_factor(tau10) == pytest.approx(1.0)
    assert g.snr_change_db(tau10, "peak") == pytest.approx(10 * np.log10(0.5), abs=1e-9)  # -3 dB
    assert g.snr_change_db(tau10, "average") == pytest.approx(0.0, abs=1e-9)
    r3 = g.min_range_m(3.0)
    assert g.eclipsing_factor(2 * r3 / SPEED_OF_LIGHT_M_S) == pytest.approx(10 ** (-3 / 20))
    assert r3 == pytest.approx(10.0 * 10 ** (-3 / 20))
    assert np.allclose(g.blind_ranges_m(45.0), [0.0, 20.0, 40.0])
    s = g.summary([2.0, 10.0])
    assert s["snr_change_peak_db"][0] < s["snr_change_peak_db"][1] - 10  # 2 m is mostly eclipsed
    quarter = InterruptedFMCW.for_range(LANDING, 5.0, 0.25)
    lo, hi = quarter.plateau_m()
    assert lo == pytest.approx(5.0) and hi == pytest.approx(15.0)
    assert quarter.snr_change_db(2 * 10.0 / SPEED_OF_LIGHT_M_S) == pytest.approx(
        20 * np.log10(0.25) - 10 * np.log10(0.75))


def test_gate_paths_scales_amplitudes_and_bad_inputs_are_refused():
    g = InterruptedFMCW(LANDING, 0.5, 1e-6)
    p = PathSet.single_element([0.25e-6, 0.5e-6], [1.0, 2.0])
    gp = g.gate_paths(p)
    assert np.allclose(gp.amplitude, [0.25, 1.0])
    with pytest.raises(ConfigError, match=r"^duty_cycle"):
        InterruptedFMCW(LANDING, 1.0, 1e-6)
    with pytest.raises(ConfigError, match=r"^pri_s"):
        InterruptedFMCW(LANDING, 0.5, 1e-3)  # PRF 1 kHz is inside the beat band
