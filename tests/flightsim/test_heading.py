"""The initial heading is honoured at any airspeed: a multirotor at rest keeps the yaw it is given."""

from __future__ import annotations

import math

import pytest

from flightsim.fdm import EARTH, FDM, InitialState, SceneFrame
from flightsim.runner import Simulation
from flightsim.scenario import scenario_from_dict

from .test_runner import hover_data

FRAME = SceneFrame(EARTH, math.radians(45.0), math.radians(7.0), 0.0)


@pytest.mark.parametrize("airspeed_m_s", [0.0, 5.0])
def test_the_quad_starts_on_its_heading_at_rest_and_moving(airspeed_m_s):
    fdm = FDM("earth_quad", FRAME)
    s = fdm.initialize(InitialState((0.0, 0.0, 50.0), heading_rad=math.radians(45.0), airspeed_m_s=airspeed_m_s))
    assert math.degrees(s.yaw_rad) == pytest.approx(45.0, abs=1e-6)


def test_a_scenario_heading_is_the_first_frames_yaw():
    data = hover_data(duration_s=0.1)
    data["aircraft"]["initial"]["heading_deg"] = 45.0
    frame = next(iter(Simulation(scenario_from_dict(data)).frames()))
    assert math.degrees(frame.estimates["yaw_rad"]) == pytest.approx(45.0, abs=0.01)
