"""A run directory survives what users and machines do to it: SIGTERM ends a run like Ctrl-C (every finished
frame kept, end_reason "terminated", the ray-stage worker gone, no traceback), two runs into one directory are
refused, an ``--overwrite`` run that fails to start leaves the previous run whole, a full disk (ENOSPC, a
small tmpfs) and a run directory removed mid-run end the run at once with a one-line error and every finished
frame readable, and a mesh FCL would crash on is cleaned before the run. docs/reliability.md lists each case
with the test that checks it here."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import trimesh

from flightsim.cli import main
from flightsim.errors import Terminated
from flightsim.record.rerun_log import read_rrd
from flightsim.record.telemetry import PARQUET_NAME, STREAM_NAME, read_stream, read_telemetry
from flightsim.scenario import dumps_toml
from tests.flightsim.test_runner import hover_data

ROOT = Path(__file__).resolve().parents[2]
ENV = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def _start(tmp_path: Path, out: Path, seconds: float = 60.0) -> subprocess.Popen:
    scen = tmp_path / "hover.toml"
    scen.write_text(dumps_toml(hover_data(duration_s=seconds)))
    return subprocess.Popen([sys.executable, "-m", "flightsim", "run", str(scen), "--out", str(out), "--quiet"],
                            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _wait_for_frames(out: Path, proc: subprocess.Popen, frames: int = 8) -> None:
    """Until the run's telemetry stream holds ``frames`` rows (the stream holds its schema from the start)."""
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and proc.poll() is None:
        stream = out / "telemetry.arrows"
        if stream.exists():
            table = read_stream(stream).table
            if table is not None and table.num_rows >= frames:
                return
        time.sleep(0.2)
    raise AssertionError("the run wrote no frames in time")


