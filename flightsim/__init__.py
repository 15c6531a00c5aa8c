"""flightsim: fly a UAV with JSBSim over trimesh terrain and see what an FM-CW radar altimeter with a
receive antenna array measures, frame by frame.

``flightsim.load_scenario(path, overrides=None)`` reads a scenario file; ``flightsim.Simulation(scenario)``
runs it (``.frames()``, ``.run(out_dir)``).
"""

__version__ = "0.1.0"
__all__ = ["Simulation", "__version__", "load_scenario"]


def __getattr__(name: str):
    if name == "load_scenario":
        from flightsim.scenario import load_scenario

        return load_scenario
    if name == "Simulation":
        from flightsim.runner import Simulation

        return Simulation
    raise AttributeError(f"module 'flightsim' has no attribute {name!r}")
