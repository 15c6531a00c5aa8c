import numpy as np
import pytest

from flightsim.figures import registry, run_figure, save_figure

NAMES = ["landing_fig10", "mars_fig5", "mars_fig6", "mars_fig11", "mars_fig12", "mars_fig13"]


@pytest.fixture(scope="module")
def results():
    specs = registry()
    return {n: (specs[n], run_figure(specs[n])) for n in NAMES}


def test_all_registered_and_no_failing_claim(results, tmp_path):
    for name, (spec, res) in results.items():
        assert res.claims, name
        assert all(c.passed is not False for c in res.claims), [c for c in res.claims if c.passed is False]
        png, csv = save_figure(res, spec, tmp_path)
        assert png.stat().st_size > 10_000 and csv.read_text().count("\n") > 5


def test_fig5_crossings(results):
    cols = results["mars_fig5"][1].columns
    i = np.argmin(abs(cols["modulation_hz"] - 68.75))
    assert cols["max_beat_3km_hz"][i] == pytest.approx(200e3, rel=0.01, abs=0)
    i = np.argmin(abs(cols["modulation_hz"] - 20.0))
    assert cols["max_beat_10km_hz"][i] == pytest.approx(193.7e3, rel=1e-3, abs=0)


def test_fig6_resolution(results):
    cols = results["mars_fig6"][1].columns
    n = list(cols["fft_points"])
    assert cols["resolution_66_7hz_m"][n.index(1024)] == pytest.approx(6.05, abs=0.01)
    assert cols["resolution_66_7hz_m"][n.index(512)] > 10.0


def test_fig12_numbers(results):
    cols = results["mars_fig12"][1].columns
    assert cols["altitude_m"][-1] == 10_000.0
    assert cols["snr_eq9_sigma0_m20db_db"][-1] == pytest.approx(6.7, abs=0.05)
    # T_sys (1.09 dB) over the real IF's two sidebands, f_s = 400 kHz (3.01 dB): 4.1 dB below eq. (9) as printed
    assert cols["snr_tsys_sigma0_m20db_db"][-1] == pytest.approx(2.64, abs=0.02)
    assert cols["snr_footprint_tsys_sigma0_m20db_db"][-1] - cols["snr_tsys_sigma0_m20db_db"][-1] == pytest.approx(
        1.05, abs=0.05)


def test_fig13_slant(results):
    cols = results["mars_fig13"][1].columns
    th = cols["slant_deg"]
    foot = cols["snr_footprint_tsys_db"]
    np.testing.assert_allclose(foot, foot[::-1], atol=1e-9)  # symmetric in theta
    # the simulation's noise reaches 6 dB only to 53 deg (3.82 dB at 60 deg); eq. (9) as printed with the
    # footprint's sec(theta) elongation holds the paper's 60 deg
    assert foot[th == 53.0][0] > 6.0 > foot[th == 54.0][0]
    assert foot[th == 60.0][0] == pytest.approx(3.82, abs=0.02)
    np.testing.assert_allclose(cols["slant_range_m"], 10_000.0 / np.cos(np.radians(th)))


def test_fig10_and_fig11(results):
    cols = results["landing_fig10"][1].columns
    np.testing.assert_allclose(cols["delay_s"], 2 * cols["altitude_m"] / 299792458.0)
    cols = results["mars_fig11"][1].columns
    assert cols["mars_estimate_db"][cols["incidence_deg"] == 75.0][0] == pytest.approx(-20.0)
