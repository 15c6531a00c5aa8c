"""Mars: gravity of the shipped planet file, the atmosphere the airframe flies in, the Mars airplane's cruise."""

import math

import numpy as np
import pytest

from flightsim.fdm import FDM, MARS, InitialState, SceneFrame
from flightsim.fdm.autopilot import Cruise, Glide
from flightsim.fdm.flight import fly
from flightsim.fdm.jsbsim_fdm import FT_M, LBF_N
from flightsim.fdm.planet import (
    centrifugal_m_s2,
    co2_viscosity_pa_s,
    effective_gravity_m_s2,
    j2_gravity_m_s2,
    mars_glenn_atmosphere,
    speed_of_sound_m_s,
)

LAT = math.radians(18.4)  # reference latitude of the Mars scenes in these tests (Jezero crater)
FRAME = SceneFrame(MARS, LAT, math.radians(77.5), 0.0)


@pytest.mark.parametrize("lat_deg", [0.0, 18.4, 60.0])
def test_mars_gravity_matches_j2_formula(lat_deg):
    frame = SceneFrame(MARS, math.radians(lat_deg), 0.3, 0.0)
    fdm = FDM("mars_airplane", frame)
    fdm.initialize(InitialState((0.0, 0.0, 100.0), airspeed_m_s=58.0))
    g = fdm.gravity_m_s2()
    expected = j2_gravity_m_s2(MARS, math.radians(lat_deg), 100.0)
    assert abs(g / expected - 1.0) < 2e-3
    # what a plumb line feels, with the centrifugal term: stated range of the issue
    g_eff = effective_gravity_m_s2(MARS, math.radians(lat_deg), 100.0)
    assert 3.70 <= g_eff <= 3.74
    assert centrifugal_m_s2(MARS, math.radians(lat_deg), 0.0) == pytest.approx(
        7.0882181e-5**2 * 3396.2e3 * math.cos(math.radians(lat_deg)), rel=5e-3
    , abs=0)


def test_mars_gravity_value_at_reference_latitude():
    # GM/r^2 (1 + 1.5 J2 (a/r)^2 (1 - 3 sin^2 phi)) at 18.4 N: 3.725 m/s^2; minus 0.016 centrifugal: 3.709
    assert j2_gravity_m_s2(MARS, LAT, 0.0) == pytest.approx(3.725, abs=2e-3)
    assert effective_gravity_m_s2(MARS, LAT, 0.0) == pytest.approx(3.709, abs=2e-3)


@pytest.mark.parametrize("h_m", [0.0, 3000.0, 10000.0])
def test_mars_atmosphere_within_3_percent_of_glenn(h_m):
    fdm = FDM("mars_airplane", FRAME)
    fdm.initialize(InitialState((0.0, 0.0, h_m + 1.0), airspeed_m_s=60.0))
    fdm.step()
    s = fdm.state()
    t_ref, p_ref, rho_ref = (float(x) for x in mars_glenn_atmosphere(s.position_enu_m[2]))
    assert abs(s.temperature_k / t_ref - 1) < 0.03
    assert abs(s.pressure_pa / p_ref - 1) < 0.03
    assert abs(s.density_kg_m3 / rho_ref - 1) < 0.03
    # the density the aerodynamics actually use: qbar_eff / (V^2 / 2)
    qbar_eff_pa = fdm["aero/qbar-eff-psf"] * LBF_N / FT_M**2
    rho_aero = qbar_eff_pa / (0.5 * s.airspeed_m_s**2)
    assert abs(rho_aero / rho_ref - 1) < 0.03
    # JSBSim 1.3.3's own FGMars: close at 0 and 3 km, 8 % low in pressure and density at 10 km
    t_j, p_j, rho_j = fdm.jsbsim_atmosphere()
    assert abs(t_j / t_ref - 1) < 0.03
    if h_m <= 3000.0:
        assert abs(p_j / p_ref - 1) < 0.03 and abs(rho_j / rho_ref - 1) < 0.03
    else:
        assert -0.10 < p_j / p_ref - 1 < -0.06


