"""``flightsim bench [--json] [--quick]``: where each radar frame's time goes, against the goals."""

from __future__ import annotations

import json
import sys

NAME = "bench"
HELP = "measure the pipeline's stages as ratios taken in one run, and check them against the goals"


def add_arguments(p) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quick", action="store_true", help="smaller workloads and fewer repeats (seconds, not minutes)")


def run(args) -> int:
    from flightsim.bench import format_report, run_benchmarks

    result = run_benchmarks(quick=args.quick, progress=lambda name: print(f"bench: {name}", file=sys.stderr))
    print(json.dumps(result, indent=2, default=str) if args.json else format_report(result))
    return 0
