import pytest

from radar.noise import noise_power_eq9_w, noise_power_w, system_temperature_k


def test_system_temperature_of_a_6db_receiver():
    # F = 3.981: T_sys = 210 + 290 * 2.981 = 1074.5 K
    assert system_temperature_k(210.0, 6.0) == pytest.approx(210 + 290 * (10**0.6 - 1), rel=1e-12, abs=0)


def test_noise_power_forms():
    assert noise_power_w(290.0, 1.0) == pytest.approx(4.0039e-21, rel=1e-4, abs=0)  # -174 dBm/Hz
    # eq. (9) as printed with Table II: k 210 K 200 kHz 6 dB = 2.31e-15 W
    assert noise_power_eq9_w(210.0, 200e3, 6.0) == pytest.approx(1.380649e-23 * 210 * 200e3 * 10**0.6, rel=1e-12, abs=0)
