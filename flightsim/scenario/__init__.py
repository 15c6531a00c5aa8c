"""Scenario files: the schema (:mod:`flightsim.scenario.schema`) and the loader
(:func:`load_scenario`)."""

from flightsim.scenario.loader import Scenario, dumps_toml, load_scenario, scenario_from_dict
from flightsim.scenario.schema import SCHEMA_VERSION, ScenarioConfig

__all__ = ["SCHEMA_VERSION", "Scenario", "ScenarioConfig", "dumps_toml", "load_scenario", "scenario_from_dict"]
