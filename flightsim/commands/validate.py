"""``flightsim validate FILE``: check a scenario file as ``flightsim run`` reads it (the same overrides and checks:
schema, values, every name and referenced file, the radar, the ``[expect]`` columns, the memory), without
building the scene unless ``--build``."""

from __future__ import annotations

from pathlib import Path

NAME = "validate"
HELP = ("check a scenario file: one line naming the file, field, value and reason on an error, and a warning "
        "when the planned track leaves a finite scene")


def add_arguments(p) -> None:
    from flightsim.commands.run import add_scenario_arguments

    p.add_argument("scenario", type=Path, nargs="+", help="scenario TOML file(s)")
    add_scenario_arguments(p)
    p.add_argument("--build", action="store_true", help="also build the scene and the radar (slower)")


def run(args) -> int:
    import sys

    from flightsim.commands.run import load_from_args
    from flightsim.planned_track import track_leaves_terrain

    for path in args.scenario:
        sc = load_from_args(path, args)
        scene = None
        if args.build:
            from flightsim.runner import Simulation

            scene = Simulation(sc).scene
        off = track_leaves_terrain(sc.config, scene, sc.base_dir)
        if off is not None:
            t, e, n = off
            print(f"{path}: warning: the planned track leaves the terrain at t = {t:.0f} s, ({e:.0f}, {n:.0f}) m "
                  "(a run ends there with end_reason left_terrain)", file=sys.stderr)
        print(f"{path}: ok ({sc.config.simulation.name}, hash {sc.hash[:12]})")
    return 0
