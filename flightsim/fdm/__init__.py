"""Flight dynamics: JSBSim flies the aircraft of every scenario, on Earth or on Mars, over the scene."""

from flightsim.fdm.aircraft import AIRCRAFT, AircraftSpec, aircraft_spec
from flightsim.fdm.bench import benchmark_fdm
from flightsim.fdm.jsbsim_fdm import FDM, DivergedError, FlightState, InitialState, data_root, flat_terrain
from flightsim.fdm.planet import EARTH, MARS, Planet, SceneFrame

__all__ = [
    "AIRCRAFT",
    "EARTH",
    "FDM",
    "MARS",
    "AircraftSpec",
    "DivergedError",
    "FlightState",
    "InitialState",
    "Planet",
    "SceneFrame",
    "aircraft_spec",
    "benchmark_fdm",
    "data_root",
    "flat_terrain",
]
