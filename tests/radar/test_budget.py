import math

import numpy as np
import pytest
from scipy.special import dawsn

from radar import presets
from radar.antenna import CosinePowerPattern, GaussianBeam, IsotropicElement
from radar.backscatter import ConstantSigma0, mars_estimate
from radar.budget import (
    LinkBudget,
    default_altitudes_m,
    design_numbers,
    fft_bin_range_eq8_m,
    footprint_integral,
    illuminated_area_eq10_m2,
    received_power_eq10_w,
    received_power_footprint_w,
    received_power_gaussian_beam_w,
    received_power_point_w,
    relative_attenuation_db,
    round_trip_delay_s,
    snr_eq10_db,
    snr_footprint_db,
    snr_rows,
)
from radar.errors import ConfigError

PHI = math.radians(5.1)


def _db(x):
    return 10 * math.log10(x)


def test_eq9_as_printed_at_10km_and_tsys():
    # Mars paper Fig. 12: sigma0 = -20 dB at 10 km with Table II. Hand: P_t 0.1995 W, G^2 10^6.4,
    # lambda 12.4 mm, sigma = 0.01 pi 1e8 tan^2(2.55 deg)/1.33^2 = 3523 m^2, L_s 1.259, kTBF 2.3085e-15 W
    lb = LinkBudget(23, 32, 32, PHI, 1.0, 6.0, 210.0, 210.0, 200e3)
    hand = (0.19953 * 10**6.4 * 0.0124**2 * 3522.7) / ((4 * math.pi) ** 3 * 1e16 * 10**0.1
                                                        * 1.380649e-23 * 210 * 200e3 * 10**0.6)
    assert snr_eq10_db(lb, 0.0124, 200e3, 10e3, -20.0, "eq9") == pytest.approx(_db(hand), abs=0.01)
    assert snr_eq10_db(lb, 0.0124, 200e3, 10e3, -20.0, "eq9") == pytest.approx(6.73, abs=0.02)
    # T_sys = 210 + 290 (10^0.6 - 1) = 1074.5 K instead of T F = 836 K: 1.09 dB less over the same 200 kHz
    assert snr_eq10_db(lb, 0.0124, 200e3, 10e3, -20.0, "tsys") == pytest.approx(5.64, abs=0.02)
    # and the real IF's noise over f_s = 400 kHz (its 200 kHz band holds both sidebands' noise): 3.01 dB less
    assert snr_eq10_db(lb, 0.0124, 400e3, 10e3, -20.0, "tsys") == pytest.approx(2.63, abs=0.02)


def test_fig12_preset_mars_20hz_above_the_6db_line():
    p = presets.get("mars_20hz")
    rows = snr_rows(p.fmcw, p.budget)
    at10 = [r for r in rows if r["altitude_m"] == 10_000.0 and r["sigma0_db"] == -20.0]
    assert len(at10) == 1
    r = at10[0]
    assert r["snr_db"] == pytest.approx(6.7, abs=0.05) and r["snr_db"] > 6.0  # eq. (9) as printed
    # the simulation's noise: T_sys (1.09 dB) over f_s = 400 kHz (3.01 dB), 4.1 dB below eq. (9) as printed
    assert r["snr_tsys_db"] == pytest.approx(2.64, abs=0.02) and r["snr_tsys_db"] < 6.0
    # the footprint integral of a Gaussian beam is about 1 dB above eq. (10)
    assert r["snr_footprint_tsys_db"] - r["snr_tsys_db"] == pytest.approx(1.05, abs=0.05)
    # SNR falls as R^-2 for an extended target
    a = {x["altitude_m"]: x["snr_db"] for x in rows if x["sigma0_db"] == 0.0}
    assert a[1000.0] - a[10_000.0] == pytest.approx(20.0, abs=1e-9)


def _gaussian_closed_form(g0, phi, sigma0):
    """Hand: J = 2 pi G0^2 sigma0 int_0^inf exp(-8 ln2 psi^2/Phi^2) sin psi cos psi d psi
    = 2 pi G0^2 sigma0 * (1 / (2 sqrt b)) F(1 / sqrt b), b = 8 ln 2 / Phi^2, F = Dawson's integral."""
    b = 8 * math.log(2) / phi**2
    return 2 * math.pi * g0**2 * sigma0 * 0.5 / math.sqrt(b) * dawsn(1 / math.sqrt(b))


@pytest.mark.parametrize("beam_deg", [5.1, 20.0, 40.0])
def test_footprint_integral_matches_gaussian_closed_form(beam_deg):
    phi = math.radians(beam_deg)
    beam = GaussianBeam(25.0, phi)
    j = footprint_integral(beam, beam, ConstantSigma0(-10.0))
    assert _db(j) == pytest.approx(_db(_gaussian_closed_form(10**2.5, phi, 0.1)), abs=0.01)
    # and the small-angle form pi G0^2 sigma0 Phi^2 / (8 ln 2) within 0.3 dB (0.25 dB off at 40 deg)
    p_num = received_power_footprint_w(0.2, beam, beam, 0.0124, 0.1, 1000.0, 0.0, 1.0)
    p_small = received_power_gaussian_beam_w(0.2, 10**2.5, 0.0124, 0.1, 1000.0, phi, 1.0)
    assert _db(p_num / p_small) == pytest.approx(0.0, abs=0.3)


