"""Flight dynamics: JSBSim flies the aircraft of every scenario, on Earth or on Mars, over the scene.

- :class:`FDM` wraps JSBSim (all unit and frame conversion), :class:`InitialState` and :class:`FlightState`
  are its scene-frame input and output, :class:`DivergedError` stops a run that blew up;
- :mod:`flightsim.fdm.autopilot` holds the plan segments and autopilots, :func:`fly` flies a plan;
- :mod:`flightsim.fdm.wind`: steady wind, cosine gusts, MIL-F-8785C turbulence;
- :mod:`flightsim.fdm.trajectory`: kinematic mode (recorded trajectories);
"""

from flightsim.fdm.aircraft import AIRCRAFT, AircraftSpec, aircraft_spec
from flightsim.fdm.autopilot import (
    Approach,
    BankStep,
    Climb,
    Cruise,
    Glide,
    Hover,
    PitchStep,
    Translate,
    VerticalDescent,
    truth_agl,
    truth_altitude,
)
from flightsim.fdm.flight import LOG_COLUMNS, FlightLog, fly
from flightsim.fdm.jsbsim_fdm import FDM, DivergedError, FlightState, InitialState, data_root, flat_terrain
from flightsim.fdm.planet import EARTH, MARS, Planet, SceneFrame
from flightsim.fdm.trajectory import KinematicFlight, Trajectory, read_trajectory_csv, write_trajectory_csv
from flightsim.fdm.wind import CosineGust, SteadyWind, Turbulence, WindModel

__all__ = [
    "AIRCRAFT",
    "EARTH",
    "FDM",
    "LOG_COLUMNS",
    "MARS",
    "AircraftSpec",
    "Approach",
    "BankStep",
    "Climb",
    "CosineGust",
    "Cruise",
    "DivergedError",
    "FlightLog",
    "FlightState",
    "Glide",
    "Hover",
    "InitialState",
    "KinematicFlight",
    "PitchStep",
    "Planet",
    "SceneFrame",
    "SteadyWind",
    "Trajectory",
    "Translate",
    "Turbulence",
    "VerticalDescent",
    "WindModel",
    "aircraft_spec",
    "data_root",
    "flat_terrain",
    "fly",
    "read_trajectory_csv",
    "truth_agl",
    "truth_altitude",
    "write_trajectory_csv",
]
