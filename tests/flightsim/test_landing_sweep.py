"""The landing Monte Carlo (scenarios/sweeps/landing_monte_carlo.toml): every altitude source crossed with the
random wind and start, checked against the scenario's schema before anything runs; the slow test flies a
short version through the real sweep engine on 2 workers and plots touchdown speed by altitude source."""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq
import pytest

from flightsim.cli import main
from flightsim.sweep import expand_runs, load_sweep, run_sweep

SWEEP = Path(__file__).resolve().parents[2] / "scenarios" / "sweeps" / "landing_monte_carlo.toml"
SOURCES = {"truth", "single", "single_track", "array_track", "baro"}


def test_the_landing_monte_carlo_flies_every_source_at_every_random_point():
    runs = expand_runs(load_sweep(SWEEP))  # load_sweep validates every run's scenario
    assert len(runs) == 20
    assert {r.overrides["aircraft.plan.0.altitude_source"] for r in runs} == SOURCES
    winds = {round(r.overrides["wind.steady_enu_m_s.0"], 9) for r in runs}
    assert len(winds) == 4 and all(-3.0 <= w <= 3.0 for w in winds)  # 4 random points, each on every source
    assert len({r.seed for r in runs}) == 20


@pytest.mark.slow
def test_the_landing_monte_carlo_runs_on_two_workers_and_plots_touchdown_speed_by_source(tmp_path, capsys):
    out = tmp_path / "landing"
    report = run_sweep(SWEEP, out, workers=2, progress=False, overrides=["sweep.samples=1"])
    assert report.errors == 0 and report.n_runs == 5
    table = pq.read_table(out / "results.parquet")
    assert set(table.column("aircraft.plan.0.altitude_source").to_pylist()) == SOURCES
    vz = dict(zip(table.column("aircraft.plan.0.altitude_source").to_pylist(),
                  table.column("landing.vertical_speed_mps").to_pylist(), strict=True))
    assert abs(vz["truth"]) < 1.0 and abs(vz["array_track"]) < 1.0
    png = tmp_path / "vz.png"
    assert main(["sweep-plot", str(out), "--x", "aircraft.plan.0.altitude_source", "--y",
                 "landing.vertical_speed_mps", "--out", str(png)]) == 0
    assert png.stat().st_size > 10_000
    assert "array_track" in capsys.readouterr().out
