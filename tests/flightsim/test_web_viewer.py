"""The web viewer's servers (``flightsim view RUN --web``, ``flightsim run --serve-web``) listen on 127.0.0.1 only
unless ``--bind`` names another address, and print the address they bound; the listening sockets are read from
/proc/net/tcp like the sweep's local cluster's (tests/flightsim/test_sweep.py). A headless Chromium (software GL)
loads a served recording and its screenshot shows the recording drawn; where no Chromium is installed that test
skips (CI installs one where apt-get can, .ci/run)."""

import json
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


class _Browser:
    """Headless Chromium driven over the DevTools protocol on a pipe (``--remote-debugging-pipe``: JSON messages
    ended by NUL, commands on the child's fd 3, answers on its fd 4), so nothing but Chromium is needed. WebGL runs
    on SwiftShader (software GL); the background connections a closed network refuses are off, and the profile is
    a fresh folder."""

    def __init__(self, exe: str, profile: Path, width: int = 960, height: int = 600):
        import select

        self._select = select.select
        cmd_r, self._cmd_w = os.pipe()
        self._res_r, res_w = os.pipe()

        def fds():  # the child's fd 3 and 4 (os.pipe's ends are close-on-exec, dup's copies are not)
            a, b = os.dup(cmd_r), os.dup(res_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        args = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--disable-extensions", "--mute-audio",
                # no name resolves but this machine's (the page asks for web fonts), and the viewer's WebAssembly
                # stays on V8's baseline compiler (its optimizing tier costs more CPU than the test has)
                "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1", "--js-flags=--no-wasm-tier-up",
                f"--user-data-dir={profile}", f"--window-size={width},{height}", "--remote-debugging-pipe",
                "about:blank"]
        self.proc = subprocess.Popen(args, preexec_fn=fds, close_fds=False, stdin=subprocess.DEVNULL,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        os.close(cmd_r)
        os.close(res_w)
        self._buf, self._id = b"", 0
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]

    def call(self, method: str, session: bool = False, timeout_s: float = 30.0, **params) -> dict:
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params}
        if session:
            msg["sessionId"] = self.session
        os.write(self._cmd_w, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            while b"\0" in self._buf:
                raw, self._buf = self._buf.split(b"\0", 1)
                m = json.loads(raw)
                if m.get("id") == self._id:
                    if "error" in m:
                        raise AssertionError(f"{method}: {m['error']}")
                    return m["result"]
            ready, _, _ = self._select([self._res_r], [], [], 1.0)
            if ready:
                chunk = os.read(self._res_r, 1 << 20)
                if not chunk:
                    raise AssertionError(f"Chromium ended during {method} (exit {self.proc.poll()})")
                self._buf += chunk
        raise AssertionError(f"Chromium did not answer {method} within {timeout_s:.0f} s")

    def evaluate(self, expression: str):
        return self.call("Runtime.evaluate", session=True, expression=expression, returnByValue=True)["result"].get(
            "value")

    def screenshot(self, timeout_s: float = 30.0) -> np.ndarray:
        """The page as (height, width, 3) uint8 (software GL draws a frame in seconds, on a loaded machine in
        tens of them)."""
        import base64
        import io

        from PIL import Image

        shot = self.call("Page.captureScreenshot", session=True, timeout_s=timeout_s, format="png")
        png = base64.b64decode(shot["data"])
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))

    def close(self) -> None:
        try:
            self.call("Browser.close", timeout_s=5)
        except (AssertionError, OSError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
        os.close(self._cmd_w)
        os.close(self._res_r)


#: what the browser test's recording draws: a ground square of this colour filling the scene view's middle
_GROUND = (200, 60, 30)


def _scene_rrd(path: Path) -> Path:
    """A recording with something to see: a 40 m ground square in :data:`_GROUND`, the aircraft above it, a beat
    spectrum and an event."""
    from flightsim.record.rerun_log import FrameLog, RerunRecorder

    with RerunRecorder(path, recording_id="browser", scene_bounds_m=[[-20, -20, 0], [20, 20, 10]]) as rec:
        rec.log_mesh("terrain", np.array([[-20, -20, 0], [20, -20, 0], [20, 20, 0], [-20, 20, 0]], float),
                     np.array([[0, 1, 2], [0, 2, 3]]), color=_GROUND)
        rng = np.random.default_rng(0)
        db = -60.0 + 3.0 * rng.standard_normal(256)
        db[100] = 0.0
        rec.log_frame(FrameLog(frame=0, sim_time_s=0.0, position_m=np.array([0.0, 0.0, 10.0]),
                               rotation_body_to_scene=np.eye(3), beat_spectrum_db=db,
                               beat_range_axis_m=np.linspace(0.0, 25.6, 256), beat_marks=[("array", 10.0)],
                               events=[("INFO", "browser test")]))
    return path


def _drawn(img: np.ndarray) -> tuple[float, int]:
    """(the share of the scene view's middle, in the page's left half, drawn in the ground's colour, shaded; the
    pixels of the beat spectrum's blue mark in the top right)."""
    h, w, _ = img.shape
    mid = img[h // 4: 3 * h // 4, w // 16: w // 2].astype(int)
    r, g, b = mid[..., 0], mid[..., 1], mid[..., 2]
    top_right = img[: h // 3, w // 2:].astype(int)
    blue = (top_right[..., 2] > 200) & (top_right[..., 0] < 120) & (top_right[..., 1] > 100)
    return float(np.mean((r > g + 60) & (r > b + 60))), int(blue.sum())


def test_the_web_viewer_draws_the_recording_in_headless_chromium(tmp_path):
    """The served page, loaded in headless Chromium (software GL), draws the recording: the ground fills the
    scene view and the beat spectrum shows its mark (the last screenshot is kept as ``page.png`` in the test's
    folder)."""
    exe = _chromium()
    if exe is None:
        pytest.skip("no Chromium on this machine (the browser test runs where one is installed)")
    _scene_rrd(tmp_path / "recording.rrd")
    web, grpc = _free_ports(2)
    proc, lines = _start(["view", str(tmp_path), "--web", "--port", str(web), "--grpc-port", str(grpc)],
                         "web viewer is served at")
    browser = None
    try:
        url = lines[-1].split("served at ")[1].split()[0]
        browser = _Browser(exe, tmp_path / "profile")
        browser.call("Page.navigate", session=True, url=url)
        # the page sets window._handle once the viewer's WebAssembly runs; until then a screenshot is the loader's
        wait_s = 180.0  # software GL: a loaded machine's share of two cores draws a frame in tens of seconds
        deadline = time.monotonic() + wait_s
        while not browser.evaluate("window._handle !== undefined") and time.monotonic() < deadline:
            time.sleep(0.5)
        (share, mark), img = (0.0, 0), None
        while (share < 0.2 or mark < 20) and time.monotonic() < deadline:
            time.sleep(1.0)
            img = browser.screenshot(timeout_s=max(deadline - time.monotonic(), 5.0))
            share, mark = _drawn(img)
        from PIL import Image

        if img is not None:
            Image.fromarray(img).save(tmp_path / "page.png")
        assert share >= 0.2, f"the scene view shows {share:.0%} ground after {wait_s:.0f} s ({tmp_path / 'page.png'})"
        assert mark >= 20, f"the beat spectrum's mark is {mark} pixels ({tmp_path / 'page.png'})"
    finally:
        if browser is not None:
            browser.close()
        _stop(proc)
