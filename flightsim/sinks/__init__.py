"""The registry of output sinks: where a run's frames go.

:data:`SINKS` maps a name to a :class:`~flightsim.sinks.base.Sink` subclass, in the order they are opened, handed
each frame and closed: the telemetry (``telemetry.parquet``), the recording (``recording.rrd``), the raw data
of ``--save-if`` (``if.zarr``, ``paths.parquet``), any sink registered since, and the summary
(``summary.json``) last, since it reads what the others closed. A new output format is one new module and one
:func:`register` line (docs/architecture.md).
"""

from __future__ import annotations

from flightsim.sinks.base import RunContext, RunEnd, Sink
from flightsim.sinks.raw import RawSink
from flightsim.sinks.rerun import RerunSink
from flightsim.sinks.summary import SummarySink
from flightsim.sinks.telemetry import TelemetrySink

#: name -> sink class, in the order the run uses them; "summary" stays last.
SINKS: dict[str, type[Sink]] = {"telemetry": TelemetrySink, "rerun": RerunSink, "raw": RawSink,
                                "summary": SummarySink}


def register(cls: type[Sink]) -> type[Sink]:
    """Add a sink class (before the summary, which reads the others' results); usable as a decorator."""
    if not cls.name or not cls.name.isidentifier():
        raise ValueError(f"sink {cls.__name__}: name must be an identifier, got {cls.name!r}")
    if cls.name in SINKS:
        raise ValueError(f"sink {cls.name!r}: registered already")
    last = SINKS.pop("summary")
    SINKS[cls.name] = cls
    SINKS["summary"] = last
    return cls


def unregister(name: str) -> None:
    """Remove a sink added with :func:`register`."""
    if name in ("telemetry", "summary"):
        raise ValueError(f"sink {name!r}: every run has it")
    SINKS.pop(name, None)


def run_files() -> tuple[str, ...]:
    """Every file a run's sinks may write in its directory (what ``--overwrite`` clears)."""
    return tuple(f for cls in SINKS.values() for f in cls.files)


__all__ = ["SINKS", "RunContext", "RunEnd", "Sink", "register", "run_files", "unregister"]
