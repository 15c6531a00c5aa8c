"""``[expect]`` verdicts: metric bounds on the telemetry and the naive baseline that must fail them.

A bound scores one estimate column against a truth column over the frames selected by a column range and a
time window: ``rmse``, ``max_abs``, ``bias`` (mean error), ``mean`` and ``std`` (of the estimate alone),
``fraction_valid`` (finite estimates) or ``false_rate`` (fraction of frames whose error exceeds
``tolerance_m``, invalid frames counted false). An invalid (NaN) estimate is left out of an error metric and
counted (``invalid_frames``); when more than ``1 - min_valid_fraction`` of the frames are invalid the
metric is NaN and the bound fails. A list column (``vz_single_triangles_mps``, one value per triangle) is
scored item by item, each against its frame's truth; its result counts ``items`` and ``invalid_items``.

:func:`false_estimates` counts the single antenna's false estimates for summary.json when ``[expect]``
states ``false_estimate_tolerance_m``.

The baseline is evaluated on the same telemetry: ``constant_initial_altitude`` replaces every AGL estimate
by the first frame's agl_true_m, ``zero_vertical_speed`` every vertical-speed estimate by 0,
``uncorrected_single`` every AGL estimate by the raw single antenna (agl_single_m). It must FAIL at least
one bound it applies to: a scenario whose naive answer also passes proves nothing. Which columns are AGL or
vertical-speed estimates, and which truth each estimate is scored against, the run's columns declare
(flightsim.estimators.Output: ``quantity``, ``truth``, ``also_against``).
"""

from __future__ import annotations

import math

import numpy as np
import pyarrow as pa

from flightsim.errors import UserError


def _col(table: pa.Table, name: str) -> np.ndarray:
    """(frames,) float, or (frames, items) float for a list column (rows padded with NaN; a null row is
    all NaN)."""
    if name not in table.column_names:
        raise UserError(f"expect: unknown telemetry column {name!r}")
    col = table.column(name)
    if pa.types.is_list(col.type) or pa.types.is_large_list(col.type):
        import pyarrow.compute as pc

        arr = col.combine_chunks()
        lengths = np.asarray(pc.list_value_length(arr).fill_null(0).to_numpy(zero_copy_only=False), dtype=np.int64)
        values = np.asarray(pc.list_flatten(arr).to_numpy(zero_copy_only=False), dtype=float)
        out = np.full((len(lengths), int(lengths.max(initial=0))), math.nan)
        rows = np.repeat(np.arange(len(lengths)), lengths)
        out[rows, np.arange(len(values)) - np.repeat(np.cumsum(lengths) - lengths, lengths)] = values
        return out
    return np.asarray(col.to_numpy(zero_copy_only=False), dtype=float)


def _false(est: np.ndarray, truth: np.ndarray, tolerance_m: float) -> np.ndarray:
    """A false estimate: invalid (NaN), or farther than ``tolerance_m`` from its truth."""
    err = np.abs(est - truth)
    return ~np.isfinite(err) | (err > tolerance_m)


