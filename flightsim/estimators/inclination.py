"""The ground's inclination under the array (``processing.inclination``): the plane fitted to the directions of
the leading edge's return (radar.imaging.ground_inclination), beside the slope of the facet straight below."""

from __future__ import annotations

import math

import numpy as np

from flightsim.estimators.base import Estimator, Output
from radar.errors import ConfigError
from radar.imaging import ground_inclination

_DOWN = np.array([[0.0, 0.0, -1.0]])


class Inclination(Estimator):
    """``ground_slope_deg`` (NaN without an array, or when the frame has no strong return to fit) and its truth
    ``ground_slope_true_deg``, the slope of the surface the vertical through the antenna meets first."""

    name = "inclination"
    flag = "inclination"
    outputs = (
        Output("ground_slope_deg", "deg", "ground inclination under the array (estimate)"),
        Output("ground_slope_true_deg", "deg", "inclination of the surface straight below"),
    )

    def measure(self, inputs) -> dict:
        s = self.setup
        hit = s.caster.cast(inputs.antenna_m[None], _DOWN)
        n_true = np.asarray(hit.normal, float)[0]
        row = {"ground_slope_true_deg": math.degrees(math.acos(min(1.0, abs(float(n_true[2])))))
               if np.isfinite(hit.distance[0]) else math.nan, "ground_slope_deg": math.nan}
        if s.array is not None:
            try:
                fit = ground_inclination(inputs.earlier["array"].products["array_cube"], s.array,
                                         rotation=inputs.r_radar_est, position_m=inputs.antenna_m)
                row["ground_slope_deg"] = math.degrees(fit.slope_rad)
            except ConfigError:  # no strong return to take the inclination from: no estimate this frame
                pass
        return row
