"""Obstacle warnings and the terrain map: the array's discrete returns of the frame (radar.imaging.discrete_returns),
each placed in the scene and classed ground or obstacle, every ``processing.obstacles_every_n_frames`` frames."""

from __future__ import annotations

from flightsim.estimators.base import Estimator, Measurement, count
from radar.imaging import discrete_returns


class Obstacles(Estimator):
    """``n_obstacles``: the returns the array classes as obstacles (0 without an array, with
    ``processing.obstacles`` off, or between the frames it runs on); their scene points and the ground's go to
    the recording (``obstacles``, ``terrain_map``)."""

    name = "obstacles"
    outputs = (count("n_obstacles", "obstacles the array reports"),)

    def measure(self, inputs):
        s, p = self.setup, self.setup.processing
        array = inputs.earlier["array"].products
        if s.array is None or not p.obstacles or inputs.index % p.obstacles_every_n_frames:
            return {"n_obstacles": 0}
        est = array["array_estimate"]
        ok = inputs.earlier["array"].row["agl_array_valid"]
        dr = discrete_returns(array["array_cube"], s.array, rotation=inputs.r_radar_est,
                              altitude_m=est.altitude_m if ok else None, position_m=inputs.antenna_m,
                              max_returns=p.max_obstacles, near_field=p.obstacles_near_field)
        obst = dr.target_class == 1
        return Measurement({"n_obstacles": int(obst.sum())},
                           {"obstacles": dr.point_scene[obst], "terrain_map": dr.point_scene[~obst]})
