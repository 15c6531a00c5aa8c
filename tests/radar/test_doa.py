"""DOA estimators against the Cramer-Rao bound, coherent multipath, model order and 2-D arrays."""

import numpy as np
import pytest

import radar.doa as doa
from radar.array import ULA, URA, direction_from_azel
from radar.doa.simulate import complex_normal, ula_snapshots
from radar.errors import ConfigError

M, N, SNR_DB = 8, 1024, 10.0


def _one_source(seed: int, trials: int):
    """``trials`` trials of one source, angles uniform in +/-60 deg (off any grid), element SNR 10 dB: the
    array, the angles, the snapshots and the stochastic CRB of each."""
    rng = np.random.default_rng(seed)
    ula = ULA(M)
    theta = rng.uniform(-np.pi / 3, np.pi / 3, (trials, 1))
    x = ula_snapshots(ula, theta, N, SNR_DB, rng)
    crb = doa.crb_stochastic(ula, theta, 10 ** (SNR_DB / 10), 1.0, N)[..., 0, 0]
    return ula, theta, x, crb


@pytest.fixture(scope="module")
def one_source_trials():
    return _one_source(20261214, 500)


def _ratio(est, theta, crb):
    return float(np.sqrt(np.mean((est - theta)[:, 0] ** 2 / crb)))


def test_music_attains_the_stochastic_crb_and_beats_grid_music(one_source_trials):
    ula, theta, x, crb = one_source_trials
    r_music = _ratio(doa.music(x, ula, 1), theta, crb)
    r_root = _ratio(doa.root_music(x, ula, 1), theta, crb)
    r_grid = _ratio(doa.grid_music(x, ula, 1, grid_step_rad=np.radians(0.1)), theta, crb)
    assert r_music <= 1.2 and r_root <= 1.2
    assert r_music >= 0.85  # not below the bound by more than the Monte Carlo scatter (500 trials)
    # a 0.1 deg grid adds (0.1 deg)^2 / 12 of quantization variance: about 1.5 x the bound here
    assert 1.35 <= r_grid <= 1.75
    assert r_grid > r_music + 0.3


def test_esprit_within_1_5_of_the_crb(one_source_trials):
    ula, theta, x, crb = one_source_trials
    r = _ratio(doa.esprit(x, ula, 1), theta, crb)
    assert 1.0 <= r <= 1.5  # TLS-ESPRIT uses only the two end subarrays' shift: not efficient for one source


def test_crb_one_source_closed_form_and_det_below_sto():
    ula = ULA(M)
    theta = np.radians(np.array([[-50.0], [0.0], [33.0]]))
    s = 10.0
    sto = doa.crb_stochastic(ula, theta, s, 1.0, N)[..., 0, 0]
    closed = (1 + 1 / (M * s)) / (2 * N * s * np.pi**2 * np.cos(theta[:, 0]) ** 2 * M * (M**2 - 1) / 12)
    assert np.allclose(sto, closed, rtol=1e-10)
    det = doa.crb_deterministic(ula, theta, s, 1.0, N)[..., 0, 0]
    assert np.allclose(sto / det, 1 + 1 / (M * s))
    two = doa.crb_stochastic(ula, np.radians([-10.0, 10.0]), [10.0, 10.0], 1.0, N)
    assert two.shape == (2, 2) and np.all(np.diag(two) > closed[1])


def _coherent_pair(rng, trials=100):
    ula = ULA(M)
    bw = ula.beamwidth_rad(-3.0)
    theta = np.array([-bw / 2, bw / 2])
    x = ula_snapshots(ula, np.tile(theta, (trials, 1)), N, 20.0, rng, coherent=True,
                      relative_phase_rad=[0.0, 1.0])
    return ula, theta, bw, x


def test_two_coherent_sources_one_beamwidth_apart_need_smoothing():
    ula, theta, bw, x = _coherent_pair(np.random.default_rng(5))
    plain = np.abs(doa.music(x, ula, 2) - theta).max(-1)
    assert np.mean(plain < bw / 4) < 0.1  # plain MUSIC fails on coherent sources
    for est in (doa.music(x, ula, 2, smoothing=6), doa.music(x, ula, 2, smoothing=5, fb=True),
                doa.esprit(x, ula, 2, smoothing=6)):
        err = np.abs(est - theta).max(-1)
        assert np.mean(err < bw / 20) >= 0.98