def test_mars_airplane_holds_3_km_for_120_s():
    fdm = FDM("mars_airplane", FRAME)
    fdm.initialize(InitialState((0.0, 0.0, 3000.0), heading_rad=math.pi / 2, airspeed_m_s=58.0))
    log = fly(fdm, [Cruise(20.0, 3000.0, 58.0, math.pi / 2), Cruise(120.0, 3000.0, 58.0, math.pi / 2)],
              record_every=12)
    hold = log["segment"] == 1
    up, v = log["up_m"][hold], log["airspeed_m_s"][hold]
    assert log["time_s"][hold][-1] - log["time_s"][hold][0] >= 119.0
    assert np.max(np.abs(up - 3000.0)) < 20.0
    assert np.max(np.abs(v / 58.0 - 1.0)) < 0.05
    # trimmed lift coefficient from JSBSim's wind-axis force at the end of the hold
    s = fdm.state()
    lift_n = abs(fdm["forces/fwz-aero-lbs"]) * LBF_N  # wind-axis z force: the lift
    cl = lift_n / (s.qbar_pa * 1.0)
    assert 0.6 < cl <= 1.2
    assert cl == pytest.approx(4.2 * 3.71 / s.qbar_pa, rel=0.05, abs=0)
    # Mach with the Mars speed of sound (JSBSim's atmosphere/a-fps stays at Earth's 340 m/s)
    a_mars = float(speed_of_sound_m_s(MARS, s.temperature_k))
    assert 235.0 < a_mars < 245.0
    assert s.mach == pytest.approx(s.airspeed_m_s / a_mars, rel=1e-9, abs=0)
    assert s.mach < 0.7
    assert fdm["velocities/mach"] < 0.8 * s.mach
    # Reynolds number on the 0.417 m chord: about 2.3e4
    re = s.density_kg_m3 * s.airspeed_m_s * 0.417 / float(co2_viscosity_pa_s(s.temperature_k))
    assert 1.5e4 < re < 3.5e4


def test_mars_glider_glides_at_its_polar_sink_rate():
    fdm = FDM("mars_glider", FRAME)
    fdm.initialize(InitialState((0.0, 0.0, 3000.0), airspeed_m_s=56.0, flight_path_rad=-0.1))
    log = fly(fdm, [Glide(60.0, 56.0, 0.0)], record_every=12)
    late = log["time_s"] > 40.0
    v = np.mean(log["airspeed_m_s"][late])
    assert v == pytest.approx(56.0, rel=0.02, abs=0)
    sink = -np.mean(log["v_up_m_s"][late])
    # polar CD = 0.035 + 0.069 CL^2 at the glide's CL (about 0.75): L/D about 10, sink = V / (L/D)
    qbar = np.mean(log["qbar_pa"][late])
    cl = 4.0 * 3.71 / qbar
    ld = cl / (0.035 + 0.069 * cl**2)
    assert 8.0 < ld < 12.0
    assert sink == pytest.approx(v / ld, rel=0.08, abs=0)


@pytest.mark.parametrize(("h_m", "v_m_s"), [(200.0, 50.0), (10000.0, 78.0)])
def test_mars_airplane_cruises_across_the_band(h_m, v_m_s):
    """The paper's UAV cruises at 0.2 to 10 km: the airplane holds both ends with CL below 1.2."""
    fdm = FDM("mars_airplane", FRAME)
    fdm.initialize(InitialState((0.0, 0.0, h_m), airspeed_m_s=v_m_s))
    log = fly(fdm, [Cruise(15.0, h_m, v_m_s, 0.0), Cruise(45.0, h_m, v_m_s, 0.0)], record_every=12)
    hold = log["segment"] == 1
    assert np.max(np.abs(log["up_m"][hold] - h_m)) < 20.0
    assert np.max(np.abs(log["airspeed_m_s"][hold] / v_m_s - 1.0)) < 0.05
    s = fdm.state()
    assert abs(fdm["forces/fwz-aero-lbs"]) * LBF_N / s.qbar_pa < 1.2
    assert fdm["propulsion/engine/power-hp"] * 745.7 < 300.0
