"""The summary sink: ``summary.json`` when the run ends (why it ended, the landing, each estimator's RMSE against
the truth it declares, the ``[expect]`` verdict and its baseline's, the false estimates, provenance), and the resolved
scenario ``scenario.resolved.toml`` when it starts. It is the last sink: it reads the telemetry the telemetry
sink closed. It holds :data:`RESERVE_BYTES` of the disk from the start of the run (``.summary.reserve``) and
frees them just before it writes, so a run that fills the disk still gets its summary."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from flightsim.expect import estimator_rmse, evaluate_expect, false_estimates, invalid_fraction
from flightsim.run_state import finite_or_none
from flightsim.scenario.schema import SCHEMA_VERSION
from flightsim.sinks.base import RunContext, RunEnd, Sink

SUMMARY_NAME = "summary.json"
RESOLVED_NAME = "scenario.resolved.toml"
RESERVE_NAME = ".summary.reserve"
#: the disk space the summary holds for itself during a run (a summary is a few kB)
RESERVE_BYTES = 1 << 18


class SummarySink(Sink):
    name = "summary"
    files = (SUMMARY_NAME, RESOLVED_NAME, RESERVE_NAME)

    def __init__(self, ctx: RunContext):
        super().__init__(ctx)
        (ctx.out_dir / RESOLVED_NAME).write_text(ctx.sim.scenario.to_toml())
        with open(ctx.out_dir / RESERVE_NAME, "wb") as f:
            if hasattr(os, "posix_fallocate"):
                os.posix_fallocate(f.fileno(), 0, RESERVE_BYTES)
            else:  # pragma: no cover - macOS
                f.write(bytes(RESERVE_BYTES))

    def close(self, end: RunEnd) -> dict:
        """The summary dict, also written to summary.json (and the resolved scenario again when the run
        directory was removed during the run)."""
        (self.ctx.out_dir / RESERVE_NAME).unlink(missing_ok=True)
        if not (self.ctx.out_dir / RESOLVED_NAME).exists():
            (self.ctx.out_dir / RESOLVED_NAME).write_text(self.ctx.sim.scenario.to_toml())
        summary = build_summary(self.ctx, end, end.results["telemetry"])
        (self.ctx.out_dir / SUMMARY_NAME).write_text(json.dumps(summary, indent=2, allow_nan=False,
                                                                default=_json_default))
        return summary


def build_summary(ctx: RunContext, end: RunEnd, table) -> dict:
    sim, st = ctx.sim, end.state
    cfg = sim.cfg
    summary = {
        "schema_version": SCHEMA_VERSION,
        "scenario": cfg.simulation.name,
        "frames": int(table.num_rows),
        "sim_time_s": float(end.last_time_s),
        "wall_time_s": end.wall_time_s,
        "seed": int(cfg.simulation.seed),
        "planet": cfg.simulation.planet,
        "end_reason": st.end_reason,
        "touchdown": st.touchdown,
        "crash": st.crash,
        "landing": landing(sim),
        "gravity_mps2": finite_or_none(st.gravity_mps2),
        "nearest_in_beam_half_angle_deg": math.degrees(sim.setup.modes[0].half_angle_rad),
        "initial_atmosphere": _atmosphere(st.initial_atmosphere),
        "rmse": estimator_rmse(table, ctx.outputs),
        "invalid_fraction": invalid_fraction(table, ctx.outputs),
        "expect": evaluate_expect(cfg.expect, table, st, ctx.outputs),
        "false_estimates": (None if cfg.expect.false_estimate_tolerance_m is None else
                            false_estimates(table, cfg.expect.false_estimate_tolerance_m,
                                            _lowest_snr_fmcw(sim.setup, table))),
        "provenance": provenance(sim),
    }
    if end.error is not None:
        summary["error"] = f"{type(end.error).__name__}: {end.error}"
    if st.diverged:
        summary["diverged"] = st.diverged
    if st.left_terrain:
        summary["left_terrain"] = st.left_terrain
    if sim.setup.switching:
        summary["radar_modes"] = {"names": [m.name for m in sim.setup.modes], "switches": list(st.mode_switches)}
    summary["realtime_factor"] = summary["sim_time_s"] / summary["wall_time_s"] if summary["wall_time_s"] else None
    return summary


def landing(sim) -> dict | None:
    """The run's first contact with the scene (flightsim.flying.ContactWatch.first_contact), None without one.

    ``contact`` "touchdown" (the gear, or weight on wheels) or "crash" (the airframe, or a fixed wing's gear
    sinking faster than its limit); its time, the CG's place (ENU) and vertical (up positive) and horizontal
    speed; the plan's planned landing point (flightsim.flying.planned_landing_point: the initial position for a
    vertical descent, an approach's touchdown_enu_m) and the horizontal distance from it; ``hard_landing``: the
    sink faster than the airframe's ``landing_sink_limit_m_s``; ``hit``: the objects touched; the altitude source
    of the segment flown when the run ended."""
    from flightsim.flying import planned_landing_point

    flight = sim.flight
    contact = None if flight is None or flight.watch is None else flight.watch.first_contact
    if contact is None:
        return None
    pos, vel = contact["position_enu_m"], contact["velocity_enu_m_s"]
    initial = sim.cfg.aircraft.initial
    planned = planned_landing_point(sim.plan, None if initial is None else initial.position_enu_m)
    limit = sim.spec.landing_sink_limit_m_s
    seg = sim.plan[flight.segment] if sim.plan and flight.segment >= 0 else None
    return {
        "contact": contact["kind"],
        "time_s": contact["time_s"],
        "vertical_speed_mps": float(vel[2]),
        "horizontal_speed_mps": float(np.hypot(vel[0], vel[1])),
        "position_enu_m": [float(v) for v in pos],
        "planned_position_en_m": None if planned is None else [float(v) for v in planned],
        "distance_from_planned_m": None if planned is None else float(np.hypot(*(pos[:2] - planned))),
        "hard_landing": bool(vel[2] < -limit),
        "sink_limit_mps": limit,
        "hit": ", ".join(contact["objects"]) or "unknown",
        "altitude_source": None if seg is None else seg.altitude_source,
    }


def _lowest_snr_fmcw(setup, table):
    """The waveform of the run's lowest-SNR frame (its radar mode's; the one radar without modes)."""
    fmcw = setup.modes[0].fmcw
    if not setup.switching or "radar_mode" not in table.column_names or table.num_rows == 0:
        return fmcw
    snr = np.asarray(table.column("snr_db").to_numpy(zero_copy_only=False), float)
    if not np.any(np.isfinite(snr)):
        return fmcw
    mode = int(table.column("radar_mode")[int(np.nanargmin(snr))].as_py())
    return setup.modes[mode].fmcw


def _atmosphere(t_p_rho) -> dict:
    t, p, rho = t_p_rho
    return {"density_kg_m3": finite_or_none(rho), "pressure_pa": finite_or_none(p),
            "temperature_k": finite_or_none(t)}


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


def provenance(sim) -> dict:
    """The versions of the packages the run used, the git revision of the code and the scenario's hash."""
    import importlib.metadata as md

    versions = {"python": sys.version.split()[0]}
    for pkg in ("flightsim", "numpy", "scipy", "jsbsim", "trimesh", "embreex", "python-fcl", "rerun-sdk", "pyarrow",
                "pydantic", "finufft"):
        try:
            versions[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            versions[pkg] = None
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).resolve().parent).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        rev = None
    return {"versions": versions, "git_revision": rev, "ray_backend": sim.ray_backend,
            "scenario_hash": sim.scenario.hash}


