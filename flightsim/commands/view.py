"""``flightsim view RUN_DIR | FILE.rrd [--web [--bind ADDR] [--port N] [--grpc-port N]]``: open the Rerun viewer on
a recording, or serve it to a web browser."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from flightsim.errors import UserError
from flightsim.record.web_viewer import DEFAULT_BIND, DEFAULT_GRPC_PORT, DEFAULT_WEB_PORT

NAME = "view"
HELP = "open the Rerun viewer on a run directory's recording.rrd or on a .rrd file, or serve it to a web browser"


def add_arguments(p) -> None:
    p.add_argument("target", type=Path, help="a run directory or a .rrd file")
    p.add_argument("--web", action="store_true", help="serve the web viewer over HTTP instead of opening the "
                   "native viewer (until Ctrl-C)")
    p.add_argument("--bind", default=None, metavar="ADDR", help=f"--web: the address to listen on (default "
                   f"{DEFAULT_BIND}, this machine only; 0.0.0.0 for every interface)")
    p.add_argument("--port", type=int, default=DEFAULT_WEB_PORT, metavar="N",
                   help=f"--web: the web viewer's HTTP port (default {DEFAULT_WEB_PORT})")
    p.add_argument("--grpc-port", type=int, default=DEFAULT_GRPC_PORT, metavar="N",
                   help=f"--web: the port the recording is served on to the page (default {DEFAULT_GRPC_PORT})")


def run(args) -> int:
    target: Path = args.target
    rrd = target / "recording.rrd" if target.is_dir() else target
    if not rrd.exists():
        raise UserError(f"{rrd}: no such recording")
    if not args.web:
        if args.bind is not None:
            raise UserError("--bind: only with --web")
        # the viewer ships with rerun-sdk; it runs until the user closes it
        return subprocess.call([sys.executable, "-m", "rerun", str(rrd)])
    from flightsim.record.web_viewer import serve

    server = serve(rrd.resolve(), args.bind or DEFAULT_BIND, args.port, args.grpc_port)
    print(f"flightsim view: {server.describe()}; Ctrl-C stops it", flush=True)
    server.wait()
    return 0
