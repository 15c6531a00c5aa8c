"""Interference mitigation in the frame pipeline: ``processing.burst_excision`` where the IF becomes the range
cube and ``processing.array_beamformer`` in the array altimeter, on a saved hover's IF (``flightsim reprocess``)
with another radar's interference added to it; every option off by default."""

from __future__ import annotations

import numpy as np
import pytest

from flightsim.errors import UserError
from flightsim.record.raw_if import RawRun
from flightsim.record.reprocess import reprocess
from flightsim.runner import Simulation
from flightsim.scenario import scenario_from_dict
from flightsim.scenario.schema import ProcessingConfig
from tests.flightsim.test_runner import hover_data


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    out = tmp_path_factory.mktemp("saved")
    sim = Simulation(scenario_from_dict(hover_data()))
    table, _ = sim.run(out, save_if=True)
    return out, table, sim.setup


def column(table, name):
    return np.asarray(table.column(name).to_numpy(zero_copy_only=False), float)


def interfered(monkeypatch, make):
    """Reprocessing reads each frame's IF with ``make(k, x)`` added: the interference of frame k."""
    read = RawRun.if_samples

    def with_interference(self, k):
        x = read(self, k)
        return x + make(k, x)

    monkeypatch.setattr(RawRun, "if_samples", with_interference)


def test_the_options_are_off_by_default_and_bad_values_are_one_line_errors():
    p = ProcessingConfig()
    assert (p.array_beamformer, p.burst_excision) == ("conventional", "off")
    assert p.array_diagonal_loading_db == 10.0 and p.burst_threshold_db == 12.0
    data = hover_data()
    data["processing"]["burst_excision"] = "clip"
    with pytest.raises(UserError, match="processing.burst_excision") as err:
        scenario_from_dict(data)
    assert "\n" not in str(err.value)
    data = hover_data()
    data["processing"]["array_beamformer"] = "capon"
    with pytest.raises(UserError, match="processing.array_beamformer"):
        scenario_from_dict(data)


def test_excision_on_a_clean_if_changes_nothing(saved, tmp_path):
    # the hover's IF holds no burst: at 12 dB no sample of it is marked, and the telemetry is the run's
    run, table, _ = saved
    again = reprocess(run, tmp_path / "re", ["processing.burst_excision=interpolate"])
    for name in ("agl_array_m", "agl_single_m", "vz_array_mps"):
        assert again.column(name).equals(table.column(name)), name


def crossing_bursts(k: int, x: np.ndarray) -> np.ndarray:
    """Two chirp-crossing bursts a ramp on every element (real samples: sqrt(2) Re of the complex beat), each
    12-40 samples of a raised-cosine envelope, peak power 50 dB above the IF's mean power; seeded by frame."""
    rng = np.random.default_rng(100 + k)
    m, r, n = x.shape
    i = np.arange(n)
    power = np.mean(x**2) * 1e5
    out = np.zeros(x.shape)
    for _ in range(2):
        centre = rng.uniform(0.1, 0.9, (1, r, 1)) * n
        half = rng.uniform(6, 20, (1, r, 1))
        u = (i - centre) / half
        env = np.where(np.abs(u) < 1, np.cos(np.pi * u / 2) ** 2, 0.0)
        phase = 0.5 * np.pi * (i - centre) ** 2 / half**2 + 2 * np.pi * rng.random((m, r, 1))
        out += np.sqrt(2 * power) * env * np.cos(phase)
    return out


def test_burst_excision_restores_the_altitude(saved, tmp_path, monkeypatch):
    run, table, _ = saved
    interfered(monkeypatch, crossing_bursts)
    off = reprocess(run, tmp_path / "off")
    fixed = reprocess(run, tmp_path / "interp", ["processing.burst_excision=interpolate"])
    truth = column(table, "agl_true_m")
    clean_err = column(table, "agl_array_m") - truth
    off_err = np.nan_to_num(column(off, "agl_array_m") - truth, nan=20.0)
    fixed_err = column(fixed, "agl_array_m") - truth
    rms = {name: float(np.sqrt(np.mean(e**2))) for name, e in (("clean", clean_err), ("off", off_err),
                                                                 ("interpolate", fixed_err))}
    print(rms)  # measured: clean 0.2331 m, off 18.3 m (frames invalid), interpolate 0.2332 m
    assert np.isfinite(fixed_err).all()
    assert rms["interpolate"] <= 1.2 * rms["clean"]
    assert rms["off"] >= 3.0 * rms["clean"]


def plane_wave_interferer(setup):
    """A plane wave 72 deg off nadir on the receive array (element 0, the single antenna, sees it too): another
    radar's sweep dechirped to a chirp across the IF band, 80 dB above the IF's mean power per element."""
    nadir = np.array([0.0, 0.0, 1.0])
    off = np.radians(72.0)
    d = np.array([np.sin(off) * np.cos(0.4), np.sin(off) * np.sin(0.4), np.cos(off)])
    a = np.concatenate([[1.0], setup.array.steering(d, include_pattern=False)])
    assert abs(float(d @ nadir)) < 0.35

    def make(k, x):
        rng = np.random.default_rng(200 + k)
        _, r, n = x.shape
        t = np.arange(n) / n
        chirp = np.exp(1j * np.pi * 0.45 * n * t**2 + 2j * np.pi * rng.random((r, 1)))  # 0 to 0.45 f_s
        power = np.mean(x**2) * 1e8
        return np.sqrt(2 * power) * np.real(a[:, None, None] * chirp[None])

    return make


@pytest.mark.parametrize("method", ["mvdr", "lcmv"])
def test_nulling_restores_the_array_altitude(saved, tmp_path, monkeypatch, method):
    run, table, setup = saved
    interfered(monkeypatch, plane_wave_interferer(setup))
    conv = reprocess(run, tmp_path / "conv")
    nulled = reprocess(run, tmp_path / method, [f"processing.array_beamformer={method}"])
    clean = column(table, "agl_array_m")
    got_conv, got = column(conv, "agl_array_m"), column(nulled, "agl_array_m")
    print(method, "clean", np.round(clean, 3), "conventional", np.round(got_conv, 3), "nulled", np.round(got, 3))
    assert np.all(np.abs(got - clean) < 0.2)
    assert not np.all(np.abs(got_conv - clean) < 1.0)
