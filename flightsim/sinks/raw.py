"""The raw data sink (``flightsim run --save-if``): each frame's IF samples of every element, the state the
estimators read and the frame's paths, to ``if.zarr`` and ``paths.parquet`` (flightsim.record.raw_if), what
``flightsim reprocess`` runs the estimators again from. With ``[[radar.modes]]`` each frame's mode and sample
count are saved with it."""

from __future__ import annotations

import numpy as np

from flightsim.pipeline import FRAME_OUTPUTS
from flightsim.record.raw_if import IF_NAME, PATHS_NAME, PATHS_STREAM, RawWriter
from flightsim.sinks.base import RunContext, RunEnd, Sink


class RawSink(Sink):
    name = "raw"
    files = (IF_NAME, PATHS_NAME, PATHS_STREAM)

    @classmethod
    def enabled(cls, ctx: RunContext) -> bool:
        return bool(ctx.options.get("save_if")) or bool(ctx.sim.cfg.output.save_if)

    def __init__(self, ctx: RunContext):
        super().__init__(ctx)
        setup = ctx.sim.setup
        samples, dtypes = (), ()
        if setup.switching:  # each mode's samples a ramp and their type
            samples = tuple(int(m.fmcw.n_samples) for m in setup.modes)
            dtypes = tuple(str(np.dtype(np.complex128 if m.fmcw.sampling == "iq" else np.float64))
                           for m in setup.modes)
        self.writer = RawWriter(ctx.out_dir, tuple(o.name for o in FRAME_OUTPUTS), samples, dtypes)

    def write(self, frame) -> None:
        self.writer.write(frame)

    def close(self, end: RunEnd):
        self.writer.close()
        return self.writer.out_dir / IF_NAME

