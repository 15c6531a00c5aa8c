"""What users install, run from outside the repository: the ``flightsim`` command of this environment flies a
shipped scenario (short) in an empty folder, with no path into the checkout, and writes the run directory.
Every subpackage (estimators, sinks, bench) and the aircraft data must have been installed for that."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_the_installed_command_flies_a_shipped_scenario_from_an_empty_folder(tmp_path):
    exe = shutil.which("flightsim", path=str(Path(sys.executable).parent))
    if exe is None:
        pytest.skip("the flightsim command is not installed beside this Python")
    shutil.copy(ROOT / "scenarios" / "tilted_ground.toml", tmp_path / "scenario.toml")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    run = subprocess.run([exe, "run", "scenario.toml", "--out", "run", "--quiet", "--set", "simulation.duration_s=0.5",
                          "--set", "processing.n_rays=1024"], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    out = tmp_path / "run"
    assert sorted(p.name for p in out.iterdir()) == ["recording.rrd", "scenario.resolved.toml", "summary.json",
                                                   "telemetry.parquet"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] >= 3 and summary["end_reason"] == "duration"
    assert set(summary["rmse"]) >= {"agl_array_m", "agl_single_m", "vz_array_mps"}
    # nothing written outside the run directory (no JSBSim logs in the working folder)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "scenario.toml"]
