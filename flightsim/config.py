"""Configuration files: TOML read, ``--set field.path=value`` overrides, pydantic validation with one-line
errors that name the file, the field path, the value and the reason.

Configuration is validated once, here at the boundary; library functions take explicit arguments.
"""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

from flightsim.errors import UserError

M = TypeVar("M", bound=BaseModel)


class StrictModel(BaseModel):
    """Base of every configuration table: unknown keys are errors (a typo is an error), values frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True)


def load_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file; a missing file or a syntax error is a one-line :class:`UserError`."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise UserError(f"{path}: no such file") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as err:
        raise UserError(f"{path}: cannot be read ({type(err).__name__})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise UserError(f"{path}: not valid TOML ({err})") from None


def parse_override(text: str) -> tuple[list[str | int], Any]:
    """``"a.b.0.c=value"`` -> (["a", "b", 0, "c"], value). The value is read as a TOML value (numbers,
    booleans, strings in quotes, arrays, inline tables); anything else is taken as a bare string."""
    if "=" not in text:
        raise UserError(f"--set {text}: expected field.path=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise UserError(f"--set {text}: empty field name in {key!r}")
    path: list[str | int] = [int(p) if p.isdigit() else p for p in key.split(".")]
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return path, value


def apply_overrides(data: dict[str, Any], overrides: list[str] | None) -> dict[str, Any]:
    """A copy of ``data`` with each ``field.path=value`` applied in order (tables are created as needed;
    list items are addressed by index)."""
    out = copy.deepcopy(data)
    for text in overrides or ():
        path, value = parse_override(text)
        node: Any = out
        for i, part in enumerate(path[:-1]):
            nxt = path[i + 1]
            if isinstance(node, list):
                if not isinstance(part, int) or part >= len(node):
                    raise UserError(f"--set {text}: {'.'.join(map(str, path[: i + 1]))} is not an item of the list")
                node = node[part]
                continue
            if part not in node or not isinstance(node[part], dict | list):
                node[part] = [] if isinstance(nxt, int) else {}
            node = node[part]
        last = path[-1]
        if isinstance(node, list):
            if not isinstance(last, int) or last >= len(node):
                raise UserError(f"--set {text}: index {last} is outside the list")
            node[last] = value
        else:
            node[last] = value
    return out


def format_validation_error(err: ValidationError, source: str) -> str:
    """The first error as ``source: field.path = value: reason`` (+ how many more)."""
    errors = err.errors(include_url=False)
    first = errors[0]
    loc = ".".join(str(p) for p in first["loc"]) or "(top level)"
    msg = first["msg"]
    if first["type"] == "extra_forbidden":
        msg = "unknown field (a typo?)"
    elif first["type"] == "missing":
        msg = "required field is missing"
    value = first.get("input")
    shown = "" if first["type"] in ("missing",) or isinstance(value, dict) else f" = {value!r}"
    more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
    return f"{source}: {loc}{shown}: {msg}{more}"


def validate(model: type[M], data: dict[str, Any], source: str) -> M:
    """Validate ``data`` as ``model``; errors become one-line :class:`UserError`."""
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise UserError(format_validation_error(err, source)) from None
