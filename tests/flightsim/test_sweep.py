"""The sweep engine on a real Dask LocalCluster: run list, seeds, parts and resume, errors, the CLI."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from flightsim.cli import main
from flightsim.errors import UserError
from flightsim.sweep import (
    dump_toml,
    expand_runs,
    load_sweep,
    run_seed,
    run_sweep,
)

ROOT = Path(__file__).resolve().parents[2]
GRID = ROOT / "scenarios" / "sweeps" / "beat_snr_grid.toml"


@pytest.fixture(scope="module")
def client():
    """One 2-worker cluster for the module (processes, one thread each, as the engine starts them)."""
    from flightsim.sweep import dask_client

    with dask_client(workers=2) as c:
        c.wait_for_workers(2)
        yield c


@pytest.fixture(scope="module")
def grid_run(client, tmp_path_factory):
    """The shipped grid sweep, run once on the 2-worker cluster."""
    out = tmp_path_factory.mktemp("grid")
    report = run_sweep(GRID, out, client=client, progress=False)
    return out, report


def _rows(path: Path) -> list[dict]:
    return pq.read_table(path).to_pylist()


def _without_time(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in ("wall_time_s", "cpu_time_s")} for r in rows]


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


# --- run list -----------------------------------------------------------------------------------------
def test_run_list_is_the_grid_product_with_spawned_seeds():
    sweep = load_sweep(GRID)
    runs = expand_runs(sweep)
    assert len(runs) == 8
    assert [r.run_id for r in runs] == list(range(8))
    assert [(r.point_id, r.repeat) for r in runs[:3]] == [(0, 0), (0, 1), (1, 0)]
    # the first parameter varies slowest
    assert [r.overrides["altitude_m"] for r in runs] == [1000.0] * 4 + [2500.0] * 4
    assert [r.overrides["snr_db"] for r in runs] == [-10.0, -10.0, 10.0, 10.0] * 2
    # seed of run i = child i of SeedSequence(seed).spawn: independent of the run count and the workers
    children = np.random.SeedSequence(2026).spawn(8)
    assert [r.seed for r in runs] == [int(c.generate_state(1, np.uint64)[0] >> np.uint64(1)) for c in children]
    assert run_seed(2026, 5) == runs[5].seed
    assert len({r.seed for r in runs}) == 8


def test_random_parameters_are_seeded_draws(tmp_path):
    text = """