def _inspected(out: Path, capsys) -> dict:
    """What ``flightsim inspect OUT --json`` reads back (it must succeed)."""
    capsys.readouterr()
    assert main(["inspect", str(out), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def _finished_frames_everywhere(out: Path, capsys, *, recording_may_lag: int = 0) -> int:
    """Every frame the run finished is in the telemetry (frames 0..n-1, as many as the summary counts) and in
    the recording (which, written in the background, may miss the last ``recording_may_lag`` of them), and
    ``flightsim inspect`` reads the directory; returns n."""
    summary = json.loads((out / "summary.json").read_text())
    table = read_telemetry(out)
    n = table.num_rows
    assert summary["frames"] == n >= 3
    assert table.column("frame").to_pylist() == list(range(n))
    frames = read_rrd(out / "recording.rrd").frames
    assert n - recording_may_lag <= frames <= n
    info = _inspected(out, capsys)
    assert info["telemetry"]["rows"] == n and info["recording"]["frames"] == frames
    assert info["summary"]["end_reason"] == summary["end_reason"]
    return n


def _children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(c) for c in path.read_text().split()] if path.exists() else []


@pytest.mark.parametrize("sig, reason, code", [(signal.SIGTERM, "terminated", 143),
                                               (signal.SIGINT, "interrupted", 130)])
def test_a_signal_ends_the_run_with_every_finished_frame_on_disk(tmp_path, capsys, sig, reason, code):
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
    _finished_frames_everywhere(out, capsys)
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
        _wait_for_frames(out, proc, frames=3)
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
    _finished_frames_everywhere(out, capsys)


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
    _finished_frames_everywhere(out, capsys)


def _namespace_prefix() -> list[str] | None:
    """A command prefix that runs a child in a mount namespace of its own (as root, or as a user through a
    user namespace), where it may mount a tmpfs seen by nobody else; None where unshare is missing."""
    if shutil.which("unshare") is None:
        return None
    return ["unshare", "-m"] if os.geteuid() == 0 else ["unshare", "-r", "-m"]


def test_a_full_disk_ends_the_run_with_a_summary_and_every_finished_frame_readable(tmp_path, capsys):
    """A 1 MiB tmpfs fills after a couple of dozen frames: the run stops at the frame that does not fit, with
    one line naming the file and ENOSPC's reason, a summary (end_reason "error", "No space left on device"),
    the telemetry stream kept (every complete batch) and the recording cut to its last complete message;
    ``flightsim recover`` compacts the stream once there is room."""
    prefix = _namespace_prefix()
    if prefix is None:
        pytest.skip("needs unshare(1) to mount a small tmpfs")
    scen = tmp_path / "hover.toml"
    scen.write_text(dumps_toml(hover_data(duration_s=30.0)))
    mnt, keep = tmp_path / "small", tmp_path / "kept"
    mnt.mkdir()
    keep.mkdir()
    script = ('mount -t tmpfs -o size=1m tmpfs "$1" || exit 97; '
              '"$3" -m flightsim run "$4" --out "$1/run" --quiet > "$2/stdout" 2> "$2/stderr"; echo $? > "$2/rc"; '
              'cp -a "$1/run" "$2/run"')
    proc = subprocess.run([*prefix, "sh", "-c", script, "sh", str(mnt), str(keep), sys.executable, str(scen)],
                          env=ENV, capture_output=True, text=True, timeout=300)
    if proc.returncode == 97:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip()}")
    assert proc.returncode == 0, proc.stderr
    err = (keep / "stderr").read_text()
    assert int((keep / "rc").read_text()) == 1, err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == f"flightsim run: error: {mnt}/run/{STREAM_NAME}: No space left on device"
    out = keep / "run"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["end_reason"] == "error" and "No space left on device" in summary["error"]
    assert summary["sim_time_s"] < 10.0  # stopped when the disk filled, not after the flight
    assert (out / STREAM_NAME).exists() and not (out / PARQUET_NAME).exists()
    assert sorted(p.name for p in out.iterdir()) == ["recording.rrd", "scenario.resolved.toml", "summary.json",
                                                      STREAM_NAME]
    # the recording is written in the background, in chunks far larger than a telemetry row: its writer can be
    # the first to find no room, and the few rows that still fit in the pages left are then missing from it
    n = _finished_frames_everywhere(out, capsys, recording_may_lag=6)
    capsys.readouterr()
    assert main(["recover", str(out)]) == 0
    assert "compacted telemetry.arrows to telemetry.parquet" in capsys.readouterr().out
    assert (out / PARQUET_NAME).exists() and not (out / STREAM_NAME).exists()
    assert read_telemetry(out).num_rows == n


def test_a_write_the_disk_refuses_names_the_file_and_the_reason(tmp_path):
    """Where no tmpfs can be mounted: /dev/full refuses every write with ENOSPC, as a full disk does; the
    telemetry writer's error carries the errno, the system's reason and the stream's path (what the command line
    prints as its one line)."""
    if not Path("/dev/full").exists():
        pytest.skip("needs /dev/full")
    from flightsim.pipeline import contract_columns
    from flightsim.record.telemetry import TelemetryWriter

    (tmp_path / STREAM_NAME).symlink_to("/dev/full")
    with pytest.raises(OSError) as err:
        TelemetryWriter(tmp_path, contract_columns())
    assert err.value.errno == 28 and err.value.strerror == "No space left on device"
    assert err.value.filename == str(tmp_path / STREAM_NAME)


def test_a_run_directory_removed_mid_run_is_written_back(tmp_path, capsys):
    """``rm -rf`` of the run directory while the run writes: the run stops at its next frame with one line
    (no FileNotFoundError after the whole flight), and the directory is made again with every finished frame
    in the telemetry and the recording (read back through the run's open files), the summary and the
    resolved scenario."""
    out = tmp_path / "run"
    proc = _start(tmp_path, out)
    try:
        _wait_for_frames(out, proc)
        shutil.rmtree(out)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == (f"flightsim run: error: {out}: the run directory was removed during "
                                            "the run; it is made again with the frames finished before")
    assert sorted(p.name for p in out.iterdir()) == [
        "recording.rrd", "scenario.resolved.toml", "summary.json", PARQUET_NAME]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["end_reason"] == "error" and "removed during the run" in summary["error"]
    assert summary["sim_time_s"] < 30.0
    _finished_frames_everywhere(out, capsys)


