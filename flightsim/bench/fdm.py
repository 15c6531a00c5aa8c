"""Benchmark of the flight dynamics: JSBSim steps per second with the state read-out."""

from __future__ import annotations

import math
import statistics
import time

from flightsim.fdm.jsbsim_fdm import FDM, InitialState
from flightsim.fdm.planet import EARTH, MARS, SceneFrame


def benchmark_fdm(seconds: float = 2.0, aircraft: str = "mars_airplane", block_steps: int = 2400,
                  min_blocks: int = 3) -> dict:
    """Step an aircraft in level flight for about ``seconds`` of wall-clock time, in timed blocks.

    Open loop (no autopilot). Every step sets the density factor, runs JSBSim, writes the terrain elevation
    (with the curvature drop), checks for divergence, and reads the full :class:`flightsim.fdm.FlightState`
    back in SI units. Each block restarts the flight and takes ``block_steps`` steps (20 s of flight at
    120 Hz, before the uncontrolled aircraft wanders off); one untimed block warms up, then blocks are timed
    until ``seconds`` have passed and at least ``min_blocks`` ran, and the rate is their median, so a burst of
    load on a shared machine moves it less than it moves the mean.

    Returns
    -------
    dict
        ``fdm_steps_per_s`` (median over the blocks of steps with read-out per wall-clock second),
        ``realtime_factor`` (simulated seconds per wall-clock second at that rate), ``steps`` (timed),
        ``repeats`` (timed blocks), ``aircraft``, ``dt_s``.
    """
    planet = MARS if aircraft.startswith("mars") else EARTH
    frame = SceneFrame(planet, math.radians(18.4), math.radians(77.5), 0.0)
    fdm = FDM(aircraft, frame)

    def block() -> float:
        if fdm.spec.kind == "multirotor":
            fdm.initialize(InitialState((0.0, 0.0, 100.0)))
            fdm.set_rotor_commands([0.41] * fdm.spec.rotor_count)
        else:
            fdm.initialize(InitialState((0.0, 0.0, 3000.0), airspeed_m_s=fdm.spec.cruise_airspeed_m_s))
        t0 = time.perf_counter()
        for _ in range(block_steps):
            fdm.step()
            fdm.state()
        return time.perf_counter() - t0

    block()  # warm-up
    times: list[float] = []
    while sum(times) < seconds or len(times) < min_blocks:
        times.append(block())
    rate = block_steps / statistics.median(times)
    return {
        "fdm_steps_per_s": rate,
        "realtime_factor": rate * fdm.dt_s,
        "steps": block_steps * len(times),
        "repeats": len(times),
        "aircraft": aircraft,
        "dt_s": fdm.dt_s,
    }