def test_footprint_integral_vs_eq10_is_about_1db():
    beam = GaussianBeam(32.0, PHI)
    p_num = received_power_footprint_w(0.2, beam, beam, 0.0124, 0.01, 10e3, 0.0, 1.0)
    p_eq10 = received_power_eq10_w(0.2, 10**3.2, 10**3.2, 0.0124, 0.01, 10e3, PHI, 1.0)
    diff = _db(p_num / p_eq10)
    # 20 log10(1.33 / sqrt(2 ln 2)) = 1.06 dB minus tan(Phi/2) vs Phi/2: 1.05 dB
    assert diff == pytest.approx(20 * math.log10(1.33 / math.sqrt(2 * math.log(2))), abs=0.02)
    assert 0.8 < diff < 1.3


def test_isotropic_and_cos_pattern_integrals():
    # isotropic antennas over a constant sigma0: J = 2 pi sigma0 int sin cos = pi sigma0
    iso = IsotropicElement()
    assert footprint_integral(iso, iso, 0.5) == pytest.approx(math.pi * 0.5, rel=1e-9, abs=0)
    # cos^n x cos^n, constant sigma0: J = 2 pi G0^2 sigma0 / (2n + 2)
    pat = CosinePowerPattern(3.0)
    assert footprint_integral(pat, pat, 1.0) == pytest.approx(2 * math.pi * 64.0 / 8.0, rel=1e-9, abs=0)


def test_slant_footprint_and_nadir_consistency():
    beam = GaussianBeam(32.0, PHI)
    m = mars_estimate()
    j0 = footprint_integral(beam, beam, m, 0.0)
    jm = footprint_integral(beam, beam, m, -math.radians(30))
    j30 = footprint_integral(beam, beam, m, math.radians(30))
    assert j30 == pytest.approx(jm, rel=1e-12, abs=0)
    # narrow beam, slowly varying sigma0: J(theta) ~ J_const sigma0(theta) cos(theta) (area grows as sec^3,
    # R^-4 falls as cos^4)
    jc = footprint_integral(beam, beam, 1.0, 0.0)
    for deg in (30.0, 60.0):
        t = math.radians(deg)
        expect = jc * float(m.sigma0(t)) * math.cos(t)
        assert _db(footprint_integral(beam, beam, m, t)) == pytest.approx(_db(expect), abs=0.05)
    assert _db(j0) == pytest.approx(_db(jc * 10**-0.5), abs=0.05)  # sigma0 falls past 3 deg: -0.02 dB
    with pytest.raises(ConfigError, match=r"^tilt_rad"):
        footprint_integral(beam, beam, m, math.pi / 2)


def test_point_target_and_attenuation():
    p = received_power_point_w(1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    assert p == pytest.approx(1 / (4 * math.pi) ** 3)
    assert received_power_point_w(1.0, 10.0, 10.0, 0.07, 2.0, 100.0, 3.0) == pytest.approx(
        100 * 0.0049 * 2 / ((4 * math.pi) ** 3 * 1e8 * 10**0.3), rel=1e-12, abs=0)  # 2.5e-12 W
    np.testing.assert_allclose(relative_attenuation_db([1, 10, 100]), [0, 40, 80])
    np.testing.assert_allclose(relative_attenuation_db([1, 10], target="extended"), [0, 20])
    assert round_trip_delay_s(150.0) == pytest.approx(1.000692e-6, rel=1e-6, abs=0)
    assert illuminated_area_eq10_m2(1.0, math.radians(90.0)) == pytest.approx(math.pi / 1.33**2)


def test_eq8_and_design_numbers():
    assert fft_bin_range_eq8_m(66.7, 72.6e6, 400e3, 1024) == pytest.approx(6.05, abs=0.01)
    p = presets.get("mars_table2")
    d = design_numbers(p.fmcw, p.budget)
    assert d["fft_bin_range_m"] == pytest.approx(6.05, abs=0.01)
    assert d["system_temperature_k"] == pytest.approx(1074.5, abs=0.1)
    assert d["noise_power_eq9_dbm"] == pytest.approx(10 * math.log10(2.3085e-15) + 30, abs=0.01)


def test_default_altitudes():
    np.testing.assert_allclose(default_altitudes_m(10_000.0), [200, 500, 1000, 2000, 5000, 10_000])
    a = default_altitudes_m(3095.5)
    assert a[0] == 200 and a[-1] == 3095.5
    assert default_altitudes_m(72.7)[0] == 1.0


def test_link_budget_validation():
    with pytest.raises(ConfigError, match=r"^beamwidth_rad"):
        LinkBudget(20, 10, 10, 0.0)
    with pytest.raises(ConfigError, match=r"^feeder_loss_db"):
        LinkBudget(20, 10, 10, 0.5, feeder_loss_db=-1)
    with pytest.raises(ConfigError, match=r"^form"):
        snr_footprint_db(LinkBudget(20, 10, 10, 0.5), 0.07, 1e6, 100.0, 0.1, form="kTB")


def test_peaked_sigma0_under_a_wide_pattern_matches_quad():
    from scipy.integrate import quad

    from radar.backscatter import Hagfors

    h = Hagfors(0.07, 1000.0)  # rms slope 1.8 deg: a sharp near-nadir peak
    iso = IsotropicElement()
    ref = 2 * math.pi * quad(lambda t: float(h.sigma0(t)) * math.sin(t) * math.cos(t), 0, math.pi / 2,
                             points=[0.01, 0.03, 0.1], limit=200)[0]
    assert footprint_integral(iso, iso, h) == pytest.approx(ref, rel=1e-4, abs=0)
    # a cos^n pattern slanted by 20 deg: symmetric in the sign of the slant, below the nadir value
    pat = CosinePowerPattern.from_beamwidth(math.radians(40.0))
    j0 = footprint_integral(pat, pat, h, 0.0)
    jp, jn = footprint_integral(pat, pat, h, 0.35), footprint_integral(pat, pat, h, -0.35)
    assert jp == pytest.approx(jn, rel=1e-12, abs=0) and jp < j0
