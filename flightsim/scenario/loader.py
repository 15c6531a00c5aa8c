"""Load a scenario file: TOML, ``--set`` overrides, validation (one-line errors naming file, field, value,
reason), and the resolved scenario written back as TOML."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flightsim.config import apply_overrides, dump_toml, load_toml, validate
from flightsim.errors import UserError
from flightsim.scenario.schema import ScenarioConfig


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    Attributes
    ----------
    config : ScenarioConfig
    source : str
        Where it came from (a file path, or ``"<dict>"``).
    base_dir : Path
        Directory relative file names in the scenario (trajectory, mesh files) are resolved against.
    """

    config: ScenarioConfig
    source: str
    base_dir: Path

    @property
    def resolved(self) -> dict[str, Any]:
        """The scenario after defaults and overrides, as plain data (None fields left out)."""
        return _drop_none(self.config.model_dump(mode="json"))

    @property
    def hash(self) -> str:
        """SHA-256 of the resolved scenario (canonical JSON)."""
        return hashlib.sha256(json.dumps(self.resolved, sort_keys=True).encode()).hexdigest()

    def to_toml(self) -> str:
        return dumps_toml(self.resolved)

    def with_overrides(self, overrides: list[str], *, allow_outside_paths: bool = True) -> Scenario:
        data = apply_overrides(self.resolved, overrides)
        return _checked(Scenario(validate(ScenarioConfig, data, self.source), self.source, self.base_dir),
                        allow_outside_paths)


def _checked(scenario: Scenario, allow_outside_paths: bool) -> Scenario:
    from flightsim.scenario.checks import check_scenario

    check_scenario(scenario, allow_outside_paths=allow_outside_paths)
    return scenario


def load_scenario(path, overrides: list[str] | None = None, *, allow_outside_paths: bool = True) -> Scenario:
    """Read, override and validate a scenario file.

    Parameters
    ----------
    path : str or Path
        The TOML file.
    overrides : list of str, optional
        ``field.path=value`` items applied in order before validation (``--set``).
    allow_outside_paths : bool
        Whether the files the scenario names may lie outside its folder (absolute paths, ``..``); the command
        line passes its ``--allow-outside-paths``, false by default.

    Besides the schema, every name is resolved and every referenced file opened, the radar built and the run's
    memory estimated (flightsim.scenario.checks): what a run would refuse is refused here.

    Raises
    ------
    UserError
        One line: ``FILE: field.path = value: reason``.
    """
    path = Path(path)
    data = apply_overrides(load_toml(path), overrides)
    return _checked(Scenario(validate(ScenarioConfig, data, str(path)), str(path), path.parent), allow_outside_paths)


def scenario_from_dict(data: dict[str, Any], overrides: list[str] | None = None, base_dir: Path | None = None,
                       *, allow_outside_paths: bool = True) -> Scenario:
    """A scenario from plain data (tests, sweeps), checked as :func:`load_scenario` checks a file."""
    if not isinstance(data, dict):
        raise UserError(f"<dict>: a scenario is a table, got {type(data).__name__}")
    data = apply_overrides(data, overrides)
    return _checked(Scenario(validate(ScenarioConfig, data, "<dict>"), "<dict>", Path(base_dir or ".")),
                    allow_outside_paths)


# ------------------------------------------------------------------------------------------------ TOML
def _drop_none(x):
    if isinstance(x, dict):
        return {k: _drop_none(v) for k, v in x.items() if v is not None}
    if isinstance(x, list | tuple):
        return [_drop_none(v) for v in x]
    return x


def dumps_toml(data: dict[str, Any]) -> str:
    """The scenario as TOML text (``None`` values are left out)."""
    return dump_toml(_drop_none(data))
