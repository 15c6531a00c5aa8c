"""``flightsim bench [--json] [--quick]``: where each radar frame's time goes, against the goals."""

from __future__ import annotations

import json
import sys

NAME = "bench"
HELP = "measure the pipeline's stages as ratios taken in one run, and check them against the goals"


def add_arguments(p) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quick", action="store_true", help="smaller workloads and fewer repeats (seconds, not minutes)")
    p.add_argument("--scaling", action="store_true",
                   help="also measure how a frame's cost grows with ray count, element count and samples per ramp")


def run(args) -> int:
    from flightsim.bench import format_report, format_scaling, run_benchmarks, scaling_tables

    result = run_benchmarks(quick=args.quick, progress=lambda name: print(f"bench: {name}", file=sys.stderr))
    if args.scaling:
        print("bench: scaling", file=sys.stderr)
        result["scaling"] = scaling_tables(quick=args.quick)
    if args.json:
        print(json.dumps(result, indent=2, default=str))
    else:
        print(format_report(result))
        if args.scaling:
            print(format_scaling(result["scaling"]))
    return 0