[sweep]
name = "draws"
task = "beat_snr"
seed = 11
samples = 50
[[sweep.parameter]]
field = "altitude_m"
distribution = { kind = "uniform", low = 500.0, high = 1500.0 }
[[sweep.parameter]]
field = "snr_db"
distribution = { kind = "normal", mean = 5.0, std = 2.0 }
[[sweep.parameter]]
field = "window"
distribution = { kind = "choice", values = ["hann", "boxcar"] }
[[sweep.parameter]]
field = "trials"
values = [4, 8]
"""
    runs = expand_runs(load_sweep(_write(tmp_path / "d.toml", text)))
    assert len(runs) == 100
    alt = np.array([r.overrides["altitude_m"] for r in runs[:50]])
    snr = np.array([r.overrides["snr_db"] for r in runs[:50]])
    assert alt.min() >= 500 and alt.max() <= 1500 and alt.std() > 200  # uniform: sd 289
    assert abs(snr.mean() - 5.0) < 4 * 2.0 / math.sqrt(50) and 1.3 < snr.std() < 2.7
    assert {r.overrides["window"] for r in runs} == {"hann", "boxcar"}
    # the draws are crossed with the grid: the same 50 points for trials = 4 and 8
    assert [r.overrides["altitude_m"] for r in runs[50:]] == list(alt)
    assert list(runs[0].overrides) == ["altitude_m", "snr_db", "window", "trials"]
    again = expand_runs(load_sweep(_write(tmp_path / "d.toml", text)))
    assert [r.overrides for r in again] == [r.overrides for r in runs]
    # the resolved file (distributions as sub-tables) reads back to the same sweep and the same draws
    sweep = load_sweep(tmp_path / "d.toml")
    back = load_sweep(_write(tmp_path / "r.toml", dump_toml(sweep.resolved())))
    assert back.spec_hash == sweep.spec_hash
    assert [r.overrides for r in expand_runs(back)] == [r.overrides for r in runs]


def test_resolved_toml_reads_back_to_the_same_sweep(grid_run):
    out, _ = grid_run
    resolved = load_sweep(out / "sweep.resolved.toml")
    assert resolved.spec_hash == load_sweep(GRID).spec_hash
    info = json.loads((out / "sweep.json").read_text())
    assert info["spec_hash"] == resolved.spec_hash and info["n_runs"] == 8
    assert [r["seed"] for r in info["runs"]] == [r.seed for r in expand_runs(resolved)]
    assert "x y" in dump_toml({"a": {"s": "x y", "l": [1, 2.5], "t": {"k": True}}})


# --- the grid on the cluster ----------------------------------------------------------------------------
def test_grid_sweep_measures_the_requested_snr(grid_run):
    out, report = grid_run
    assert (report.n_runs, report.executed, report.skipped, report.errors) == (8, 8, 0, 0)
    rows = _rows(out / "results.parquet")
    assert len(rows) == 8
    assert list(rows[0])[:10] == ["run_id", "point_id", "repeat", "seed", "altitude_m", "snr_db", "status",
                                 "error", "wall_time_s", "cpu_time_s"]
    assert len(list((out / "parts").glob("run_*.parquet"))) == 8
    for r in rows:
        assert r["status"] == "ok" and r["error"] is None and r["wall_time_s"] > 0
        assert r["snr_db_requested"] == pytest.approx(r["snr_db"], abs=1e-9)
        # 64 ramps x 1024 real samples: the noise power is measured to ~0.5 % (0.02 dB); a wrong
        # noise bandwidth (f_s/2 instead of f_s) would be off by 3 dB
        assert abs(r["snr_db_measured"] - r["snr_db"]) < 0.15
        # range: unbiased to a tenth of a bin (6.05 m), spread at least the CRB and a few times it at most
        assert abs(r["range_error_mean_m"]) < 0.1 * r["range_bin_m"]
        assert 0.8 * r["range_crb_m"] < r["range_rmse_m"] < 4.0 * r["range_crb_m"]
        assert r["p_false"] == 0.0
        assert r["estimator"] in ("fft_parabolic_log_hann", "radar.detection.estimate_beat")
    # per-sample SNR 10 dB (N = 1024): sqrt(CRB) 0.033 m; -10 dB: 10 times that
    by_snr = {r["snr_db"]: r["range_crb_m"] for r in rows}
    assert by_snr[10.0] == pytest.approx(0.0329, rel=0.02, abs=0)
    assert by_snr[-10.0] / by_snr[10.0] == pytest.approx(10.0, rel=1e-9, abs=0)


def test_same_numbers_with_one_two_and_no_workers(grid_run, tmp_path):
    out, _ = grid_run
    two = _without_time(_rows(out / "results.parquet"))
    zero = run_sweep(GRID, tmp_path / "w0", workers=0, progress=False)
    one = run_sweep(GRID, tmp_path / "w1", workers=1, progress=False)
    assert zero.executed == one.executed == 8
    assert _without_time(_rows(tmp_path / "w0" / "results.parquet")) == two
    assert _without_time(_rows(tmp_path / "w1" / "results.parquet")) == two


def test_workers_run_one_blas_thread(grid_run, client):
    from threadpoolctl import threadpool_info

    def max_threads():
        return max([p["num_threads"] for p in threadpool_info()] or [1])

    assert set(client.run(max_threads).values()) == {1}


# --- resume ---------------------------------------------------------------------------------------------
def test_resume_runs_only_the_missing_runs(grid_run, client, tmp_path):
    out, _ = grid_run
    target = tmp_path / "resume"
    run_sweep(GRID, target, workers=0, progress=False)
    parts = sorted((target / "parts").glob("run_*.parquet"))
    for p in parts[2:5]:
        p.unlink()
    kept = {p.name: p.stat().st_mtime_ns for p in parts[:2] + parts[5:]}
    report = run_sweep(GRID, target, client=client, progress=False)
    assert (report.executed, report.skipped, report.errors) == (3, 5, 0)
    assert {p.name: p.stat().st_mtime_ns for p in parts[:2] + parts[5:]} == kept  # not run again
    assert _without_time(_rows(target / "results.parquet")) == _without_time(_rows(out / "results.parquet"))
    report = run_sweep(GRID, target, client=client, progress=False)
    assert (report.executed, report.skipped) == (0, 8)


def test_a_killed_sweep_resumes_where_it_stopped(tmp_path):
    out = tmp_path / "killed"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "flightsim", "sweep", str(GRID), "--out", str(out), "--workers", "0",
           "--no-progress", "--set", "sweep.base.trials=128"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    try:
        while len(list((out / "parts").glob("run_*.parquet"))) < 2 and time.monotonic() < deadline:
            if proc.poll() is not None:
                break
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    done = len(list((out / "parts").glob("run_*.parquet")))
    assert 2 <= done < 8, "the sweep finished before it could be killed"
    assert not (out / "results.parquet").exists()
    report = run_sweep(GRID, out, overrides=["sweep.base.trials=128"], workers=0, progress=False)
    assert (report.executed, report.skipped) == (8 - done, done)
    assert len(_rows(out / "results.parquet")) == 8


# --- errors -----------------------------------------------------------------------------------------------
def test_an_erroring_run_is_recorded_and_the_rest_complete(client, tmp_path):
    # 1e6 m is beyond this radar's unambiguous range (~3.1 km): that run raises, the others do not
    report = run_sweep(GRID, tmp_path / "err", client=client, progress=False,
                       overrides=["sweep.parameter.0.values=[1000.0, 1e6]", "sweep.repeats=1"])
    rows = _rows(tmp_path / "err" / "results.parquet")
    assert (report.n_runs, report.errors) == (4, 2)
    bad = [r for r in rows if r["altitude_m"] == 1e6]
    good = [r for r in rows if r["altitude_m"] == 1000.0]
    assert all(r["status"] == "error" for r in bad) and all(r["status"] == "ok" for r in good)
    for r in bad:
        assert r["error"].startswith("altitude_m: 1e+06 m is beyond") and "\n" not in r["error"]
        assert r["snr_db_measured"] is None
    assert all(abs(r["snr_db_measured"] - r["snr_db"]) < 0.15 for r in good)


def test_cli_runs_and_reports_errors_with_exit_status(tmp_path, capsys):
    assert main(["sweep", str(GRID), "--out", str(tmp_path / "ok"), "--workers", "0",
                 "--set", "sweep.repeats=1", "--set", "sweep.base.trials=8"]) == 0
    assert len(_rows(tmp_path / "ok" / "results.parquet")) == 4
    capsys.readouterr()
    assert main(["sweep", str(GRID), "--out", str(tmp_path / "bad"), "--workers", "0", "--set",
                 "sweep.repeats=1", "--set", "sweep.base.trials=8", "--set",
                 "sweep.parameter.0.values=[1e6]"]) == 1
    assert "2 of 2 runs ended in an error" in capsys.readouterr().err


@pytest.mark.parametrize(("text", "expect"), [
    ('[sweep]\nname = "x"\ntask = "beat_snr"\nrepeat = 2\n', "sweep.repeat = 2: unknown field"),
    ('[sweep]\nname = "x"\ntask = "beat_snr"\nsamples = 3\n[[sweep.parameter]]\nfield = "snr_db"\n'
     'distribution = { kind = "gauss", mean = 0.0 }\n', "sweep.parameter.0.distribution"),
    ('[sweep]\nname = "x"\ntask = "beat_snr"\nsamples = 3\n[[sweep.parameter]]\nfield = "snr_db"\n'
     'distribution = { kind = "uniform", low = 5.0, high = 1.0 }\n', "uniform needs finite low < high"),
    ('[sweep]\nname = "x"\ntask = "beat_snr"\n[[sweep.parameter]]\nfield = "snr_db"\n'
     'distribution = { kind = "normal", mean = 0.0, std = 1.0 }\n', "samples is required"),
    ('[sweep]\nname = "x"\ntask = "beat_snr"\n[[sweep.parameter]]\nfield = "snr_db"\n', "exactly one"),
    ('[sweep]\nname = "x"\ntask = "beat_snr"\n[sweep.base]\naltitde_m = 3.0\n', "altitde_m = 3.0: unknown field"),
    ('[sweep]\nname = "x"\ntask = "beat_snr"\n[[sweep.parameter]]\nfield = "trials"\nvalues = [4, -1]\n',
     "with trials=-1: trials = -1"),
    ('[sweep]\nname = "x"\ntask = "no_such_study"\n', "sweep.task = 'no_such_study': unknown task"),
    ('[sweep]\nname = "x"\ntask = "flightsim.studies:nothing"\n', "cannot be imported"),
    ('[sweep]\nname = "x"\nbase = "missing.toml"\n', "no such scenario file"),
])
def test_a_bad_sweep_file_is_a_one_line_error(tmp_path, capsys, text, expect):
    path = _write(tmp_path / "bad.toml", text)
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("flightsim sweep: error: ")
    assert str(path) in err and expect in err
    assert not (tmp_path / "o").exists()


def test_a_directory_of_another_sweep_is_refused_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "o"
    args = ["sweep", str(GRID), "--out", str(out), "--workers", "0", "--set", "sweep.repeats=1",
            "--set", "sweep.base.trials=4"]
    assert main(args) == 0
    assert main([*args, "--set", "sweep.seed=1"]) == 2
    err = capsys.readouterr().err
    assert "holds the results of another sweep 'beat_snr_grid'" in err and "--overwrite" in err
    assert main([*args, "--set", "sweep.seed=1", "--overwrite"]) == 0
    assert json.loads((out / "sweep.json").read_text())["spec_hash"] == load_sweep(
        GRID, ["sweep.repeats=1", "sweep.base.trials=4", "sweep.seed=1"]).spec_hash


def test_an_import_path_task_gives_the_studys_numbers(tmp_path):
    sets = ["sweep.repeats=1", "sweep.base.trials=8"]
    a = run_sweep(GRID, tmp_path / "a", overrides=sets, workers=0, progress=False)
    b = run_sweep(GRID, tmp_path / "b", overrides=[*sets, 'sweep.task="flightsim.studies:beat_snr"'],
                  workers=0, progress=False)
    assert a.errors == b.errors == 0
    assert _without_time(_rows(tmp_path / "a" / "results.parquet")) == _without_time(
        _rows(tmp_path / "b" / "results.parquet"))


# --- task "scenario" --------------------------------------------------------------------------------------
SCENARIO_SWEEP = """
[sweep]
name = "landing"
base = "scenario.toml"
seed = 3
[[sweep.parameter]]
field = "wind.speed_mps"
values = [0.0, 5.0]
"""


def test_scenario_task_runs_a_shipped_scenario(tmp_path):
    """Task "scenario" on the real runner: two shortened runs of a shipped scenario, one row each."""
    shipped = Path(__file__).resolve().parents[2] / "scenarios" / "tilted_ground.toml"
    path = _write(tmp_path / "sweep.toml", f"""
