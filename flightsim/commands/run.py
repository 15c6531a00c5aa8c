"""``flightsim run SCENARIO --out DIR``: fly a scenario and write telemetry, summary, resolved scenario and
recording."""

from __future__ import annotations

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
    viewer.add_argument("--serve-web", action="store_true", help="also serve the recording to a web viewer (until "
                        "Ctrl-C after the run)")
    p.add_argument("--bind", default=None, metavar="ADDR", help="--serve-web: the address to listen on (default "
                   "127.0.0.1, this machine only; 0.0.0.0 for every interface)")
    p.add_argument("--web-port", type=int, default=9090, metavar="N", help="--serve-web: the web viewer's HTTP "
                   "port (default 9090)")
    p.add_argument("--grpc-port", type=int, default=9876, metavar="N", help="--serve-web: the gRPC server's port "
                   "(default 9876)")
    p.add_argument("--overwrite", action="store_true", help="replace the files of a previous run in DIR")
    p.add_argument("--save-if", action="store_true", help="also write each frame's IF samples (if.zarr) and "
                   "paths (paths.parquet), what flightsim reprocess reads")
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
    from flightsim.errors import UserError
    from flightsim.rundir import RunDirLock, check_out_dir
    from flightsim.runner import Simulation

    if args.bind is not None and not args.serve_web:
        raise UserError("--bind: only with --serve-web")
    if args.serve_web:  # a bad address or port fails before anything is built
        from flightsim.record.web_viewer import check_bind, check_port

        check_bind(args.bind or "127.0.0.1")
        check_port("--web-port", args.web_port)
        check_port("--grpc-port", args.grpc_port)
    scenario = load_from_args(args.scenario, args)
    # a bad --out fails before anything is built, the directory is the run's from now on, and a previous run
    # in it is replaced only when this one starts writing (a scenario that fails to build leaves it whole)
    with RunDirLock(check_out_dir(args.out, args.overwrite)):
        return _run(args, scenario, Simulation)


def _run(args, scenario, Simulation) -> int:

    sim = Simulation(scenario)
    if not args.serve_web:
        return _fly(args, sim, args.connect)
    from flightsim.record.web_viewer import DEFAULT_BIND, serve

    # a Rerun server process of its own, bound to one address, relays the run's recording to the web page
    with serve(None, args.bind or DEFAULT_BIND, args.web_port, args.grpc_port, web_flag="--web-port") as server:
        print(f"flightsim run: {server.describe()}", flush=True)
        rc = _fly(args, sim, server.grpc_url)
        print(f"flightsim run: still serving at {server.page_url}; Ctrl-C stops it", flush=True)
        server.wait()
    return rc


def _fly(args, sim, connect) -> int:
    from flightsim.record.telemetry import units
    from flightsim.sinks.summary import format_files, format_summary

    table, summary = sim.run(args.out, overwrite=True, progress=not args.quiet, spawn=args.spawn,
                             connect_url=connect, save_if=args.save_if)
    print(format_summary(summary, units(table)))
    print(format_files(args.out))
    if args.check and not summary["expect"]["pass"]:
        print(f"flightsim run: check failed for {args.scenario}", file=sys.stderr)
        return 1
    return 0