def _num(v, unit: str = "") -> str:
    return "n/a" if v is None else f"{v:.4g}{' ' + unit if unit else ''}"


def format_summary(summary: dict, units: dict[str, str] | None = None) -> str:
    """The summary as the ``run`` command prints it: how the run ended, each estimate's error against the truth
    it is scored against (``agl_single_m vs nearest_in_beam_m``: RMSE, mean absolute error, frames), the false
    estimates and the ``[expect]`` verdict with its baseline's. ``units``: column -> unit."""
    units = units or {}
    end = summary["end_reason"]
    rtf = summary.get("realtime_factor")
    lines = [f"{summary['scenario']}: {summary['frames']} frames, {summary['sim_time_s']:.3f} s simulated, ended by "
             f"{end}" + ("" if rtf is None else f", {rtf:.3g}x real time")]
    for key in ("touchdown", "crash"):
        if summary.get(key):
            lines.append(f"  {key}: {summary[key]}")
    rows = [(f"{key.split('_vs_')[0]} vs {v['truth']}", v) for key, v in summary["rmse"].items()]
    if rows:
        width = max(len(name) for name, _ in rows)
        lines.append(f"  {'error against its truth':<{width}}  {'RMSE':>11}  {'mean |error|':>12}  frames")
        for (name, v), key in zip(rows, summary["rmse"]):
            unit = units.get(key.split("_vs_")[0], "")
            lines.append(f"  {name:<{width}}  {_num(v['rmse'], unit):>11}  {_num(v.get('mean_abs_error'), unit):>12}"
                         f"  {v['frames']:>6}")
    fe = summary.get("false_estimates")
    if fe is not None:
        lines.append(f"  false estimates (agl_single_m vs nearest_in_beam_m beyond {fe['tolerance_m']} m): "
                     f"{fe['count']} of {fe['frames']} frames, rate {_num(fe['rate'])}, closed form "
                     f"{_num(fe['closed_form_probability'])}")
    expect = summary["expect"]
    checks = expect["bounds"] + expect["events"]
    if checks:
        lines.append(f"  expect: {'PASS' if expect['pass'] else 'FAIL'}")
        lines += [f"    {'PASS' if b['pass'] else 'FAIL'}  {b['bound']}  (value {b['value']})" for b in checks]
    base = expect.get("baseline")
    if base is not None:
        verdict = "fails, as it must" if base["fails"] else "PASSES: the bounds prove nothing"
        lines.append(f"  baseline {base['name']}: {verdict}")
        lines += [f"    {'pass' if b['pass'] else 'fail'}  {b['bound']}  (value {b['value']})" for b in base["bounds"]]
    return "\n".join(lines)


def format_files(out_dir: Path) -> str:
    """The run directory and the files in it with their sizes, as the ``run`` command ends."""
    out_dir = Path(out_dir)
    lines = [f"run directory: {out_dir}"]
    for p in sorted(out_dir.iterdir()):
        if p.is_file() and not p.name.startswith("."):
            lines.append(f"  {p.name:<24} {_size(p.stat().st_size):>9}")
        elif p.is_dir() and not p.name.startswith("."):  # a store (if.zarr): the size of its files
            size = sum(f.stat().st_size for f in p.rglob("*") if f.is_file())
            lines.append(f"  {p.name + '/':<24} {_size(size):>9}")
    return "\n".join(lines)


def _size(n: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n} B"  # pragma: no cover
