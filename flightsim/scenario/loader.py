"""Load a scenario file: TOML, ``--set`` overrides, validation (one-line errors naming file, field, value,
reason), and the resolved scenario written back as TOML."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flightsim.config import apply_overrides, load_toml, validate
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


def _scalar(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise UserError(f"scenario: cannot write non-finite value {v!r} as TOML")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_scalar(i) for i in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_scalar(i)}" for k, i in v.items()) + "}"
    raise UserError(f"scenario: cannot write {type(v).__name__} as TOML")


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else json.dumps(k)


def _is_table_list(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(i, dict) for i in v)


def dumps_toml(data: dict[str, Any]) -> str:
    """A small TOML writer for plain data (tables, arrays of tables, scalars, arrays)."""
    lines: list[str] = []

    def table(prefix: str, d: dict[str, Any]) -> None:
        simple = [(k, v) for k, v in d.items() if not isinstance(v, dict) and not _is_table_list(v)]
        if prefix and (simple or not d):
            lines.append(f"[{prefix}]")
        for k, v in simple:
            lines.append(f"{_key(k)} = {_scalar(v)}")
        if simple:
            lines.append("")
        for k, v in d.items():
            name = f"{prefix}.{_key(k)}" if prefix else _key(k)
            if isinstance(v, dict):
                table(name, v)
            elif _is_table_list(v):
                for item in v:
                    lines.append(f"[[{name}]]")
                    inner = {ik: iv for ik, iv in item.items()}
                    for ik, iv in inner.items():
                        lines.append(f"{_key(ik)} = {_scalar(iv)}")
                    lines.append("")

    table("", data)
    return "\n".join(lines).rstrip() + "\n"