DEGENERATE_OBJ = """v -100 -100 0\nv 100 -100 0\nv 100 100 0\nv -100 100 0\nv 0 0 0\nv 1 0 0\nv 2 0 0
f 1 2 3\nf 1 3 4\nf 5 6 7\nf 5 5 6\nf 6 6 6\nf 1 2 3
"""


def test_a_mesh_with_degenerate_faces_is_cleaned_and_flies(tmp_path, capsys):
    """The OBJ whose collinear and repeated-vertex faces crashed FCL (SIGSEGV in the clearance) or gave it a
    contact 1e-323 m away (a touchdown at 20 m): ``validate --build`` and ``run`` say in one line how many
    faces were removed, and the run flies its whole duration."""
    (tmp_path / "ground.obj").write_text(DEGENERATE_OBJ)
    data = hover_data(duration_s=0.3)
    data["terrain"]["layers"] = [{"type": "mesh_file", "path": "ground.obj", "material": "ground"}]
    scen = tmp_path / "degenerate.toml"
    scen.write_text(dumps_toml(data))
    warning = f"warning: {tmp_path / 'ground.obj'}: removed 3 degenerate and 1 duplicate faces of 6"
    assert main(["validate", "--build", str(scen)]) == 0
    assert f"flightsim validate: {warning}" in capsys.readouterr().err.splitlines()
    out = tmp_path / "run"
    assert main(["run", str(scen), "--out", str(out), "--quiet"]) == 0
    assert f"flightsim run: {warning}" in capsys.readouterr().err.splitlines()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["end_reason"] == "duration" and summary["landing"] is None
    assert read_telemetry(out).column("clearance_m").to_numpy().min() > 19.0
    _finished_frames_everywhere(out, capsys)


def test_a_truncated_binary_stl_is_a_one_line_error(tmp_path, capsys):
    whole = tmp_path / "ground.stl"
    trimesh.creation.box((200.0, 200.0, 1.0)).export(whole)
    whole.write_bytes(whole.read_bytes()[:300])
    data = hover_data(duration_s=0.2)
    data["terrain"]["layers"] = [{"type": "mesh_file", "path": "ground.stl", "material": "ground"}]
    scen = tmp_path / "stl.toml"
    scen.write_text(dumps_toml(data))
    for argv in (["validate", "--build", str(scen)], ["run", str(scen), "--out", str(tmp_path / "run"), "--quiet"]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "ground.stl: truncated binary STL (its header counts 12" in err
    assert not (tmp_path / "run").exists() or not any((tmp_path / "run").iterdir())


@pytest.mark.parametrize("sig, raised", [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, Terminated)])
def test_a_second_signal_while_the_run_closes_is_held_until_it_has_closed(tmp_path, capsys, sig, raised):
    """Ctrl-C pressed twice (or a scheduler's second SIGTERM) arrives while the sinks close: it is held until
    every sink has closed (the summary written, the telemetry compacted), then raised."""
    from flightsim import sinks
    from flightsim.runner import Simulation
    from flightsim.scenario import scenario_from_dict
    from flightsim.sinks.base import Sink

    class SignalOnClose(Sink):  # closes between the recording and the summary
        name = "signal_on_close"

        def close(self, end):
            os.kill(os.getpid(), sig)
            time.sleep(0.2)  # the handler runs here, mid-close

    sinks.register(SignalOnClose)
    try:
        with pytest.raises(raised):
            Simulation(scenario_from_dict(hover_data(duration_s=0.3)), pipeline=False).run(tmp_path)
    finally:
        sinks.unregister(SignalOnClose.name)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handlers are back
    assert json.loads((tmp_path / "summary.json").read_text())["end_reason"] == "duration"
    assert (tmp_path / PARQUET_NAME).exists() and not (tmp_path / STREAM_NAME).exists()
    _finished_frames_everywhere(tmp_path, capsys)
