"""``flightsim view RUN_DIR | FILE.rrd``: open the Rerun viewer on a recording."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from flightsim.errors import UserError

NAME = "view"
HELP = "open the Rerun viewer on a run directory's recording.rrd or on a .rrd file"


def add_arguments(p) -> None:
    p.add_argument("target", type=Path, help="a run directory or a .rrd file")


def run(args) -> int:
    target: Path = args.target
    rrd = target / "recording.rrd" if target.is_dir() else target
    if not rrd.exists():
        raise UserError(f"{rrd}: no such recording")
    # the viewer ships with rerun-sdk; it runs until the user closes it
    return subprocess.call([sys.executable, "-m", "rerun", str(rrd)])
