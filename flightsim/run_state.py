"""What one run of a Simulation has come to: why it ended, its touchdown or crash, its radar mode switches,
the flight's gravity and initial atmosphere. The frame loop keeps it up to date; the summary reads it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field


def finite_or_none(v):
    """``v`` as a float, or None where it is not finite: how the run's values go to JSON (null, never NaN)."""
    v = float(v)
    return v if math.isfinite(v) else None


#: Why a run ended (summary.json's ``end_reason``).
END_REASONS = ("duration", "touchdown", "crash", "diverged", "left_terrain", "interrupted", "terminated", "error")

#: Seconds of frames whose beam and vertical both find no terrain after which a run ends as "left_terrain".
LEFT_TERRAIN_S = 1.0


@dataclass
class RunState:
    """The state of one run.

    Attributes
    ----------
    end_reason : str
        One of :data:`END_REASONS`; "duration" until something else ends the run.
    touchdown, crash : dict or None
        The touchdown (time, vertical speed, position) or the crash (time, the objects hit, vertical speed).
    diverged : str or None
        JSBSim's divergence message.
    left_terrain : dict or None
        When the aircraft left the scene: the time its beam and its vertical last found no terrain for
        :data:`LEFT_TERRAIN_S` (``time_s``), the time they first found none (``since_s``), and the position.
    end_events : list of (time_s, level, text)
        What ended the run between two frames (the recording logs it on the last frame).
    mode_switches : list of dict
        The radar mode switches (summary.json's ``radar_modes.switches``).
    gravity_mps2 : float
    initial_atmosphere : (temperature K, pressure Pa, density kg/m^3)
    frames : int
        Frames yielded so far.
    """

    end_reason: str = "duration"
    touchdown: dict | None = None
    crash: dict | None = None
    diverged: str | None = None
    left_terrain: dict | None = None
    end_events: list = field(default_factory=list)
    mode_switches: list = field(default_factory=list)
    gravity_mps2: float = math.nan
    initial_atmosphere: tuple = (math.nan, math.nan, math.nan)
    frames: int = 0

    def end(self, reason: str) -> None:
        if reason not in END_REASONS:
            raise ValueError(f"end_reason: one of {', '.join(END_REASONS)}, got {reason!r}")
        self.end_reason = reason

    @property
    def ended_by_contact(self) -> bool:
        return self.end_reason in ("crash", "touchdown")

    @property
    def stopped(self) -> bool:
        """Whether something seen in the frames ended the run: contact, or the aircraft off the terrain."""
        return self.ended_by_contact or self.end_reason == "left_terrain"

    def set_touchdown(self, s) -> None:
        self.touchdown = {"time_s": float(s.time_s), "vertical_speed_mps": float(s.velocity_enu_m_s[2]),
                          "position_enu_m": [float(v) for v in s.position_enu_m]}
