"""Each estimate is scored against the truth it claims to measure, on a scene where the truths differ.

Over level ground the vertical agl_true_m and the nearest surface in the beam nearest_in_beam_m agree, so a
summary that scored agl_single_m against the wrong truth would pass. Over tilted_ground's plane at 30 deg the
nearest surface in the beam is the foot of the perpendicular, h cos 30 deg: the two truths differ by 13 %
(5.4 m at 40 m), and the summary's RMSE shows which one an estimate was scored against. Measured on this run
(2 s, 4 frames a second, 2048 rays): agl_single_m 0.58 m against nearest_in_beam_m, 5.36 m against agl_true_m.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from flightsim import Simulation, load_scenario

TILTED = Path(__file__).resolve().parents[2] / "scenarios" / "tilted_ground.toml"
SHORT = ["radar.frame_rate_hz=4.0", "processing.n_rays=2048", "output.rerun=false", "simulation.duration_s=2.0",
         "terrain.layers.0.slope_deg=30.0"]


@pytest.fixture(scope="module")
def slope_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("slope") / "run"
    table, _ = Simulation(load_scenario(TILTED, SHORT)).run(out)
    return table, json.loads((out / "summary.json").read_text())


def _rmse(table, est, truth):
    e, t = table.column(est).to_numpy(), table.column(truth).to_numpy()
    ok = np.isfinite(e) & np.isfinite(t)
    return float(np.sqrt(np.mean((e[ok] - t[ok]) ** 2)))


def test_the_scene_makes_the_truths_differ(slope_run):
    table, summary = slope_run
    h, near = table.column("agl_true_m").to_numpy(), table.column("nearest_in_beam_m").to_numpy()
    assert np.all(np.isfinite(h)) and np.all(np.isfinite(near))
    # the foot of the perpendicular is 30 deg off nadir, outside the beam's cone of half-angle a (21 deg): the
    # nearest point in the beam is on the cone's edge, at h cos 30 / cos(30 - a)
    a = summary["nearest_in_beam_half_angle_deg"]
    assert 15.0 < a < 30.0
    expected = np.cos(np.radians(30.0)) / np.cos(np.radians(30.0 - a))
    np.testing.assert_allclose(near / h, expected, rtol=0, atol=0.003)
    assert np.all(h - near > 4.0)


def test_single_antenna_is_scored_against_the_nearest_surface_in_the_beam(slope_run):
    table, summary = slope_run
    single = summary["rmse"]["agl_single_m"]
    assert single["truth"] == "nearest_in_beam_m"
    assert single["frames"] == table.num_rows == 9
    assert single["rmse"] == pytest.approx(_rmse(table, "agl_single_m", "nearest_in_beam_m"), rel=1e-12, abs=0)
    assert single["rmse"] < 1.0  # measured 0.58 m
    # what it misses of the vertical is reported beside it, under its own key, and is the 13 % of the slope
    missed = summary["rmse"]["agl_single_m_vs_agl_true_m"]
    assert missed["truth"] == "agl_true_m"
    assert missed["rmse"] == pytest.approx(_rmse(table, "agl_single_m", "agl_true_m"), rel=1e-12, abs=0)
    assert missed["rmse"] > 4.0  # measured 5.36 m
    assert missed["rmse"] > 5 * single["rmse"]


@pytest.mark.parametrize("est", ["agl_slant_corrected_m", "agl_array_m", "agl_single_track_m", "agl_array_track_m"])
def test_vertical_estimates_are_scored_against_agl_true(slope_run, est):
    table, summary = slope_run
    row = summary["rmse"][est]
    assert row["truth"] == "agl_true_m"
    assert row["rmse"] == pytest.approx(_rmse(table, est, "agl_true_m"), rel=1e-12, abs=0)
    assert row["rmse"] != pytest.approx(_rmse(table, est, "nearest_in_beam_m"), rel=0.05, abs=0)
