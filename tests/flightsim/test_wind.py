"""Wind: steady wind drift, a vertical cosine gust on the Mars airplane, seeded turbulence with its warning."""

import math
import warnings

import numpy as np
import pytest

from flightsim.errors import UserError
from flightsim.fdm import EARTH, FDM, MARS, InitialState, SceneFrame
from flightsim.fdm.autopilot import Cruise
from flightsim.fdm.flight import fly
from flightsim.fdm.wind import CosineGust, SteadyWind, Turbulence, WindModel, gust_profile

MARS_FRAME = SceneFrame(MARS, math.radians(18.4), math.radians(77.5), 0.0)
EARTH_FRAME = SceneFrame(EARTH, math.radians(45.0), math.radians(7.0), 0.0)


def _mars_cruise(wind, seconds=70.0):
    fdm = FDM("mars_airplane", MARS_FRAME)
    fdm.initialize(InitialState((0.0, 0.0, 3000.0), heading_rad=0.0, airspeed_m_s=58.0))
    return fly(fdm, [Cruise(seconds, 3000.0, 58.0, 0.0)], wind=wind)


def test_vertical_cosine_gust_moves_the_mars_airplane_and_it_recovers():
    gust = CosineGust(start_s=25.0, magnitude_m_s=5.0, direction_enu=(0.0, 0.0, 1.0), ramp_s=1.0, steady_s=2.0)
    calm = _mars_cruise(None)
    gusty = _mars_cruise(WindModel(gusts=(gust,)))
    t = gusty["time_s"]
    assert np.allclose(t, calm["time_s"])
    dvz = gusty["v_up_m_s"] - calm["v_up_m_s"]
    dq = gusty["q_rad_s"] - calm["q_rad_s"]
    before = t < 25.0
    assert np.max(np.abs(dvz[before])) < 1e-9  # nothing before the gust
    # the updraft lifts the aircraft and, raising the angle of attack by about 5/58 rad, pitches it
    assert np.max(np.abs(dvz)) > 0.8  # measured 1.2 m/s
    assert np.max(np.abs(dq)) > 0.03
    assert np.max(np.abs(gusty["up_m"] - 3000.0)) < 20.0
    assert abs(gusty["up_m"][-1] - 3000.0) < 5.0


def test_gust_profile_is_one_minus_cosine():
    f = gust_profile([0.0, 0.5, 1.0, 2.0, 3.5, 4.0, 5.0], 1.0, 2.0, 1.0)
    assert np.allclose(f, [0.0, 0.5, 1.0, 1.0, 0.5, 0.0, 0.0])


def test_steady_wind_drifts_the_aircraft_in_the_scene_frame():
    fdm = FDM("earth_uav", EARTH_FRAME)
    fdm.initialize(InitialState((0.0, 0.0, 100.0), heading_rad=0.0, airspeed_m_s=18.0))
    log = fly(fdm, [Cruise(40.0, 100.0, 18.0, 0.0)], wind=WindModel(steady=SteadyWind((4.0, 0.0, 0.0))),
              record_every=12)
    late = log["time_s"] > 20.0
    assert np.mean(log["v_east_m_s"][late]) == pytest.approx(4.0, abs=0.3)  # heading held: drift east
    assert np.mean(log["v_north_m_s"][late]) == pytest.approx(np.sqrt(18.0**2 - 16.0), abs=0.6)


def test_turbulence_is_seeded_and_warns_on_mars():
    def run(seed):
        with pytest.warns(UserWarning, match="Earth's boundary-layer"):
            return _mars_cruise(WindModel(turbulence=Turbulence("moderate", seed=seed)), seconds=20.0)

    a, b, c = run(1), run(1), run(2)
    assert np.array_equal(a["q_rad_s"], b["q_rad_s"])
    assert not np.array_equal(a["q_rad_s"], c["q_rad_s"])
    calm = _mars_cruise(None, seconds=20.0)
    assert np.std(a["q_rad_s"] - calm["q_rad_s"]) > 1e-3
    fdm = FDM("earth_uav", EARTH_FRAME)
    fdm.initialize(InitialState((0.0, 0.0, 300.0), airspeed_m_s=18.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fly(fdm, [Cruise(1.0, 300.0, 18.0)], wind=WindModel(turbulence=Turbulence("light", seed=3)))


def test_bad_wind_input_names_the_field():
    with pytest.raises(UserError, match=r"^wind.turbulence.severity:"):
        WindModel(turbulence=Turbulence("hurricane"))
    with pytest.raises(UserError, match=r"^wind.gusts\[0\]"):
        WindModel(gusts=(CosineGust(1.0, 5.0, (0.0, 0.0, 1.0), ramp_s=0.0, steady_s=1.0),))
