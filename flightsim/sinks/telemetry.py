"""The telemetry sink: one row a frame, streamed to ``telemetry.arrows`` and compacted to ``telemetry.parquet``
when the run ends (flightsim.record.telemetry); units in the field metadata. When the disk refuses the
compaction (or the stream's end), the stream is kept, every complete batch readable, and the run ends with
end_reason "error" naming the reason (``flightsim recover`` compacts it later)."""

from __future__ import annotations

from flightsim.record.telemetry import PARQUET_NAME, STREAM_NAME, TelemetryWriter, telemetry_columns
from flightsim.sinks.base import RunContext, RunEnd, Sink


class TelemetrySink(Sink):
    name = "telemetry"
    files = (PARQUET_NAME, PARQUET_NAME + ".part", STREAM_NAME)

    def __init__(self, ctx: RunContext):
        super().__init__(ctx)
        self.writer = TelemetryWriter(ctx.out_dir, telemetry_columns(o.column() for o in ctx.outputs))

    def write(self, frame) -> None:
        self.writer.write(frame.estimates)

    def close(self, end: RunEnd):
        """The telemetry table (every row written, whatever the disk did at the end)."""
        table = self.writer.close()
        if self.writer.error is not None and end.error is None:
            end.error = self.writer.error
            end.state.end("error")
        return table
