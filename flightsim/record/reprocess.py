"""Reprocessing a saved run: the estimators again, on the IF samples, paths and state ``--save-if`` saved
(flightsim.record.raw_if), without flying or ray casting. Each frame's estimator inputs are rebuilt from the
saved values exactly and handed to the same :meth:`flightsim.pipeline.FramePipeline.estimate` a run calls, so
with unchanged processing the telemetry is the run's bit for bit.

What the saved frames fix stays fixed: the flight (a plan flying on a radar estimate does not fly differently),
the paths (``processing`` fields of the ray stage, such as ``n_rays``, change nothing) and the IF. The
``processing`` fields of the range cube and the estimators take effect.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np

from flightsim.errors import UserError
from flightsim.pipeline import FrameInputs, FramePipeline, Truth, range_cube_of
from flightsim.record.raw_if import EXTRAS, VECTORS, RawRun
from flightsim.sinks.summary import RESOLVED_NAME
from radar.frames import body_to_scene


def load_run_scenario(run_dir: Path, overrides: list[str], scenario_dir: Path | None = None):
    """The run's resolved scenario with ``overrides`` (``processing.*`` only); the files it names (terrain,
    trajectory) are read relative to ``scenario_dir``, the folder of the scenario file the run was made from
    (the run directory when None)."""
    from flightsim.config import apply_overrides, load_toml, validate
    from flightsim.scenario.loader import Scenario, _checked
    from flightsim.scenario.schema import ScenarioConfig

    for o in overrides:
        if not o.startswith("processing."):
            raise UserError(f"--set {o}: reprocess changes processing.* fields only (the flight and the paths are "
                            "saved)")
    path = Path(run_dir) / RESOLVED_NAME
    if not path.is_file():
        raise UserError(f"{path}: missing (not a run directory)")
    base = Path(scenario_dir) if scenario_dir is not None else path.parent
    if not base.is_dir():
        raise UserError(f"--scenario-dir {base}: not a folder")
    data = apply_overrides(load_toml(path), list(overrides))
    return _checked(Scenario(validate(ScenarioConfig, data, str(path)), str(path), base), True)


def reprocess(run_dir: Path, out_dir: Path, overrides: list[str] | None = None, scenario_dir: Path | None = None):
    """Run the estimators again on ``run_dir``'s saved frames; telemetry.parquet and the resolved scenario to
    ``out_dir``. Returns the telemetry table."""
    from flightsim.allocator import frame_settings
    from flightsim.record.telemetry import TelemetryWriter, telemetry_columns
    from flightsim.runner import Simulation

    raw = RawRun(run_dir)
    scenario = load_run_scenario(run_dir, overrides or [], scenario_dir)
    sim = Simulation(scenario, pipeline=False)
    setup = sim.setup
    pipe = FramePipeline(setup, sim.scene, sim.collision, sim.cfg.navigation, lambda: sim.mode, sim.truth_rays)
    outputs = sim.outputs()
    frame_cols = [o.name for o in outputs if o.name in raw.columns and o.name not in VECTORS]
    cols = {name: raw.column(name) for name in (*frame_cols, *VECTORS, *EXTRAS) if name in raw.columns}
    modes = cols.get("radar_mode")
    if setup.switching and modes is None:
        raise UserError(f"{raw.run_dir}: the scenario switches radar modes but the saved frames name none")
    p = setup.processing
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / RESOLVED_NAME).write_text(scenario.to_toml())
    writer = TelemetryWriter(out, telemetry_columns(o.column() for o in outputs))
    with frame_settings():  # as a run's frames: freed memory kept, one BLAS thread
        try:
            for k in range(raw.n_frames):
                row = {name: (int(cols[name][k]) if name in ("frame", "radar_mode") else cols[name][k])
                       for name in frame_cols}
                mode = setup.modes[int(modes[k]) if modes is not None else 0]
                state = SimpleNamespace(time_s=row["sim_time_s"], position_enu_m=cols["position_enu_m"][k],
                                        velocity_enu_m_s=cols["velocity_enu_m_s"][k], roll_rad=row["roll_rad"],
                                        pitch_rad=row["pitch_rad"], yaw_rad=row["yaw_rad"])
                r_body = body_to_scene(state.roll_rad, state.pitch_rad, state.yaw_rad)
                att = cols["attitude_estimate_rad"][k]
                antenna = np.array([row["east_m"], row["north_m"], row["up_m"]])
                x, cube = range_cube_of(raw.if_samples(k), mode.fmcw, p)
                truth = Truth(row["agl_true_m"], row["nearest_in_beam_m"], row["vz_true_mps"])
                inputs = FrameInputs(row["frame"], state, mode, att, r_body, r_body @ setup.r_mount,
                                     body_to_scene(*att) @ setup.r_mount, antenna, state.velocity_enu_m_s,
                                     raw.paths(k), x, cube, truth, delta_v_up_m_s=float(cols["delta_v_up_m_s"][k]))
                pipe.estimate(inputs, row)
                writer.write(row)
        finally:
            table = writer.close()
    return table
