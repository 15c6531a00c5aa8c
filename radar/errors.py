"""Errors the radar package raises for bad configuration, and the one number check they share."""

import math


class ConfigError(ValueError):
    """A parameter that cannot work. The message starts with the field name, then the reason."""


def check_number(name: str, value, *, positive: bool = False, nonneg: bool = False) -> None:
    """Raise ConfigError ``"NAME: must be a finite [positive|non-negative] number, got VALUE"`` unless
    ``value`` is a real number (not a bool) that is finite and, as asked, > 0 or >= 0."""
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if ok and positive:
        ok = value > 0
    if ok and nonneg:
        ok = value >= 0
    if not ok:
        kind = "finite positive" if positive else "finite non-negative" if nonneg else "finite"
        raise ConfigError(f"{name}: must be a {kind} number, got {value!r}")
