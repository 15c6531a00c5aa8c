"""The shipped scenarios pass ``flightsim run --check`` (shortened where needed: fewer frames, fewer
rays) and their naive baselines fail the same bounds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from flightsim.cli import main

ROOT = Path(__file__).resolve().parents[2]

#: scenario -> overrides that keep the test short (the physics claim is the same, with fewer frames)
SHORT = {
    "earth_landing_urban.toml": ["radar.frame_rate_hz=2.0", "processing.n_rays=2048", "output.max_rays=20"],
    "tilted_ground.toml": ["radar.frame_rate_hz=4.0", "processing.n_rays=2048", "output.rerun=false"],
    "fig12_geometry.toml": ["simulation.duration_s=2.0", "processing.n_rays=4096"],
    "mars_cruise.toml": ["simulation.duration_s=40.0", "output.rerun=false"],
    "mars_descent.toml": ["aircraft.initial.position_enu_m=[-20000.0,0.0,2500.0]", "simulation.duration_s=40.0",
                          "output.rerun=false"],
    "mars_gust_doppler.toml": ["simulation.duration_s=30.0", "output.rerun=false"],
    "earth_approach_hills.toml": ["simulation.duration_s=16.0", "radar.frame_rate_hz=4.0", "processing.n_rays=2048",
                                  "output.rerun=false"],
}


def test_every_shipped_scenario_has_a_short_run():
    assert {p.name for p in (ROOT / "scenarios").glob("*.toml")} == set(SHORT)


@pytest.mark.parametrize("name", sorted(SHORT))
def test_shipped_scenario_passes_check_and_baseline_fails(name, tmp_path, capsys):
    args = ["run", str(ROOT / "scenarios" / name), "--out", str(tmp_path), "--check", "--quiet"]
    for o in SHORT[name]:
        args += ["--set", o]
    rc = main(args)
    summary = json.loads((tmp_path / "summary.json").read_text())
    expect = summary["expect"]
    failed = [b for b in expect["bounds"] + expect["events"] if not b["pass"]]
    assert rc == 0 and expect["pass"], f"{name}: {failed or expect['baseline']}"
    assert expect["baseline"]["fails"], f"{name}: the naive baseline passes the bounds"
    assert summary["frames"] > 10


def test_urban_landing_without_buildings_both_altimeters_follow_the_ground(tmp_path):
    """The control of the urban landing: with the buildings removed the single antenna and the array both
    follow the height above the street within 0.5 m RMS (full run: 0.44 and 0.44 m)."""
    args = ["run", str(ROOT / "scenarios" / "earth_landing_urban.toml"), "--out", str(tmp_path), "--quiet",
            "--set", "terrain.include_buildings=false"]
    for o in SHORT["earth_landing_urban.toml"] + ["output.rerun=false"]:
        args += ["--set", o]
    assert main(args) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["end_reason"] == "touchdown"
    assert summary["rmse"]["agl_single_m_vs_agl_true_m"]["rmse"] < 0.5
    assert summary["rmse"]["agl_array_m"]["rmse"] < 0.5