def test_mdl_counts_three_sources_aic_over_counts():
    rng = np.random.default_rng(7)
    ula = ULA(M)
    theta = np.tile(np.radians([-30.0, 0.0, 25.0]), (1000, 1))
    x = ula_snapshots(ula, theta, 256, 10.0, rng)
    k_mdl = doa.mdl(x)
    k_aic = doa.aic(x)
    assert np.mean(k_mdl == 3) >= 0.95
    rate_aic = np.mean(k_aic == 3)
    assert 0.85 <= rate_aic <= 0.96  # about 91 % expected (AIC is not consistent)
    assert np.all(k_aic >= 3)  # its errors are over-counts
    assert isinstance(doa.mdl(x[0]), int)


def test_model_order_of_noise_only_is_zero():
    x = complex_normal(np.random.default_rng(3), (200, M, 256))
    assert np.mean(doa.mdl(x) == 0) >= 0.95


def test_beamformers_find_one_source():
    rng = np.random.default_rng(11)
    ula = ULA(M)
    theta = rng.uniform(-1.0, 1.0, (50, 1))
    x = ula_snapshots(ula, theta, 256, 10.0, rng)
    for fn in (doa.bartlett, doa.mvdr):
        assert np.max(np.abs(fn(x, ula, 1) - theta)) < np.radians(0.3)
    d = ula.direction_from_theta(np.radians([0.0, 30.0]))
    p = doa.bartlett_spectrum(ula_snapshots(ula, np.radians([30.0]), 4096, 10.0, rng), ula, d)
    # a matched beam gathers M times the source power plus the unit noise
    assert p[1] == pytest.approx(M * 10 + 1, rel=0.1, abs=0)


def _ura_snapshots(rng, ura, dirs, n, snr_db):
    a = ura.steering(dirs).T  # (M, K)
    s = complex_normal(rng, (dirs.shape[0], n), 10 ** (snr_db / 10))
    return a @ s + complex_normal(rng, (ura.n_elements, n))


@pytest.mark.parametrize("estimator", ["music", "esprit"])
def test_2d_doa_on_a_ura(estimator):
    rng = np.random.default_rng(13)
    ura = URA(3, 3)
    az = np.radians([20.0, -110.0])
    el = np.radians([70.0, 55.0])
    dirs = direction_from_azel(az, el)
    x = _ura_snapshots(rng, ura, dirs, 1024, 15.0)
    est = getattr(doa, estimator)(x, ura, 2)
    d_est = direction_from_azel(est[:, 0], est[:, 1])
    # match estimates to sources by the nearest direction
    cosines = d_est @ dirs.T
    err = np.degrees(np.arccos(np.clip(cosines.max(axis=0), -1, 1)))
    assert np.all(err < 0.5)


@pytest.mark.parametrize("n_sources", [1, 2])
def test_music_2d_batch_entries_refine_as_if_alone(n_sources):
    # each batch entry keeps its own Newton step size: the batch gives each entry's lone result, and the
    # one-source grid (from the signal subspace) finds the source to well under the 0.1 deg a frame needs
    rng = np.random.default_rng(21)
    ura = URA(3, 3)
    dirs = direction_from_azel(np.radians([40.0, -100.0, 160.0]), np.radians([75.0, 60.0, 82.0]))
    xs = np.stack([_ura_snapshots(rng, ura, dirs[i:i + n_sources], 256, 25.0) for i in range(3)])
    batch = doa.music_2d(xs, ura, n_sources, return_directions=True)
    for i in range(3):
        alone = doa.music_2d(xs[i], ura, n_sources, return_directions=True)
        np.testing.assert_allclose(batch[i], alone, rtol=0, atol=1e-12)
    if n_sources == 1:
        err = np.degrees(np.arccos(np.clip(np.sum(batch[:, 0] * dirs, axis=1), -1, 1)))
        assert np.all(err < 0.1)


def test_bad_inputs_raise_config_error():
    ula = ULA(4)
    x = np.ones((4, 10), complex)
    with pytest.raises(ConfigError, match=r"^n_sources"):
        doa.music(x, ula, 4)
    with pytest.raises(ConfigError, match=r"^array"):
        doa.music(np.ones((5, 10), complex), ula, 1)
    with pytest.raises(ConfigError, match=r"^snapshots"):
        doa.esprit(np.ones(4), ula, 1)


