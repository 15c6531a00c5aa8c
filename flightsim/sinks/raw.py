"""The raw data sink (``flightsim run --save-if``): each frame's IF samples of every element, the state the
estimators read and the frame's paths, to ``if.zarr`` and ``paths.parquet`` (flightsim.record.raw_if), what
``flightsim reprocess`` runs the estimators again from."""

from __future__ import annotations

from flightsim.errors import UserError
from flightsim.pipeline import FRAME_OUTPUTS
from flightsim.record.raw_if import IF_NAME, PATHS_NAME, RawWriter
from flightsim.sinks.base import RunContext, RunEnd, Sink


class RawSink(Sink):
    name = "raw"
    files = (IF_NAME, PATHS_NAME)

    @classmethod
    def enabled(cls, ctx: RunContext) -> bool:
        return bool(ctx.options.get("save_if")) or bool(ctx.sim.cfg.output.save_if)

    def __init__(self, ctx: RunContext):
        super().__init__(ctx)
        if ctx.sim.setup.switching:
            raise UserError(f"{ctx.sim.scenario.source}: --save-if / output.save_if: a radar with [[radar.modes]] "
                            "changes its samples per frame; saving its IF is not supported")
        self.writer = RawWriter(ctx.out_dir, tuple(o.name for o in FRAME_OUTPUTS))

    def write(self, frame) -> None:
        self.writer.write(frame)

    def close(self, end: RunEnd):
        self.writer.close()
        return self.writer.out_dir / IF_NAME

