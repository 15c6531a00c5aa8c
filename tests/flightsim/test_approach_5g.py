"""scenarios/earth_approach_5g.toml flown three ways (at 4 Hz instead of 10 to keep it short): as shipped, the
3 x 3 array with the LCMV beam; with the conventional beam; without the 5G station. The array with nulling keeps
its altitude RMSE within 20 % of the interference-free run's, and the single antenna's no-detection rate (its
invalid fraction) rises with the station in view. Measured so (41 frames each): the array's RMSE 0.389 m with the
LCMV beam, 0.391 m without the station, the conventional beam 7 % of its frames invalid; the single antenna 29 %
invalid with the station, none without."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flightsim import Simulation, load_scenario
from flightsim.config import toml_literal
from flightsim.shipped import scenario
from flightsim.sweep.plan import expand_runs
from flightsim.sweep.spec import load_sweep

SHORT = ["radar.frame_rate_hz=4.0", "output.rerun=false"]


def _fly(tmp_path, name, sets):
    sim = Simulation(load_scenario(scenario("earth_approach_5g.toml"), SHORT + sets))
    table, summary = sim.run(tmp_path / name)

    def col(n):
        return np.asarray(table.column(n).to_numpy(zero_copy_only=False), float)

    arr, single = col("agl_array_m"), col("agl_single_m")
    ok = np.isfinite(arr)
    rmse = float(np.sqrt(np.mean((arr[ok] - col("agl_true_m")[ok]) ** 2)))
    i_over_n = col("i_over_n_db") if "i_over_n_db" in table.column_names else np.full(arr.shape, np.nan)
    # summary.json's invalid_fraction (the sweep's metric) is the telemetry's share of frames without a value
    assert summary["invalid_fraction"]["agl_single_m"] == pytest.approx(np.mean(~np.isfinite(single)), rel=0, abs=1e-12)
    assert summary["rmse"]["agl_array_m"]["rmse"] == pytest.approx(rmse, rel=1e-9, abs=0)
    return {"rmse_array": rmse, "invalid_array": float(np.mean(~ok)),
            "invalid_single": float(np.mean(~np.isfinite(single))), "i_over_n": i_over_n, "frames": arr.size}


def test_nulling_keeps_the_array_within_20_percent_and_the_single_antenna_loses_frames(tmp_path):
    nulled = _fly(tmp_path, "lcmv", [])
    conventional = _fly(tmp_path, "conventional", ["processing.array_beamformer=conventional"])
    clean = _fly(tmp_path, "clean", ["interference.sources=[]"])
    print({k: {q: v for q, v in r.items() if q != "i_over_n"} for k, r in
           (("lcmv", nulled), ("conventional", conventional), ("clean", clean))})
    assert nulled["frames"] == clean["frames"] == 41
    # the station is in view: 17-38 dB of interference over the thermal noise at element 0 (measured)
    assert np.nanmin(nulled["i_over_n"]) > 15.0 and np.nanmax(nulled["i_over_n"]) > 35.0
    assert np.all(np.isnan(clean["i_over_n"]))
    # the array with nulling: every frame valid and its RMSE within 20 % of the interference-free run's
    assert nulled["invalid_array"] == 0.0 and clean["invalid_array"] == 0.0
    assert nulled["rmse_array"] <= 1.2 * clean["rmse_array"]
    assert clean["rmse_array"] == pytest.approx(0.40, abs=0.1)
    # without nulling the array loses frames where the interference is strongest
    assert conventional["invalid_array"] > 0.0
    # the single antenna: no frame lost without the source, a tenth or more with it
    assert clean["invalid_single"] == 0.0
    assert nulled["invalid_single"] >= 0.1


def test_the_tolerance_sweep_loads_and_resolves_its_grid():
    # load_sweep loads the scenario with each grid value, so a level or beam the scenario refuses fails here
    sweep = load_sweep(Path(scenario("earth_approach_5g.toml")).parent / "sweeps" / "interference_tolerance.toml")
    assert sweep.task == "scenario" and Path(sweep.base).name == "earth_approach_5g.toml"
    runs = expand_runs(sweep)
    assert len(runs) == 16
    levels = sorted({r.overrides["interference.sources.0.eirp_dbm_per_channel"] for r in runs})
    assert levels[0] == 60.0 and levels[-1] == 90.0 and 85.0 in levels  # the FCC's rural limit inside the range
    assert {r.overrides["processing.array_beamformer"] for r in runs} == {"lcmv", "conventional"}
    assert {r.overrides["simulation.seed"] for r in runs} == {21}  # common random numbers across the levels
    one = load_scenario(sweep.base, [f"{k}={toml_literal(v)}" for k, v in runs[-1].overrides.items()])
    assert one.config.processing.array_beamformer == "conventional"
    assert one.config.interference.sources[0].eirp_dbm_per_channel == 90.0