def test_batched_and_single_estimates_agree():
    rng = np.random.default_rng(17)
    ula = ULA(M)
    x = ula_snapshots(ula, rng.uniform(-1, 1, (4, 2)), 256, 15.0, rng)
    batched = doa.music(x, ula, 2)
    assert np.allclose(batched[2], doa.music(x[2], ula, 2))
    assert doa.esprit(x, ula, 2).shape == (4, 2)


def test_benchmark_reports_seconds_per_estimate():
    from flightsim.bench.doa import benchmark_music

    out = benchmark_music(repeats=3)
    assert set(out) >= {"music_s", "esprit_s", "root_music_s"}
    assert 0 < out["esprit_s"] < 0.05 and 0 < out["music_s"] < 0.05


@pytest.mark.slow
def test_crb_ratios_with_2000_trials():
    ula, theta, x, crb = _one_source(99, 2000)
    assert 0.9 <= _ratio(doa.music(x, ula, 1), theta, crb) <= 1.1
    assert _ratio(doa.esprit(x, ula, 1), theta, crb) <= 1.4
    assert 1.4 <= _ratio(doa.grid_music(x, ula, 1), theta, crb) <= 1.7


def test_2d_music_on_a_cross_array_and_coherent_pair_on_a_smoothed_ura():
    from radar.array import cross_array

    rng = np.random.default_rng(23)
    cross = cross_array(2)
    d = direction_from_azel(np.radians([35.0]), np.radians([60.0]))
    x = _ura_snapshots(rng, cross, d, 512, 10.0)
    est = doa.music(x, cross, 1)
    assert np.degrees(np.arccos(direction_from_azel(*est[0]) @ d[0])) < 0.5
    # two coherent returns (one transmitter) on a 4 x 4 URA: 3 x 3 subarray smoothing + forward-backward
    ura = URA(4, 4)
    dirs = direction_from_azel(np.radians([0.0, 90.0]), np.radians([70.0, 65.0]))
    s = complex_normal(rng, (1, 1024), 100.0)
    x = ura.steering(dirs).T @ (np.array([[1.0], [np.exp(0.7j)]]) * s) + complex_normal(rng, (16, 1024))
    def worst(est):
        de = direction_from_azel(est[:, 0], est[:, 1])
        return np.degrees(np.arccos(np.clip((de @ dirs.T).max(axis=0), -1, 1))).max()
    assert worst(doa.music(x, ura, 2, smoothing=(3, 3), fb=True)) < 0.5
    assert worst(doa.esprit(x, ura, 2, smoothing=(3, 3), fb=True)) < 0.5
    assert worst(doa.music(x, ura, 2)) > 2.0  # unsmoothed: the coherent pair is not resolved


def test_2d_music_and_esprit_attain_the_azel_crb_on_a_ura():
    rng = np.random.default_rng(4)
    ura = URA(3, 3)
    trials, n, snr = 200, 256, 10.0
    az = rng.uniform(-np.pi, np.pi, (trials, 1))
    el = rng.uniform(np.radians(50), np.radians(80), (trials, 1))
    a = np.swapaxes(ura.steering(direction_from_azel(az, el)), -1, -2)
    x = a @ complex_normal(rng, (trials, 1, n), snr) + complex_normal(rng, (trials, 9, n))
    crb = doa.crb_stochastic_azel(ura, az, el, snr, 1.0, n)
    det = doa.crb_deterministic_azel(ura, az, el, snr, 1.0, n)
    assert np.all(det[:, 0, 0] < crb[:, 0, 0]) and np.all(det[:, 1, 1] < crb[:, 1, 1])
    for est in (doa.music(x, ura, 1), doa.esprit(x, ura, 1)):
        d_az = np.angle(np.exp(1j * (est[:, 0, 0] - az[:, 0])))
        d_el = est[:, 0, 1] - el[:, 0]
        for e2, bound in ((d_az**2, crb[:, 0, 0]), (d_el**2, crb[:, 1, 1])):
            assert 0.8 <= np.sqrt(np.mean(e2 / bound)) <= 1.25