[sweep]
name = "tilted"
base = {str(shipped)!r}
seed = 3
[[sweep.parameter]]
field = "simulation.duration_s"
values = [0.5, 1.0]
""")
    report = run_sweep(path, tmp_path / "o", workers=0, progress=False)
    rows = _rows(tmp_path / "o" / "results.parquet")
    assert report.errors == 0, [r["error"] for r in rows]
    assert [r["simulation.duration_s"] for r in rows] == [0.5, 1.0]
    assert rows[0]["frames"] < rows[1]["frames"]
    assert all(r["end_reason"] == "duration" for r in rows)
    assert (tmp_path / "o" / "runs" / "run_000001" / "telemetry.parquet").exists()


def test_scenario_task_calls_the_runner_and_flattens_the_summary(tmp_path, monkeypatch):
    import flightsim

    calls = []

    class FakeSimulation:
        def __init__(self, scenario):
            self.scenario = scenario

        def run(self, out_dir):
            out_dir.mkdir(parents=True)
            summary = {"frames": 10, "seed": self.scenario["seed"], "end_reason": "touchdown",
                       "rmse": {"agl_array_m": 0.5 + self.scenario["wind"]}, "touchdown": None,
                       "provenance": {"versions": ["x"]}}
            (out_dir / "summary.json").write_text(json.dumps(summary))
            return None, summary

    def fake_load(path, overrides):
        calls.append((path, overrides))
        values = dict(o.split("=", 1) for o in overrides)
        return {"wind": float(values["wind.speed_mps"]), "seed": int(values.get("simulation.seed", -1))}

    monkeypatch.setattr(flightsim, "load_scenario", fake_load, raising=False)
    monkeypatch.setattr(flightsim, "Simulation", FakeSimulation, raising=False)
    _write(tmp_path / "scenario.toml", "[simulation]\nname = 's'\n")
    path = _write(tmp_path / "sweep.toml", SCENARIO_SWEEP)
    run_sweep(path, tmp_path / "o", workers=0, progress=False)
    rows = _rows(tmp_path / "o" / "results.parquet")
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert [r["rmse.agl_array_m"] for r in rows] == [0.5, 5.5]
    assert [r["metric.seed"] for r in rows] == [r["seed"] for r in rows]  # a metric named like a column
    assert rows[0]["end_reason"] == "touchdown" and "touchdown" not in rows[0]
    assert calls[0] == (str((tmp_path / "scenario.toml").resolve()), ["wind.speed_mps=0.0"])  # validation
    run_calls = [c for c in calls if any(o.startswith("simulation.seed=") for o in c[1])]
    assert run_calls[1][1] == ["wind.speed_mps=5.0", f"simulation.seed={rows[1]['seed']}"]
    assert (tmp_path / "o" / "runs" / "run_000001" / "summary.json").exists()


def test_workers_and_scheduler_are_exclusive():
    with pytest.raises(UserError, match="give one of them"):
        run_sweep(GRID, "unused", workers=1, scheduler="tcp://127.0.0.1:1", progress=False)


@pytest.mark.slow
def test_benchmark_sweep_scaling_reports_finite_numbers():
    from flightsim.bench.sweep import benchmark_sweep_scaling

    out = benchmark_sweep_scaling(n_runs=8, trials=16)
    assert set(out) >= {"sweep_scaling", "runs_per_s", "n_runs", "cores", "load_average"}
    assert math.isfinite(out["sweep_scaling"]) and out["sweep_scaling"] > 0


def test_errored_runs_are_kept_on_resume_and_rerun_with_retry_errors(client, tmp_path):
    sets = ["sweep.parameter.0.values=[1000.0, 1e6]", "sweep.repeats=1", "sweep.base.trials=8"]
    first = run_sweep(GRID, tmp_path / "e", overrides=sets, scheduler=client.scheduler.address, progress=False)
    assert (first.executed, first.errors) == (4, 2)
    again = run_sweep(GRID, tmp_path / "e", overrides=sets, scheduler=client.scheduler.address, progress=False)
    assert (again.executed, again.skipped, again.errors) == (0, 4, 2)
    scheduler_file = tmp_path / "scheduler.json"
    scheduler_file.write_text(json.dumps({"address": client.scheduler.address}))  # as dask-scheduler writes
    retry = run_sweep(GRID, tmp_path / "e", overrides=sets, scheduler=str(scheduler_file), retry_errors=True,
                      progress=False)
    assert (retry.executed, retry.skipped, retry.errors) == (2, 2, 2)


def test_beat_snr_uses_radar_detection_when_it_exists(monkeypatch):
    import types

    from flightsim.studies import _fallback_estimate_beat, beat_snr

    calls = []

    def estimate_beat(x, sample_rate_hz, *, window="boxcar", interpolate=True):
        if np.ndim(x) != 1:
            raise ValueError("one ramp at a time")
        calls.append(window)
        return float(_fallback_estimate_beat(x[None, :], sample_rate_hz, "hann")[0])

    monkeypatch.setitem(sys.modules, "radar.detection", types.SimpleNamespace(estimate_beat=estimate_beat))
    row = beat_snr({"trials": 6, "snr_db": 10.0}, 1)
    assert row["estimator"] == "radar.detection.estimate_beat" and calls == ["boxcar"] * 6
    monkeypatch.delitem(sys.modules, "radar.detection")
    monkeypatch.setitem(sys.modules, "radar.detection", None)  # not importable
    fallback = beat_snr({"trials": 6, "snr_db": 10.0}, 1)
    assert fallback["estimator"] == "fft_parabolic_log_hann"
    assert fallback["range_rmse_m"] == row["range_rmse_m"]  # same seed, same ramps, same estimator inside


def test_the_shipped_monte_carlo_sweep_runs(tmp_path):
    path = ROOT / "scenarios" / "sweeps" / "beat_snr_monte_carlo.toml"
    runs = expand_runs(load_sweep(path))
    assert len(runs) == 80
    assert all(1000.0 <= r.overrides["altitude_m"] <= 3000.0 for r in runs)
    report = run_sweep(path, tmp_path / "mc", workers=0, progress=False,
                       overrides=["sweep.samples=3", "sweep.base.trials=4"])
    assert (report.n_runs, report.errors) == (6, 0)
    rows = _rows(tmp_path / "mc" / "results.parquet")
    assert [r["window"] for r in rows] == ["hann"] * 3 + ["boxcar"] * 3
    assert [r["altitude_m"] for r in rows[:3]] == [r["altitude_m"] for r in rows[3:]]


def test_an_override_the_scenario_refuses_is_a_one_line_error_before_any_run(tmp_path, monkeypatch, capsys):
    import flightsim

    def fake_load(path, overrides):
        if "wind.speed_mps=5.0" in overrides:
            raise UserError(f"{path}: wind.speed_mps = 5.0: above the aircraft's limit")
        return {}

    monkeypatch.setattr(flightsim, "load_scenario", fake_load, raising=False)
    monkeypatch.setattr(flightsim, "Simulation", object, raising=False)
    _write(tmp_path / "scenario.toml", "[simulation]\nname = 's'\n")
    path = _write(tmp_path / "sweep.toml", SCENARIO_SWEEP)
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "with wind.speed_mps=5.0" in err and "above the aircraft's limit" in err
    assert not (tmp_path / "o").exists()


def test_a_bad_scheduler_address_is_a_one_line_error(tmp_path, capsys):
    assert main(["sweep", str(GRID), "--out", str(tmp_path / "o"), "--scheduler", "no-such-scheduler.json"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--scheduler no-such-scheduler.json: cannot connect" in err


def _listening_hosts(port: int) -> set[str]:
    """The local addresses of the TCP sockets listening on ``port`` (from /proc/net/tcp and tcp6)."""
    hosts = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = open(table).read().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            addr, hexport = local.split(":")
            if state == "0A" and int(hexport, 16) == port:  # LISTEN
                hosts.add("127.0.0.1" if addr == "0100007F" else "::1" if addr.endswith("01000000") else addr)
    return hosts


def test_a_local_cluster_listens_on_the_loopback_interface_only():
    from urllib.parse import urlparse

    from flightsim.sweep import dask_client

    if not os.path.exists("/proc/net/tcp"):
        pytest.skip("no /proc/net/tcp to read the listening sockets from")
    with dask_client(1) as client:
        ports = [urlparse(client.scheduler.address).port, urlparse(client.dashboard_link).port]
        ports += [urlparse(w).port for w in client.scheduler_info()["workers"]]
        for port in ports:
            assert _listening_hosts(port) == {"127.0.0.1"}, port
