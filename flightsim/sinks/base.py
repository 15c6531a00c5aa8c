"""What an output sink is: it is opened on a run, is handed every frame, and is closed when the run ends,
whatever ends it (the duration, a touchdown or crash, an error, Ctrl-C)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class RunContext:
    """What a sink is opened with.

    Attributes
    ----------
    sim : flightsim.runner.Simulation
    out_dir : Path
        The run directory (prepared: empty, or cleared of a previous run's files with ``--overwrite``).
    outputs : tuple of flightsim.estimators.Output
        Every telemetry column of the run, in file order.
    options : dict
        The run's output options (``spawn``, ``connect_url`` for a live viewer).
    """

    sim: object
    out_dir: Path
    outputs: tuple
    options: dict = field(default_factory=dict)


@dataclass
class RunEnd:
    """What a sink is closed with: the run's state (``state.end_reason`` says why it ended), the frames the
    run yielded (an interrupt in the middle of handing one out leaves the sinks after it without it), the
    error that ended it (None when it ended normally), its wall time, and what the sinks
    closed before it returned (``results``: sink name -> value)."""

    state: object
    frames: int
    last_time_s: float
    error: BaseException | None
    wall_time_s: float
    results: dict = field(default_factory=dict)


class Sink:
    """Base of the registered sinks. ``enabled(ctx)`` decides whether a run has the sink (always, by default);
    ``Sink(ctx)`` opens it; :meth:`write` takes each frame; :meth:`close` ends it and returns its result (the
    value later sinks find in ``end.results[name]``). ``files`` names what it writes in the run directory, so
    ``--overwrite`` clears them."""

    name: str = ""
    files: tuple[str, ...] = ()

    def __init__(self, ctx: RunContext):
        self.ctx = ctx

    @classmethod
    def enabled(cls, ctx: RunContext) -> bool:
        return True

    def write(self, frame) -> None:
        pass

    def close(self, end: RunEnd):
        return None
