"""The array figures run, write their columns and pass their claims (few trials)."""

import numpy as np

from flightsim.figures import registry, run_figure


def test_fig16_and_fig17_pass_their_claims():
    figs = registry()
    r16 = run_figure(figs["landing_fig16"], seed=1, trials=150)
    assert all(c.passed for c in r16.claims), r16.claims
    assert np.all(r16.columns["music_ci_low_deg"] <= r16.columns["music_rmse_deg"])
    r17 = run_figure(figs["landing_fig17"], seed=1)
    assert all(c.passed for c in r17.claims), r17.claims
    assert r17.columns["n_antennas"][0] == 2 and r17.columns["n_antennas"][-1] == 32
    # 2 antennas at lambda/2: |cos(pi sin(t)/2)|^2 = 10^-0.4 -> t = asin(2 acos(10^-0.2) / pi)
    expected = 2 * np.arcsin(2 * np.arccos(10 ** -0.2) / np.pi)
    assert r17.columns["beamwidth_4db_rad"][0] == np.float64(expected) or abs(
        r17.columns["beamwidth_4db_rad"][0] - expected) < 1e-12


def test_ext_fig14_array_separates_the_returns_by_direction():
    res = run_figure(registry()["ext_landing_fig14_array"], seed=2)
    assert all(c.passed for c in res.claims), res.claims
    cols = res.columns
    i2 = int(np.argmin(np.abs(cols["range_m"] - 2.0)))
    # steering at NLOS_2 instead of NLOS_1 drops the 2 m obstacle by more than 20 dB
    assert cols["beam_nlos1_db"][i2] - cols["beam_nlos2_db"][i2] > 20.0
