"""What users install, run from outside the repository: the ``flightsim`` command of this environment flies a
shipped scenario (short) in an empty folder, with no path into the checkout, and writes the run directory.
Every subpackage (estimators, sinks, bench) and the aircraft data must have been installed for that.

Where this environment's flightsim is a non-editable install (CI's ``pip install '.[test]'``), the smoke test
runs its ``flightsim bench --quick --json`` and ``flightsim run`` of the shipped default scenario for 2 s from an
empty folder; where it is an editable install (or the checkout is on the path), the slow test of a copy of this
tree installed into a folder of its own covers the bench (``pytest -m slow``)."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.flightsim.test_bench import check_quick_bench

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


def _bench_ok(result: dict) -> None:
    failed = {k: v for k, v in result["stages"].items() if v["status"] != "ok"}
    assert not failed, failed
    # every goal measured (the peer's only with the optional sionna-rt installed)
    unmeasured = [g["key"] for g in result["goals"] if g["value"] is None
                  and not (g["key"] == "sionna_ratio" and result.get("sionna") == "not installed")]
    assert not unmeasured, unmeasured


def _environment_install(cwd: Path, env: dict) -> dict:
    """Where this environment's Python imports flightsim from when it runs outside the checkout: the module's
    file, whether pip installed it editable, and the shipped default scenario it finds."""
    code = ("import json, importlib.metadata as m, flightsim, flightsim.shipped as s\n"
            "try:\n    url = json.loads(m.distribution('flightsim').read_text('direct_url.json') or '{}')\n"
            "except m.PackageNotFoundError:\n    url = {}\n"
            "editable = url.get('dir_info', {}).get('editable', False)\n"
            "print(json.dumps({'module': flightsim.__file__, 'editable': editable,"
            " 'default': str(s.scenario('earth_landing_urban.toml'))}))")
    out = subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout)


@pytest.mark.slow  # CI runs it as a step of its own (.ci/run), after the default suite
def test_the_installed_package_benches_and_flies_the_default_scenario_from_outside_the_checkout(tmp_path):
    exe = shutil.which("flightsim", path=str(Path(sys.executable).parent))
    if exe is None:
        pytest.skip("the flightsim command is not installed beside this Python")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    where = _environment_install(tmp_path, env)
    # the checkout's own packages (a virtual environment inside the checkout, as CI's, is an install)
    if where["editable"] or Path(where["module"]).resolve().is_relative_to(ROOT / "flightsim"):
        pytest.skip("flightsim is an editable install here (its code is a source tree's): "
                    "test_installed_bench_quick_measures_every_goal_from_outside_the_checkout (-m slow) installs one")
    default = Path(where["default"])
    assert not default.resolve().is_relative_to(ROOT / "scenarios")  # the package's own copy of the scenarios
    bench_dir, run_dir = tmp_path / "bench", tmp_path / "run"
    bench_dir.mkdir()
    run_dir.mkdir()
    bench = subprocess.run([exe, "bench", "--quick", "--json"], cwd=bench_dir, env=env, capture_output=True,
                           text=True, timeout=900)
    assert bench.returncode == 0, bench.stderr[-3000:]
    result = json.loads(bench.stdout)
    _bench_ok(result)
    check_quick_bench(result)  # the figures the checkout's own bench test asserts, which defers to this one
    assert sorted(bench_dir.iterdir()) == []  # nothing written in the working folder
    run = subprocess.run([exe, "run", str(default), "--out", "urban", "--duration", "2", "--quiet"], cwd=run_dir,
                         env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    summary = json.loads((run_dir / "urban" / "summary.json").read_text())
    assert summary["end_reason"] == "duration" and summary["frames"] >= 10  # 2 s at 10 frames a second
    assert {"agl_single_m", "agl_array_m"} <= set(summary["rmse"])
    assert sorted(p.name for p in run_dir.iterdir()) == ["urban"]


# --------------------------------------------------------------------------- a non-editable install of this tree
@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """This source tree built and installed (not editable) into a folder of its own with pip, dependencies
    taken from this environment: (the folder, an environment whose imports find flightsim there first)."""
    base = tmp_path_factory.mktemp("installed")
    src, target = base / "src", base / "site"
    keep = shutil.ignore_patterns("__pycache__", "*.pyc", "build", "*.egg-info")
    for name in ("flightsim", "radar", "terrain", "scenarios"):
        shutil.copytree(ROOT / name, src / name, ignore=keep)
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy(ROOT / name, src / name)
    pip = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--quiet", "--target", str(target),
                          str(src)], capture_output=True, text=True, timeout=600)
    if pip.returncode != 0:
        offline = any(s in pip.stdout + pip.stderr for s in ("No matching distribution", "Could not find a version",
                                                               "NewConnectionError", "Network is unreachable"))
        if offline:
            pytest.skip("pip cannot fetch the build requirements (setuptools, wheel) here")
        raise AssertionError(pip.stderr[-3000:])
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["PYTHONPATH"] = str(target)
    return target, env


def test_an_installed_package_finds_its_shipped_scenarios(installed, tmp_path):
    target, env = installed
    code = ("import flightsim, flightsim.shipped as s; print(flightsim.__file__); print(s.scenarios_dir()); "
            "print(s.scenario('earth_landing_urban.toml'))")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    module, where, urban = out.stdout.split()
    assert Path(module).is_relative_to(target) and Path(where) == target / "flightsim" / "data" / "scenarios"
    shipped = sorted(p.relative_to(ROOT / "scenarios") for p in (ROOT / "scenarios").rglob("*.toml"))
    assert sorted(p.relative_to(where) for p in Path(where).rglob("*.toml")) == shipped
    assert Path(urban).read_text() == (ROOT / "scenarios" / "earth_landing_urban.toml").read_text()


@pytest.mark.slow
def test_installed_bench_quick_measures_every_goal_from_outside_the_checkout(installed, tmp_path):
    target, env = installed
    run = subprocess.run([str(target / "bin" / "flightsim"), "bench", "--quick", "--json"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    _bench_ok(json.loads(run.stdout))
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # nothing written in the working folder
