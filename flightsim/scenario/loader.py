"""Load a scenario file: TOML, ``--set`` overrides, validation (one-line errors naming file, field, value,
reason), and the resolved scenario written back as TOML."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flightsim.config import apply_overrides, dump_toml, load_toml, validate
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

    def with_overrides(self, overrides: list[str]) -> Scenario:
        data = apply_overrides(self.resolved, overrides)
        return Scenario(validate(ScenarioConfig, data, self.source), self.source, self.base_dir)


def load_scenario(path, overrides: list[str] | None = None) -> Scenario:
    """Read, override and validate a scenario file.

    Parameters
    ----------
    path : str or Path
        The TOML file.
    overrides : list of str, optional
        ``field.path=value`` items applied in order before validation (``--set``).

    Raises
    ------
    UserError
        One line: ``FILE: field.path = value: reason``.
    """
    path = Path(path)
    data = apply_overrides(load_toml(path), overrides)
    return Scenario(validate(ScenarioConfig, data, str(path)), str(path), path.parent)


def scenario_from_dict(data: dict[str, Any], overrides: list[str] | None = None, base_dir: Path | None = None
                       ) -> Scenario:
    """A scenario from plain data (tests, sweeps)."""
    data = apply_overrides(data, overrides)
    return Scenario(validate(ScenarioConfig, data, "<dict>"), "<dict>", Path(base_dir or "."))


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
