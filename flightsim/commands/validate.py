"""``flightsim validate FILE``: check a scenario file (schema, values, and what building it needs)."""

from __future__ import annotations

from pathlib import Path

NAME = "validate"
HELP = "check a scenario file: one line naming the file, field, value and reason on an error"


def add_arguments(p) -> None:
    from flightsim.commands.run import add_set_argument

    p.add_argument("scenario", type=Path, nargs="+", help="scenario TOML file(s)")
    add_set_argument(p)
    p.add_argument("--build", action="store_true", help="also build the scene and the radar (slower)")


def run(args) -> int:
    from flightsim.scenario import load_scenario

    for path in args.scenario:
        sc = load_scenario(path, args.overrides)
        if args.build:
            from flightsim.runner import Simulation

            Simulation(sc)
        print(f"{path}: ok ({sc.config.simulation.name}, hash {sc.hash[:12]})")
    return 0
