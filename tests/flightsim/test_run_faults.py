"""A run directory survives what users and machines do to it: SIGTERM ends a run like Ctrl-C (every finished
frame kept, end_reason "terminated", the ray-stage worker gone, no traceback), two runs into one directory are
refused, and an ``--overwrite`` run that fails to start leaves the previous run whole."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from flightsim.cli import main
from flightsim.record.rerun_log import read_rrd
from flightsim.record.telemetry import read_telemetry
from flightsim.scenario import dumps_toml
from tests.flightsim.test_runner import hover_data

ROOT = Path(__file__).resolve().parents[2]
ENV = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def _start(tmp_path: Path, out: Path, seconds: float = 60.0) -> subprocess.Popen:
    scen = tmp_path / "hover.toml"
    scen.write_text(dumps_toml(hover_data(duration_s=seconds)))
    return subprocess.Popen([sys.executable, "-m", "flightsim", "run", str(scen), "--out", str(out), "--quiet"],
                            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _wait_for_frames(out: Path, proc: subprocess.Popen, size: int = 20_000) -> None:
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and proc.poll() is None:
        stream = out / "telemetry.arrows"
        if stream.exists() and stream.stat().st_size > size:
            return
        time.sleep(0.2)
    raise AssertionError("the run wrote no frames in time")


def _children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(c) for c in path.read_text().split()] if path.exists() else []


@pytest.mark.parametrize("sig, reason, code", [(signal.SIGTERM, "terminated", 143),
                                               (signal.SIGINT, "interrupted", 130)])
def test_a_signal_ends_the_run_with_every_finished_frame_on_disk(tmp_path, sig, reason, code):
    out = tmp_path / "run"
    proc = _start(tmp_path, out)
    try:
        _wait_for_frames(out, proc)
        workers = _children(proc.pid)
        if sig == signal.SIGINT:  # Ctrl-C reaches the whole foreground group: the worker gets it too
            for pid in [proc.pid, *workers]:
                os.kill(pid, sig)
        else:
            os.kill(proc.pid, sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, err
    assert "Traceback" not in err and err.strip().splitlines()[-1].startswith("flightsim run: ")
    summary = json.loads((out / "summary.json").read_text())
    table = read_telemetry(out)
    assert summary["end_reason"] == reason and summary["frames"] == table.num_rows >= 3
    assert table.column("frame").to_pylist() == list(range(table.num_rows))
    assert (out / "telemetry.parquet").exists() and not (out / "telemetry.arrows").exists()
    assert read_rrd(out / "recording.rrd").frames == table.num_rows
    deadline = time.monotonic() + 10
    while workers and time.monotonic() < deadline:
        workers = [w for w in workers if Path(f"/proc/{w}").exists()
                   and Path(f"/proc/{w}/stat").read_text().split()[2] != "Z"]
        time.sleep(0.1)
    assert not workers, "the ray-stage worker outlived its run"
    assert not (out / ".flightsim.lock").exists()


def test_a_second_run_into_a_directory_being_written_is_refused(tmp_path, capsys):
    out = tmp_path / "run"
    proc = _start(tmp_path, out)
    try:
        _wait_for_frames(out, proc, size=1000)
        scen = tmp_path / "other.toml"
        scen.write_text(dumps_toml(hover_data(duration_s=0.2, seed=99)))
        assert main(["run", str(scen), "--out", str(out), "--overwrite", "--quiet"]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and f"another run is writing into it (pid {proc.pid})" in err
        os.kill(proc.pid, signal.SIGTERM)
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seed"] == 5 and read_telemetry(out).num_rows == summary["frames"]  # the first run's, whole


def test_an_overwrite_that_fails_to_start_leaves_the_previous_run_whole(tmp_path, capsys):
    out = tmp_path / "run"
    good = tmp_path / "good.toml"
    good.write_text(dumps_toml(hover_data(duration_s=0.2)))
    assert main(["run", str(good), "--out", str(out), "--quiet"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    bad_data = hover_data(duration_s=0.2)
    bad_data["aircraft"]["model"] = "mars_airplane"  # flies on Mars: refused when the Simulation is built
    bad = tmp_path / "bad.toml"
    bad.write_text(dumps_toml(bad_data))
    assert main(["run", str(bad), "--out", str(out), "--overwrite", "--quiet"]) == 2
    assert "flies on mars" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
