"""Serving a recording to the Rerun web viewer: a Rerun server process (the ``rerun`` command of rerun-sdk,
``--serve-web``) holding the web viewer's HTTP server and a gRPC server, both bound to one address,
127.0.0.1 unless the user names another. It serves an existing ``.rrd`` (``flightsim view RUN --web``) or, given
no file, relays what a run streams to it (``flightsim run --serve-web``)."""

from __future__ import annotations

import ipaddress
import os
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

from flightsim.errors import UserError

#: Where a server listens unless ``--bind`` says otherwise: this machine only.
DEFAULT_BIND = "127.0.0.1"
DEFAULT_WEB_PORT = 9090
DEFAULT_GRPC_PORT = 9876


def check_port(flag: str, port: int) -> int:
    if not 0 < int(port) < 65536:
        raise UserError(f"{flag} {port}: must be a TCP port, 1-65535")
    return int(port)


def check_bind(bind: str) -> str:
    try:
        return str(ipaddress.ip_address(bind))
    except ValueError:
        raise UserError(f"--bind {bind}: not an IP address (127.0.0.1, 0.0.0.0, ::, or one of this machine's)") \
            from None


def _host(bind: str) -> str:
    """The address a client on this machine reaches a server bound to ``bind`` at, as it goes in a URL."""
    ip = ipaddress.ip_address(bind)
    if ip.is_unspecified:
        return "127.0.0.1" if ip.version == 4 else "[::1]"
    return f"[{ip}]" if ip.version == 6 else str(ip)


@dataclass
class WebViewer:
    """A running server: the process, the address it is bound to and the URLs it serves."""

    process: subprocess.Popen
    bind: str
    web_port: int
    grpc_port: int
    log: Path

    @property
    def grpc_url(self) -> str:
        return f"rerun+http://{_host(self.bind)}:{self.grpc_port}/proxy"

    @property
    def page_url(self) -> str:
        return f"http://{_host(self.bind)}:{self.web_port}/?url={quote(self.grpc_url, safe='')}"

    def describe(self) -> str:
        return (f"the web viewer is served at {self.page_url} (bound to {self.bind}: HTTP port {self.web_port}, "
                f"gRPC port {self.grpc_port})")

    def wait(self) -> int:
        """Serve until the server ends, Ctrl-C or SIGTERM (which raises flightsim.errors.Terminated once the
        server is stopped)."""
        import signal
        import threading

        from flightsim.errors import Terminated

        def terminated(signum, frame):
            raise Terminated(f"signal {signum} (SIGTERM)")

        main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGTERM, terminated) if main else None
        try:
            return self.process.wait()
        except KeyboardInterrupt:
            return 0
        finally:
            self.stop()
            if main:
                signal.signal(signal.SIGTERM, previous)

    def stop(self) -> None:
        """End the server: its process group (``python -m rerun`` runs the viewer binary as a child)."""
        import signal

        for sig in (signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(self.process.pid, sig)
            except ProcessLookupError:
                break
            try:
                self.process.wait(timeout=10)
                break
            except subprocess.TimeoutExpired:
                continue
        self.process.wait()
        self.log.unlink(missing_ok=True)

    def __enter__(self) -> WebViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def serve(rrd: Path | None, bind: str = DEFAULT_BIND, web_port: int = DEFAULT_WEB_PORT,
          grpc_port: int = DEFAULT_GRPC_PORT, timeout_s: float = 60.0, web_flag: str = "--port") -> WebViewer:
    """Start the server (``rrd`` None: an empty one that a recording streams to) and return once both ports
    accept connections; a server that exits first (a port in use) is a UserError with its last message.
    ``web_flag`` names the command's option of the HTTP port in errors."""
    bind = check_bind(bind)
    web_port, grpc_port = check_port(web_flag, web_port), check_port("--grpc-port", grpc_port)
    if web_port == grpc_port:
        raise UserError(f"{web_flag} {web_port}: the web viewer and the gRPC server need two ports")
    fd, name = tempfile.mkstemp(prefix="flightsim-web-", suffix=".log")  # the server's output, for its errors
    os.close(fd)
    log = Path(name)
    cmd = [sys.executable, "-m", "rerun", "--serve-web", "--bind", bind, "--port", str(grpc_port),
           "--web-viewer-port", str(web_port)]
    if rrd is not None:
        cmd.append(str(rrd))
    with open(log, "wb") as out:
        # a process group of its own, ended as one by stop()
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
                                start_new_session=True)
    server = WebViewer(proc, bind, web_port, grpc_port, log)
    host = _host(bind).strip("[]")
    deadline = time.monotonic() + timeout_s
    waiting = {web_port, grpc_port}
    while waiting:
        if proc.poll() is not None:
            lines = [ln for ln in log.read_text(errors="replace").splitlines() if ln.strip()]
            server.stop()
            raise UserError(f"the Rerun web viewer did not start on {bind} (ports {web_port}, {grpc_port}): "
                            f"{lines[-1] if lines else f'exit {proc.returncode}'}")
        if time.monotonic() > deadline:
            server.stop()
            raise UserError(f"the Rerun web viewer did not listen on {bind} within {timeout_s:.0f} s")
        for port in list(waiting):
            try:
                with socket.create_connection((host, port), timeout=0.5):
                    waiting.discard(port)
            except OSError:
                pass
        if waiting:
            time.sleep(0.2)
    time.sleep(0.3)
    if proc.poll() is not None:  # the ports answered, but another process holds one of them
        server.stop()
        raise UserError(f"the Rerun web viewer did not start on {bind}: port {web_port} or {grpc_port} is in use")
    return server
