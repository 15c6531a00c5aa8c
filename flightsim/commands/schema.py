"""``flightsim schema``: the JSON schema of scenario files."""

from __future__ import annotations

import json

NAME = "schema"
HELP = "print the JSON schema of scenario files"


def add_arguments(p) -> None:
    from flightsim.commands.run import add_set_argument

    add_set_argument(p)  # accepted on every scenario command; the schema does not depend on values


def run(args) -> int:
    from flightsim.scenario import ScenarioConfig

    print(json.dumps(ScenarioConfig.model_json_schema(), indent=2))
    return 0
