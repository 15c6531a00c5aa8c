"""Benchmark of the flight dynamics: JSBSim steps per second with the state read-out."""

from __future__ import annotations

import math
import time

from flightsim.fdm.jsbsim_fdm import FDM, InitialState
from flightsim.fdm.planet import EARTH, MARS, SceneFrame


def benchmark_fdm(seconds: float = 2.0, aircraft: str = "mars_airplane") -> dict:
    """Step an aircraft in level flight for about ``seconds`` of wall-clock time.

    Open loop (no autopilot). Every step sets the density factor, runs JSBSim, writes the terrain elevation
    (with the curvature drop), checks for divergence, and reads the full :class:`flightsim.fdm.FlightState`
    back in SI units.

    Returns
    -------
    dict
        ``fdm_steps_per_s`` (steps with read-out per wall-clock second), ``realtime_factor`` (simulated
        seconds per wall-clock second), ``steps``, ``aircraft``, ``dt_s``.
    """
    planet = MARS if aircraft.startswith("mars") else EARTH
    frame = SceneFrame(planet, math.radians(18.4), math.radians(77.5), 0.0)
    fdm = FDM(aircraft, frame)

    def start() -> None:
        if fdm.spec.kind == "multirotor":
            fdm.initialize(InitialState((0.0, 0.0, 100.0)))
            fdm.set_rotor_commands([0.41] * fdm.spec.rotor_count)
        else:
            fdm.initialize(InitialState((0.0, 0.0, 3000.0), airspeed_m_s=fdm.spec.cruise_airspeed_m_s))

    steps = 0
    elapsed = 0.0
    while elapsed < seconds:
        start()  # open loop: restart every 20 s of flight, before the uncontrolled aircraft wanders off
        t0 = time.perf_counter()
        for _ in range(2400):
            fdm.step()
            fdm.state()
        elapsed += time.perf_counter() - t0
        steps += 2400
    return {
        "fdm_steps_per_s": steps / elapsed,
        "realtime_factor": steps * fdm.dt_s / elapsed,
        "steps": steps,
        "aircraft": aircraft,
        "dt_s": fdm.dt_s,
    }
