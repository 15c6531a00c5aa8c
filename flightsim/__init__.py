"""flightsim: fly a UAV with JSBSim over trimesh terrain and see what an FM-CW radar altimeter with a
receive antenna array measures, frame by frame."""

__version__ = "0.1.0"