def _items(est: np.ndarray, truth: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
    """A list column's items, each against its frame's truth: (frames * items,) both."""
    if est.ndim == 1:
        return est, truth
    return est.ravel(), (None if truth is None else np.repeat(truth, est.shape[1]))


def _finite(x):
    return None if x is None or not math.isfinite(x) else float(x)


def _metric(bound, est: np.ndarray, truth: np.ndarray | None) -> tuple[float, int, int]:
    """(value, frames scored, invalid frames)."""
    n = est.size
    if n == 0:
        return math.nan, 0, 0
    bad = ~np.isfinite(est) | (truth is not None and ~np.isfinite(truth))
    n_bad = int(np.sum(bad))
    if bound.metric == "fraction_valid":
        return float(1.0 - np.mean(~np.isfinite(est))), n, n_bad
    if bound.metric == "mean":
        e = est[np.isfinite(est)]
        return (float(np.mean(e)) if e.size else math.nan), int(e.size), n_bad
    if bound.metric == "std":
        e = est[np.isfinite(est)]
        return (float(np.std(e)) if e.size > 1 else math.nan), int(e.size), n_bad
    if bound.metric == "false_rate":
        return float(np.mean(_false(est, truth, bound.tolerance_m))), n, n_bad  # the schema requires it
    if n_bad > (1.0 - bound.min_valid_fraction) * n:
        return math.nan, n, n_bad
    ok = ~bad
    err = est[ok] - truth[ok]
    if err.size == 0:
        return math.nan, 0, n_bad
    if bound.metric == "rmse":
        return float(np.sqrt(np.mean(err**2))), int(err.size), n_bad
    if bound.metric == "max_abs":
        return float(np.max(np.abs(err))), int(err.size), n_bad
    return float(np.mean(err)), int(err.size), n_bad  # bias


def bound_label(b) -> str:
    core = f"{b.metric}({b.estimate}" + (f" - {b.truth}" if b.truth else "") + ")"
    cond = []
    if b.where_column:
        if b.where_min is not None:
            cond.append(f"{b.where_column} >= {b.where_min:g}")
        if b.where_max is not None:
            cond.append(f"{b.where_column} <= {b.where_max:g}")
    if b.time_min_s is not None:
        cond.append(f"t >= {b.time_min_s:g} s")
    if b.time_max_s is not None:
        cond.append(f"t <= {b.time_max_s:g} s")
    lim = []
    if b.max is not None:
        lim.append(f"< {b.max:g}")
    if b.min is not None:
        lim.append(f">= {b.min:g}")
    return core + (" | " + ", ".join(cond) if cond else "") + " " + " and ".join(lim)


def _select(b, table: pa.Table) -> np.ndarray:
    t = _col(table, "sim_time_s")
    sel = np.ones(t.size, dtype=bool)
    if b.where_column:
        w = _col(table, b.where_column)
        if b.where_min is not None:
            sel &= w >= b.where_min
        if b.where_max is not None:
            sel &= w <= b.where_max
    if b.time_min_s is not None:
        sel &= t >= b.time_min_s
    if b.time_max_s is not None:
        sel &= t <= b.time_max_s
    return sel


def _score(b, table: pa.Table, est: np.ndarray) -> dict:
    sel = _select(b, table)
    truth = _col(table, b.truth)[sel] if b.truth else None
    e, truth = _items(est[sel], truth)
    value, n, n_bad = _metric(b, e, truth)
    ok = math.isfinite(value) and n > 0
    if b.max is not None:
        ok = ok and value < b.max
    if b.min is not None:
        ok = ok and value >= b.min
    if est.ndim == 2:  # counted in items (triangles), not frames
        counts = {"frames": int(sel.sum()), "items": n, "invalid_items": n_bad}
    else:
        counts = {"frames": n, "invalid_frames": n_bad}
    return {"bound": bound_label(b), "value": _finite(value), **counts, "pass": bool(ok)}


def baseline_estimate(name: str, column: str, table: pa.Table, quantity: str | None) -> np.ndarray | None:
    """The naive baseline's stand-in for ``column`` (an estimate of ``quantity``: "agl", "vz" or None), or None
    when the baseline does not replace it."""
    n = table.num_rows
    if name == "constant_initial_altitude" and quantity == "agl":
        first = _col(table, "agl_true_m")[:1]
        return np.full(n, first[0] if first.size else math.nan)
    if name == "zero_vertical_speed" and quantity == "vz":
        return np.zeros(n)
    if name == "uncorrected_single" and quantity == "agl":
        return _col(table, "agl_single_m")
    return None


def evaluate_expect(expect, table: pa.Table, state=None, outputs=()) -> dict:
    """Score ``[expect]`` on a telemetry table: each bound, the touchdown/crash expectations (against the run's
    ``state``, flightsim.run_state.RunState) and the baseline (the estimates of the run's ``outputs`` it
    replaces). Returns ``{"pass": bool, "bounds": [...], "events": [...], "baseline": {...} or None}``."""
    quantity = {o.name: o.quantity for o in outputs}
    bounds = [_score(b, table, _col(table, b.estimate)) for b in expect.bounds]
    events = []
    for key in ("touchdown", "crash"):
        want = getattr(expect, key)
        if want is None:
            continue
        got = getattr(state, key, None) is not None if state is not None else None
        events.append({"bound": f"{key} = {str(want).lower()}", "value": got, "pass": bool(got == want)})
    ok = all(b["pass"] for b in bounds) and all(e["pass"] for e in events)
    base = None
    if expect.baseline is not None:
        scored = []
        for b in expect.bounds:
            est = baseline_estimate(expect.baseline, b.estimate, table, quantity.get(b.estimate))
            if est is not None:
                scored.append(_score(b, table, est))
        fails = any(not s["pass"] for s in scored)
        base = {"name": expect.baseline, "bounds": scored, "fails": bool(fails), "pass": bool(fails)}
        ok = ok and fails
    return {"pass": bool(ok), "bounds": bounds, "events": events, "baseline": base}


def estimator_rmse(table: pa.Table, outputs) -> dict:
    """Each estimate's RMSE and mean absolute error against the truth its column declares (finite frames), keyed
    by the column; and against each truth of ``also_against`` (what it misses), keyed ``COLUMN_vs_TRUTH``.
    ``outputs`` are the run's columns (flightsim.estimators.Output)."""
    out = {}
    pairs = [(o.name, o.truth, o.name) for o in outputs if o.truth is not None]
    pairs += [(o.name, t, f"{o.name}_vs_{t}") for o in outputs for t in o.also_against]
    for est, truth, key in pairs:
        if table.num_rows == 0:
            out[key] = {"truth": truth, "rmse": None, "mean_abs_error": None, "frames": 0}
            continue
        e2, t = _col(table, est), _col(table, truth)
        e, t = _items(e2, t)
        ok = np.isfinite(e) & np.isfinite(t)
        rmse = float(np.sqrt(np.mean((e[ok] - t[ok]) ** 2))) if ok.any() else math.nan
        mae = float(np.mean(np.abs(e[ok] - t[ok]))) if ok.any() else math.nan
        if e2.ndim == 2:  # per triangle: every item against its frame's truth
            frames = int(np.sum(np.any(np.isfinite(e2), axis=1) & np.isfinite(_col(table, truth))))
            out[key] = {"truth": truth, "rmse": _finite(rmse), "mean_abs_error": _finite(mae), "frames": frames,
                        "items": int(ok.sum())}
        else:
            out[key] = {"truth": truth, "rmse": _finite(rmse), "mean_abs_error": _finite(mae), "frames": int(ok.sum())}
    return out


def invalid_fraction(table: pa.Table, outputs) -> dict:
    """Each scored estimate's share of frames without a value (NaN: no detection, the altimeter's NCD rate),
    keyed by the column; a list column's frame is invalid when none of its items is finite. None without
    frames. ``outputs`` are the run's columns (flightsim.estimators.Output)."""
    out = {}
    for o in outputs:
        if o.truth is None:
            continue
        if table.num_rows == 0:
            out[o.name] = None
            continue
        e = _col(table, o.name)
        ok = np.any(np.isfinite(e), axis=1) if e.ndim == 2 else np.isfinite(e)
        out[o.name] = float(1.0 - np.mean(ok))
    return out


def false_estimates(table: pa.Table, tolerance_m: float, fmcw=None) -> dict:
    """The single antenna's false estimates: a frame whose agl_single_m is invalid (NaN) or farther than
    ``tolerance_m`` from nearest_in_beam_m, over the frames whose truth is finite (one measurement per
    frame). Beside the count, with ``fmcw`` (radar.waveform.FMCWParams): the closed-form probability that
    an FFT peak lies more than one bin from a tone (radar.detection.false_beat_probability, Mars paper
    Fig. 9) at the lowest per-sample SNR of the run, for a tone at the median true range's beat carrying
    the frame's whole return power (boxcar window; the processing windows its FFT and reads a leading
    edge, so this is the paper's idealization, not a model of this estimator).

    Returns ``{"estimate", "truth", "tolerance_m", "frames", "count", "invalid", "rate",
    "max_abs_error_m", "snr_db_min", "closed_form_probability", "closed_form_expected_count"}`` (the
    last three None without fmcw or SNR)."""
    est, truth = _col(table, "agl_single_m"), _col(table, "nearest_in_beam_m")
    scored = np.isfinite(truth)
    err = np.abs(est[scored] - truth[scored])
    invalid = ~np.isfinite(err)
    false = _false(est[scored], truth[scored], tolerance_m)
    n = int(scored.sum())
    out = {"estimate": "agl_single_m", "truth": "nearest_in_beam_m", "tolerance_m": float(tolerance_m),
           "frames": n, "count": int(false.sum()), "invalid": int(invalid.sum()),
           "rate": float(false.mean()) if n else None,
           "max_abs_error_m": _finite(float(np.max(err[~invalid]))) if np.any(~invalid) else None,
           "snr_db_min": None, "closed_form_probability": None, "closed_form_expected_count": None}
    snr = _col(table, "snr_db")[scored] if "snr_db" in table.column_names else np.zeros(0)
    snr = snr[np.isfinite(snr)]
    if fmcw is not None and snr.size and n:
        from radar.detection import false_beat_probability

        beat = float(fmcw.beat_hz(float(np.median(truth[scored]))))
        if 0.0 < beat < fmcw.nyquist_hz:
            s_min = float(np.min(snr))
            # 300 grid points: within 2 % of the default 1500's from 3e-2 down to 4e-5, a fifth of the work
            p = float(false_beat_probability(10 ** (s_min / 10), fmcw.n_samples, beat, fmcw.sample_rate_hz, n_grid=300))
            out.update(snr_db_min=s_min, closed_form_probability=p, closed_form_expected_count=p * n)
    return out
