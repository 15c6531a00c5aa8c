"""Configuration files: TOML read, ``--set field.path=value`` overrides, pydantic validation with one-line
errors that name the file, the field path, the value and the reason.

Configuration is validated once, here at the boundary; library functions take explicit arguments.
"""

from __future__ import annotations

import copy
import datetime as dt
import json
import math
import re
import tomllib
from pathlib import Path
from typing import Annotated, Any, TypeVar

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, ValidationError

from flightsim.errors import UserError

M = TypeVar("M", bound=BaseModel)


class StrictModel(BaseModel):
    """Base of every configuration table: unknown keys are errors (a typo is an error), values frozen, types
    strict (``"yes"`` is no boolean, ``true`` no integer, ``"1024"`` no number; an integer is a float), and no
    infinity or NaN."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


def _array_as_tuple(value: Any) -> Any:
    """A TOML array given for a fixed-length vector (strict validation takes only tuples)."""
    return tuple(value) if isinstance(value, list) else value


def vector(*items: Any) -> Any:
    """A fixed-length vector field read from a TOML array, e.g. ``vector(float, float, float)``; its items keep
    the strict types."""
    return Annotated[tuple[items], BeforeValidator(_array_as_tuple)]


def load_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file; a missing file or a syntax error is a one-line :class:`UserError`."""
    path = Path(path)
    if path.exists() and not path.is_file():  # a directory, a device (/dev/urandom), a pipe
        raise UserError(f"{path}: not a regular file")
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
            if not isinstance(node, dict | list):
                where = ".".join(map(str, path[:i])) or "(top level)"
                raise UserError(f"--set {text}: {where} is {_shown(node)}, not a table")
            if isinstance(node, list):
                if not isinstance(part, int) or part >= len(node):
                    raise UserError(f"--set {text}: {'.'.join(map(str, path[: i + 1]))} is not an item of the list")
                node = node[part]
                continue
            if part not in node:
                node[part] = [] if isinstance(nxt, int) else {}
            elif not isinstance(node[part], dict | list):
                where = ".".join(map(str, path[: i + 1]))
                raise UserError(f"--set {text}: {where} is {_shown(node[part])}, not a table")
            node = node[part]
        last = path[-1]
        if isinstance(node, list):
            if not isinstance(last, int) or last >= len(node):
                raise UserError(f"--set {text}: index {last} is outside the list")
            node[last] = value
        elif not isinstance(node, dict):  # pragma: no cover - descending refuses scalars
            raise UserError(f"--set {text}: {'.'.join(map(str, path[:-1]))} is not a table")
        else:
            node[last] = value
    return out


def _shown(value: Any) -> str:
    try:
        return toml_literal(value)
    except UserError:
        return repr(value)


def _data_path(loc: tuple, data: Any) -> str:
    """The field path of an error's ``loc`` in the data: the keys and indices it has (and a missing key at
    its end), without the names pydantic adds for a union's member (``flat``, ``constrained-float``)."""
    parts, node = [], data
    for i, part in enumerate(loc):
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list | tuple) and isinstance(part, int) and 0 <= part < len(node):
            node = node[part]
        elif isinstance(node, dict) and i == len(loc) - 1:
            node = None  # a missing key
        else:
            continue
        parts.append(str(part))
    return ".".join(parts)


def format_validation_error(err: ValidationError, source: str, data: Any = None) -> str:
    """The first error as ``source: field.path = value: reason`` (+ how many more)."""
    errors = err.errors(include_url=False)
    first = errors[0]
    loc = (_data_path(first["loc"], data) if data is not None else "") or ".".join(str(p) for p in first["loc"])
    loc = loc or "(top level)"
    msg = first["msg"]
    if first["type"] == "extra_forbidden":
        msg = "unknown field (a typo?)"
    elif first["type"] == "missing":
        msg = "required field is missing"
    elif first["type"] == "value_error":
        msg = msg.removeprefix("Value error, ")
    value = first.get("input")
    shown = "" if first["type"] in ("missing",) or isinstance(value, dict) else f" = {_shown(value)}"
    more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
    return f"{source}: {loc}{shown}: {msg}{more}"


def validate(model: type[M], data: dict[str, Any], source: str) -> M:
    """Validate ``data`` as ``model``; errors become one-line :class:`UserError`."""
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise UserError(format_validation_error(err, source, data)) from None


# --- writing TOML (the standard library reads it only) ---------------------------------------------------
def toml_literal(value: Any) -> str:
    """A Python scalar or list as a TOML value (what ``--set field=VALUE`` reads back)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        text = repr(v)
        return text if any(c in text for c in ".en") else text + ".0"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, dt.date | dt.time):  # TOML's dates and times (datetime is a date)
        return value.isoformat()
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_literal(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {toml_literal(v)}" for k, v in value.items()) + " }"
    raise UserError(f"{value!r}: cannot be written as a TOML value")


def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def dump_toml(data: dict[str, Any]) -> str:
    """A nested dict as TOML text: tables, arrays of tables and inline values (``None`` is left out)."""
    lines: list[str] = []

    def is_table_array(v: Any) -> bool:
        return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)

    def table(d: dict[str, Any], prefix: str) -> None:
        for k, v in d.items():
            if v is not None and not isinstance(v, dict) and not is_table_array(v):
                lines.append(f"{_toml_key(k)} = {toml_literal(v)}")
        for k, v in d.items():
            if isinstance(v, dict):
                name = prefix + _toml_key(k)
                lines.extend(["", f"[{name}]"])
                table(v, name + ".")
        for k, v in d.items():
            if is_table_array(v):
                name = prefix + _toml_key(k)
                for item in v:
                    lines.extend(["", f"[[{name}]]"])
                    table(item, name + ".")

    table(data, "")
    return "\n".join(lines).lstrip("\n") + "\n"
