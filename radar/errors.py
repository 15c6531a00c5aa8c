"""Errors the radar package raises for bad configuration."""


class ConfigError(ValueError):
    """A parameter that cannot work. The message starts with the field name, then the reason."""
