"""The shipped scenario and sweep files, wherever flightsim runs from: ``flightsim/data/scenarios`` inside an
installed package (setup.py's build step copies ``scenarios/`` there; found through importlib.resources), else
the checkout's ``scenarios/`` beside the package (a source tree or an editable install)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def scenarios_dir() -> Path:
    """The directory of the shipped scenarios (``sweeps/`` in it holds the shipped sweeps)."""
    installed = resources.files("flightsim") / "data" / "scenarios"
    if isinstance(installed, Path) and installed.is_dir():
        return installed
    checkout = Path(__file__).resolve().parents[1] / "scenarios"
    if checkout.is_dir():
        return checkout
    raise FileNotFoundError("the shipped scenarios are neither installed with the package (flightsim/data/"
                            "scenarios) nor beside it (scenarios/): reinstall flightsim")


def scenario(name: str) -> Path:
    """A shipped scenario file by name (``earth_landing_urban.toml``, or ``sweeps/pitch_doppler.toml``)."""
    path = scenarios_dir() / name
    if not path.is_file():
        raise FileNotFoundError(f"{name}: not a shipped scenario (in {scenarios_dir()})")
    return path
