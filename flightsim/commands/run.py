"""``flightsim run SCENARIO --out DIR``: fly a scenario and write telemetry, summary, resolved scenario and
recording."""

from __future__ import annotations

import json
import sys
from pathlib import Path

NAME = "run"
HELP = "run a scenario: telemetry.parquet, summary.json, scenario.resolved.toml and recording.rrd in DIR"


def add_set_argument(p) -> None:
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="FIELD.PATH=VALUE",
                   help="override a scenario field (repeatable), e.g. --set simulation.seed=3")


def add_scenario_arguments(p) -> None:
    """What ``run`` and ``validate`` both read a scenario with: the same overrides, the same checks."""
    p.add_argument("--seed", type=int, help="override simulation.seed")
    p.add_argument("--duration", type=float, metavar="S", help="override simulation.duration_s")
    add_set_argument(p)
    p.add_argument("--allow-outside-paths", action="store_true",
                   help="let the scenario read files outside its folder (absolute paths, or .. out of it)")


def load_from_args(path, args):
    """The scenario ``path`` with the command line's overrides, checked (flightsim.scenario.load_scenario)."""
    from flightsim.errors import UserError
    from flightsim.scenario import load_scenario

    if args.seed is not None and args.seed < 0:
        raise UserError(f"--seed {args.seed}: must be >= 0")
    return load_scenario(path, scenario_overrides(args), allow_outside_paths=args.allow_outside_paths)


def add_arguments(p) -> None:
    p.add_argument("scenario", type=Path, help="scenario TOML file")
    p.add_argument("--out", type=Path, required=True, help="run directory (must be empty unless --overwrite)")
    add_scenario_arguments(p)
    viewer = p.add_mutually_exclusive_group()
    viewer.add_argument("--spawn", action="store_true", help="also stream to a newly started Rerun viewer")
    viewer.add_argument("--connect", nargs="?", const="", default=None, metavar="URL",
                        help="also stream to a running Rerun viewer (default URL when none is given)")
    viewer.add_argument("--serve-web", action="store_true", help="also serve the recording to a web viewer")
    p.add_argument("--web-port", type=int, default=9090, metavar="N", help="--serve-web: the web viewer's HTTP "
                   "port (default 9090)")
    p.add_argument("--grpc-port", type=int, default=9876, metavar="N", help="--serve-web: the gRPC server's port "
                   "(default 9876)")
    p.add_argument("--overwrite", action="store_true", help="replace the files of a previous run in DIR")
    p.add_argument("--check", action="store_true", help="exit 1 when an [expect] bound misses")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def scenario_overrides(args) -> list[str]:
    extra = list(getattr(args, "overrides", []) or [])
    if getattr(args, "seed", None) is not None:
        extra.append(f"simulation.seed={int(args.seed)}")
    if getattr(args, "duration", None) is not None:
        extra.append(f"simulation.duration_s={float(args.duration)!r}")
    return extra


def run(args) -> int:
    from flightsim.rundir import RunDirLock, check_out_dir
    from flightsim.runner import Simulation

    scenario = load_from_args(args.scenario, args)
    # a bad --out fails before anything is built, the directory is the run's from now on, and a previous run
    # in it is replaced only when this one starts writing (a scenario that fails to build leaves it whole)
    with RunDirLock(check_out_dir(args.out, args.overwrite)):
        return _run(args, scenario, Simulation)


def _run(args, scenario, Simulation) -> int:
    from flightsim.errors import UserError

    sim = Simulation(scenario)
    connect = args.connect
    if args.serve_web:
        import rerun as rr

        # a stream of its own holds the gRPC server (the global stream is disabled until rr.init); the
        # run's recording streams to it like to any viewer, and the web viewer reads from it
        for flag, port in (("--web-port", args.web_port), ("--grpc-port", args.grpc_port)):
            if not 0 < port < 65536:
                raise UserError(f"{flag} {port}: must be a TCP port, 1-65535")
        server = rr.RecordingStream("flightsim-server")
        connect = server.serve_grpc(grpc_port=args.grpc_port)
        rr.serve_web_viewer(web_port=args.web_port, connect_to=connect, open_browser=False)
    _, summary = sim.run(args.out, overwrite=True, progress=not args.quiet, spawn=args.spawn,
                         connect_url=connect)
    expect = summary["expect"]
    short = {"frames": summary["frames"], "sim_time_s": round(summary["sim_time_s"], 3),
             "end_reason": summary["end_reason"], "realtime_factor": summary.get("realtime_factor"),
             "rmse": {k: v["rmse"] for k, v in summary["rmse"].items()}, "expect_pass": expect["pass"]}
    fe = summary.get("false_estimates")
    if fe is not None:
        short["false_estimates"] = {k: fe[k] for k in ("count", "frames", "rate", "tolerance_m",
                                                       "closed_form_probability")}
    print(json.dumps(short, indent=2))
    for b in expect["bounds"] + expect["events"]:
        print(f"  {'PASS' if b['pass'] else 'FAIL'}  {b['bound']}  (value {b['value']})")
    if expect["baseline"] is not None:
        base = expect["baseline"]
        verdict = "fails, as it must" if base["fails"] else "PASSES: the bounds prove nothing"
        print(f"  baseline {base['name']}: {verdict}")
        for b in base["bounds"]:
            print(f"    {'pass' if b['pass'] else 'fail'}  {b['bound']}  (value {b['value']})")
    if args.serve_web:
        import time
        from urllib.parse import quote

        page = f"http://127.0.0.1:{args.web_port}/?url={quote(connect, safe='')}"
        print(f"flightsim run: the web viewer is served at {page} (the recording at {connect}); Ctrl-C stops it",
              file=sys.stderr)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    if args.check and not expect["pass"]:
        print(f"flightsim run: check failed for {args.scenario}", file=sys.stderr)
        return 1
    return 0
