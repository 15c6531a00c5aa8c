"""Errors the terrain package raises for bad input."""


class TerrainError(ValueError):
    """Bad terrain input: a missing or corrupt file, non-finite heights, an empty mesh, a bad parameter.
    The message names the file or field, then the reason."""
