"""Fly a plan: the loop that ties the FDM, the autopilot, the wind schedule and a recorder together."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from flightsim.errors import UserError
from flightsim.fdm.autopilot import (
    FIXED_WING_SEGMENTS,
    MULTIROTOR_SEGMENTS,
    AltitudeSource,
    Segment,
    make_autopilot,
    truth_altitude,
)
from flightsim.fdm.jsbsim_fdm import FDM, FlightState
from flightsim.fdm.wind import WindModel

# Columns of a flight log, all SI (metres, m/s, radians, seconds).
LOG_COLUMNS = (
    "time_s",
    "east_m",
    "north_m",
    "up_m",
    "v_east_m_s",
    "v_north_m_s",
    "v_up_m_s",
    "roll_rad",
    "pitch_rad",
    "yaw_rad",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
    "airspeed_m_s",
    "mach",
    "alpha_rad",
    "height_agl_m",
    "altitude_geodetic_m",
    "lat_rad",
    "lon_rad",
    "qbar_pa",
    "throttle",
    "wow",
    "segment",
)


def state_row(s: FlightState, segment: int) -> tuple:
    """One log row (``LOG_COLUMNS``) of a state."""
    p, v, w = s.position_enu_m, s.velocity_enu_m_s, s.body_rates_rad_s
    return (
        s.time_s, p[0], p[1], p[2], v[0], v[1], v[2], s.roll_rad, s.pitch_rad, s.yaw_rad, w[0], w[1], w[2],
        s.airspeed_m_s, s.mach, s.alpha_rad, s.height_agl_m, s.altitude_geodetic_m, s.lat_rad, s.lon_rad,
        s.qbar_pa, s.throttle, float(s.wow), float(segment),
    )


@dataclass(frozen=True)
class FlightLog:
    """A flown plan: ``columns[name]`` is a (n,) float array for each of ``LOG_COLUMNS``."""

    columns: dict[str, np.ndarray]
    end_reason: str

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __len__(self) -> int:
        return len(self.columns["time_s"])


def fly(
    fdm: FDM,
    plan: Sequence[Segment],
    *,
    wind: WindModel | None = None,
    altitude_source: AltitudeSource = truth_altitude,
    record_every: int = 1,
    on_step: Callable[[FlightState], None] | None = None,
    stop_at_touchdown: bool = True,
) -> FlightLog:
    """Fly ``plan`` from the FDM's current state; the autopilot runs at every integration step.

    Returns a :class:`FlightLog` recorded every ``record_every`` steps (and at the last step).
    ``end_reason`` is ``"completed"`` or ``"touchdown"``; a diverged FDM raises
    :class:`flightsim.fdm.DivergedError`.
    """
    if not plan:
        raise UserError("plan: a flight plan needs at least one segment")
    allowed = MULTIROTOR_SEGMENTS if fdm.spec.kind == "multirotor" else FIXED_WING_SEGMENTS
    for i, seg in enumerate(plan):
        if not isinstance(seg, allowed):
            raise UserError(f"plan[{i}]: {type(seg).__name__} cannot be flown by a {fdm.spec.kind}")
    ap = make_autopilot(fdm, altitude_source)
    dt = fdm.dt_s
    s = fdm.state()
    ap.reset(s)
    if wind is not None:
        wind.apply_initial(fdm)
    rows = [state_row(s, 0)]
    end_reason = "completed"
    n = 0
    for k, seg in enumerate(plan):
        t0 = s.time_s
        ap.start_segment(s)
        while True:
            done = ap.segment_step(seg, s, dt, s.time_s - t0)
            if done:
                break
            if wind is not None:
                wind.update(fdm, s.time_s)
            fdm.step()
            s = fdm.state()
            n += 1
            if on_step is not None:
                on_step(s)
            if n % record_every == 0:
                rows.append(state_row(s, k))
            if stop_at_touchdown and s.wow and fdm.spec.kind == "multirotor" and s.velocity_enu_m_s[2] > -0.05:
                end_reason = "touchdown"
                break
        if end_reason == "touchdown":
            break
        if s.wow and k == len(plan) - 1:
            end_reason = "touchdown"
    if n % record_every != 0:
        rows.append(state_row(s, len(plan) - 1))
    arr = np.array(rows, dtype=float)
    return FlightLog({name: arr[:, i].copy() for i, name in enumerate(LOG_COLUMNS)}, end_reason)
