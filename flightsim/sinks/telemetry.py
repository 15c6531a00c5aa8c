"""The telemetry sink: one row a frame, streamed to ``telemetry.arrows`` and compacted to ``telemetry.parquet``
when the run ends (flightsim.record.telemetry); units in the field metadata."""

from __future__ import annotations

from flightsim.record.telemetry import PARQUET_NAME, STREAM_NAME, TelemetryWriter, telemetry_columns
from flightsim.sinks.base import RunContext, RunEnd, Sink


class TelemetrySink(Sink):
    name = "telemetry"
    files = (PARQUET_NAME, STREAM_NAME)

    def __init__(self, ctx: RunContext):
        super().__init__(ctx)
        self.writer = TelemetryWriter(ctx.out_dir, telemetry_columns(o.column() for o in ctx.outputs))

    def write(self, frame) -> None:
        self.writer.write(frame.estimates)

    def close(self, end: RunEnd):
        """The telemetry table."""
        return self.writer.close()
