"""The web viewer's servers (``flightsim view RUN --web``, ``flightsim run --serve-web``) listen on 127.0.0.1 only
unless ``--bind`` names another address, and print the address they bound; the listening sockets are read from
/proc/net/tcp like the sweep's local cluster's (tests/flightsim/test_sweep.py)."""

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tests.flightsim.test_sweep import _listening_hosts

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(not os.path.exists("/proc/net/tcp"), reason="no /proc/net/tcp to read sockets from")


def _free_ports(n: int) -> list[int]:
    socks = [socket.socket() for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def _tiny_rrd(path: Path) -> Path:
    from flightsim.record.rerun_log import FrameLog, RerunRecorder

    with RerunRecorder(path, recording_id="web") as rec:
        rec.log_frame(FrameLog(frame=0, sim_time_s=0.0, position_m=np.array([0.0, 0.0, 10.0]),
                               rotation_body_to_scene=np.eye(3)))
    return path


def _start(args: list[str], until: str, timeout_s: float = 180.0) -> tuple[subprocess.Popen, list[str]]:
    """Start ``flightsim ARGS`` and read its output up to the line holding ``until``."""
    proc = subprocess.Popen([sys.executable, "-m", "flightsim.cli", *args], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    lines: list[str] = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line)
        if until in line:
            return proc, lines
    proc.kill()
    raise AssertionError(f"no {until!r} in {lines}: {proc.stderr.read()[-2000:]}")


def _stop(proc: subprocess.Popen) -> int:
    """SIGTERM (Ctrl-C may be ignored in a background job): the command stops its server and exits 143."""
    proc.send_signal(signal.SIGTERM)
    return proc.wait(timeout=30)


@pytest.mark.parametrize("bind", [None, "0.0.0.0"])
def test_view_web_binds_the_loopback_unless_told(bind, tmp_path):
    rrd = _tiny_rrd(tmp_path / "recording.rrd")
    web, grpc = _free_ports(2)
    extra = [] if bind is None else ["--bind", bind]
    proc, lines = _start(["view", str(tmp_path), "--web", "--port", str(web), "--grpc-port", str(grpc), *extra],
                         "web viewer is served at")
    try:
        want = bind or "127.0.0.1"
        assert f"bound to {want}" in lines[-1] and f"http://127.0.0.1:{web}/?url=" in lines[-1]
        listens = {"127.0.0.1": "127.0.0.1", "0.0.0.0": "00000000"}[want]  # /proc/net/tcp's form
        assert _listening_hosts(web) == {listens} and _listening_hosts(grpc) == {listens}
        page = _http_get(f"http://127.0.0.1:{web}/")
        assert "<html" in page.lower()
    finally:
        assert _stop(proc) == 143
    assert rrd.exists()
    deadline = time.monotonic() + 10
    while (_listening_hosts(web) or _listening_hosts(grpc)) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _listening_hosts(web) and not _listening_hosts(grpc)  # the server ended with the command


def test_run_serve_web_binds_the_loopback(tmp_path):
    web, grpc = _free_ports(2)
    proc, lines = _start(["run", str(ROOT / "scenarios" / "tilted_ground.toml"), "--out", str(tmp_path / "run"),
                          "--quiet", "--set", "simulation.duration_s=0.3", "--set", "processing.n_rays=1024",
                          "--serve-web", "--web-port", str(web), "--grpc-port", str(grpc)], "still serving at")
    try:
        assert any("bound to 127.0.0.1" in ln for ln in lines)
        assert _listening_hosts(web) == {"127.0.0.1"} and _listening_hosts(grpc) == {"127.0.0.1"}
    finally:
        assert _stop(proc) == 143
    assert (tmp_path / "run" / "recording.rrd").exists()


def test_a_bad_bind_address_is_one_line(tmp_path, capsys):
    from flightsim.cli import main

    _tiny_rrd(tmp_path / "recording.rrd")
    assert main(["view", str(tmp_path), "--web", "--bind", "everywhere"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--bind everywhere: not an IP address" in err


def _http_get(url: str) -> str:
    from urllib.request import urlopen

    with urlopen(url, timeout=10) as r:
        return r.read().decode(errors="replace")


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable", "chrome"):
        exe = shutil.which(name)
        if exe:
            return exe
    return None


def test_the_web_viewer_page_loads_in_headless_chromium(tmp_path):
    exe = _chromium()
    if exe is None:
        pytest.skip("no Chromium on this machine (the browser test runs where one is installed)")
    _tiny_rrd(tmp_path / "recording.rrd")
    web, grpc = _free_ports(2)
    proc, lines = _start(["view", str(tmp_path), "--web", "--port", str(web), "--grpc-port", str(grpc)],
                         "web viewer is served at")
    try:
        url = lines[-1].split("served at ")[1].split()[0]
        dom = subprocess.run([exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=15000",
                              "--dump-dom", url], capture_output=True, text=True, timeout=120).stdout
        assert "<canvas" in dom
    finally:
        _stop(proc)
