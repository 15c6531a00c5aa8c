import math

import pytest

from radar import presets
from radar.budget import design_numbers
from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError


def test_names_and_get():
    assert presets.names() == ["itu_altimeter", "landing_paper", "mars_20hz", "mars_bench", "mars_table2"]
    with pytest.raises(ConfigError, match=r"^preset: unknown radar 'mars'"):
        presets.get("mars")


def test_landing_paper_800_hz_per_metre():
    p = presets.get("landing_paper")
    assert p.fmcw.sweep_bandwidth_hz == 200e6 and p.fmcw.modulation_hz == 300.0
    # eq. (14): 8 (100 MHz) (300 Hz) / c = 800 Hz per metre (c = 3e8 in the paper)
    assert p.fmcw.beat_hz_per_m == pytest.approx(800.0, rel=1e-3, abs=0)
    assert 10.0 <= p.budget.tx_power_dbm <= 27.0 and p.budget.tx_gain_dbi == 10.0


def test_mars_table2():
    p = presets.get("mars_table2")
    assert p.fmcw.wavelength_m == pytest.approx(0.0124, abs=2e-5)
    assert p.fmcw.n_samples == 1024
    assert p.max_range_m == pytest.approx(3100, abs=10)  # 200 kHz Nyquist beat
    assert p.fmcw.fft_bin_range_m == pytest.approx(6.05, abs=0.01)  # eq. (8)
    b = p.budget
    assert (b.tx_power_dbm, b.tx_gain_dbi, b.feeder_loss_db, b.temperature_k, b.noise_figure_db) == (23, 32, 1, 210, 6)
    assert b.eq9_bandwidth_hz == 200e3 and math.degrees(b.beamwidth_rad) == pytest.approx(5.1)


def test_mars_20hz_reaches_10km():
    p = presets.get("mars_20hz")
    assert p.max_range_m == 10_000.0
    assert p.fmcw.beat_hz(10_000.0) <= 200e3  # Fig. 5: f_m <= 20.0 Hz for 10 km
    assert p.fmcw.fft_bin_range_m == pytest.approx(6.046 * 66.7 / 20.0, rel=1e-3, abs=0)


def test_mars_bench():
    p = presets.get("mars_bench")
    d = design_numbers(p.fmcw, p.budget)
    # eq. (8) with N = 1024: c / (4 f_m 200 MHz) * 400 kS/s / 1024 = 0.146 m. The paper prints 0.09 m and
    # measured a 0.31 m spread (quoted, not asserted)
    assert d["fft_bin_range_m"] == pytest.approx(0.146, abs=0.001)
    assert p.installation_delay_s * SPEED_OF_LIGHT_M_S / 2 == pytest.approx(2.25)
    assert p.highpass_hz == 15e3
    # the paper: 64 kHz expected at 24 m, about 70 kHz measured with the cable delay
    assert 2 * 24.0 / SPEED_OF_LIGHT_M_S * p.fmcw.slope_hz_per_s == pytest.approx(64e3, rel=0.002, abs=0)
    assert p.fmcw.beat_hz(24.0) == pytest.approx(70e3, rel=0.02, abs=0)
    assert (p.budget.tx_power_dbm, p.budget.tx_gain_dbi) == (19.0, 21.0)


def test_itu_altimeter():
    p = presets.get("itu_altimeter")
    assert p.max_range_m == 1676.0
    assert p.budget.tx_power_dbm == pytest.approx(26.02, abs=0.01)
    assert math.degrees(p.budget.beamwidth_rad) == 40.0
    assert p.fmcw.modulation_hz == 143.0 and p.fmcw.sweep_bandwidth_hz == 150e6
    assert p.fmcw.beat_hz(1676.0) < p.fmcw.nyquist_hz


def test_preset_receiver_carries_the_link_budget_noise_and_filter():
    from radar.presets import get

    bench = get("mars_bench")
    rx = bench.receiver(coupling_range_m=1.5, coupling_power_w=1e-9)
    assert rx.highpass_hz == 15e3 and rx.coupling_range_m == 1.5
    table2 = get("mars_table2").receiver()
    assert table2.loss_db == 1.0 and table2.highpass_hz is None
    # T_sys of Table II: 210 K + 290 K (10^0.6 - 1) = 1074.5 K, the same as the link budget's
    assert table2.system_temperature_k == pytest.approx(get("mars_table2").budget.system_temperature_k, rel=1e-12,
                                                        abs=0)
