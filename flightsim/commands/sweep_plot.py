"""``flightsim sweep-plot DIR --x FIELD --y METRIC [--by FIELD] [--out FILE.png]``: a sweep's metric against
one of its parameters from ``DIR/results.parquet``.

Each point is the mean of the metric over the runs with status "ok" at that value of ``--x`` (and of
``--by``), with its 95 % confidence interval from Student's t on those runs (t_{0.975, n-1} s / sqrt(n));
a point of one run has no interval. A run whose metric is NaN or null (a study that has no such
measurement there) is left out of its point and of its count. ``--y`` may be given again to overlay a
second metric, a closed form beside its measurement: the first metric is drawn as points, the others as
dashed lines in the colour of the same ``--by`` value.
The PNG goes to ``--out`` (default ``DIR/<y>_vs_<x>.png``) and the table it plots is printed.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flightsim.errors import UserError

NAME = "sweep-plot"
HELP = ("plot a sweep's metric against one of its parameters (DIR/results.parquet): the mean over the runs at "
        "each value with a 95 % t interval, one line per --by value")


def add_arguments(p) -> None:
    p.add_argument("sweep_dir", type=Path, metavar="DIR", help="a sweep's output directory (holds results.parquet)")
    p.add_argument("--x", required=True, metavar="FIELD", help="the parameter column on the x axis")
    p.add_argument("--y", required=True, action="append", metavar="METRIC",
                   help="the metric on the y axis; repeat it to overlay another (e.g. a closed form)")
    p.add_argument("--by", metavar="FIELD", help="another parameter column: one line per value")
    p.add_argument("--out", type=Path, metavar="FILE.png", help="where the PNG goes (default DIR/<y>_vs_<x>.png)")


@dataclass(frozen=True)
class Results:
    """A sweep's ``results.parquet``: the table, its parameter and metric columns, and the sweep's name."""

    path: Path
    table: object  # pyarrow.Table
    parameters: list[str]
    metrics: list[str]
    name: str


@dataclass(frozen=True)
class Points:
    """The points of one metric: ``(G,)`` arrays over the (by, x) pairs present, by value slowest."""

    metric: str
    by: list
    x: list
    n: np.ndarray
    mean: np.ndarray
    ci95: np.ndarray  # half-width; NaN with fewer than two runs


def read_results(sweep_dir: Path) -> Results:
    """The results of a sweep directory; a missing file is a one-line :class:`UserError`."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from flightsim.sweep.store import RESULTS_NAME, RUN_LIST_NAME

    path = Path(sweep_dir) / RESULTS_NAME
    if not path.is_file():
        raise UserError(f"{sweep_dir}: no {RESULTS_NAME} (not a sweep's output directory, or no run has finished)")
    table = pq.read_table(path)
    names = table.column_names
    parameters = names[names.index("seed") + 1:names.index("status")]
    numeric = (pa.types.is_integer, pa.types.is_floating, pa.types.is_boolean)
    metrics = [n for n in names[names.index("cpu_time_s") + 1:]
               if any(is_type(table.schema.field(n).type) for is_type in numeric)]
    info = Path(sweep_dir) / RUN_LIST_NAME
    name = json.loads(info.read_text()).get("name", "") if info.is_file() else ""
    return Results(path, table, parameters, metrics, name or Path(sweep_dir).name)


def _check(flag: str, value: str, available: list[str], what: str, path: Path) -> None:
    if value not in available:
        listed = ", ".join(available) if available else "(none)"
        raise UserError(f"{flag} {value}: no such {what} in {path}; {what}s: {listed}")


def _codes(values: np.ndarray) -> tuple[list, np.ndarray]:
    """The sorted distinct values (as Python scalars) and each row's index into them."""
    levels, index = np.unique(values, return_inverse=True)
    return [v.item() if isinstance(v, np.generic) else v for v in levels], index.reshape(-1)


def group_points(metric: str, y: np.ndarray, x: np.ndarray, by: np.ndarray | None) -> Points:
    """Mean, count and 95 % t half-width of ``y`` at each (by, x) pair present (non-finite y left out)."""
    from scipy import stats

    x_levels, xi = _codes(x)
    by_levels, bi = _codes(by) if by is not None else ([None], np.zeros(len(y), dtype=np.int64))
    codes = bi * len(x_levels) + xi
    size = len(by_levels) * len(x_levels)
    present = np.bincount(codes, minlength=size) > 0
    ok = np.isfinite(y)
    n = np.bincount(codes[ok], minlength=size)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.bincount(codes[ok], weights=y[ok], minlength=size) / n
        squares = np.bincount(codes[ok], weights=(y[ok] - mean[codes[ok]]) ** 2, minlength=size)
        half = stats.t.ppf(0.975, n - 1) * np.sqrt(squares / (n - 1) / n)
    half = np.where(n >= 2, half, math.nan)
    keep = np.flatnonzero(present)
    return Points(metric, [by_levels[k // len(x_levels)] for k in keep], [x_levels[k % len(x_levels)] for k in keep],
                  n[keep], mean[keep], half[keep])


def _parameter(table, name: str) -> np.ndarray:
    """A parameter column as it is: numbers, booleans, or strings (an object array)."""
    return table.column(name).to_numpy(zero_copy_only=False)


def _metric(table, name: str) -> np.ndarray:
    """A metric column as float64, null as NaN (a boolean metric's mean is the fraction of true)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    return pc.cast(table.column(name), pa.float64()).fill_null(math.nan).to_numpy()


def format_table(points: list[Points], x: str, by: str | None) -> str:
    """The table :func:`plot_points` draws: one line a point, the 95 % interval's half-width and ends."""
    head = ([by] if by else []) + [x, "metric", "n", "mean", "ci95_half", "ci95_low", "ci95_high"]
    rows = []
    for pts in points:
        for b, xv, n, m, h in zip(pts.by, pts.x, pts.n, pts.mean, pts.ci95, strict=True):
            interval = ["-", "-", "-"] if not math.isfinite(h) else [f"{h:.6g}", f"{m - h:.6g}", f"{m + h:.6g}"]
            rows.append(([str(b)] if by else []) + [f"{xv:.6g}" if isinstance(xv, float) else str(xv), pts.metric,
                                                    str(n), f"{m:.6g}", *interval])
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    return "\n".join("  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in [head, *rows])


def plot_points(points: list[Points], x: str, by: str | None, title: str, out: Path) -> None:
    """Draw the points into the PNG ``out``: the first metric as markers with their intervals (joined by a line
    when it is alone), every other metric as a dashed line over them, one colour per ``--by`` value."""
    import matplotlib

    matplotlib.use("Agg")
    from flightsim.figures import pyplot

    plt = pyplot()
    categorical = any(not isinstance(v, int | float) or isinstance(v, bool) for p in points for v in p.x)
    levels = sorted({v for p in points for v in p.x}, key=str) if categorical else None
    colours = {b: f"C{i}" for i, b in enumerate(sorted({b for p in points for b in p.by}, key=str))}
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for i, pts in enumerate(points):
        for b, colour in colours.items():
            sel = [k for k, v in enumerate(pts.by) if v == b and pts.n[k] > 0]
            if not sel:
                continue
            xs = [levels.index(pts.x[k]) for k in sel] if categorical else [pts.x[k] for k in sel]
            label = pts.metric + (f", {by} = {b}" if by else "")
            if i == 0:  # the measurement: points, joined when nothing is laid over them
                style = dict(marker="o", ms=4, ls="-" if len(points) == 1 else "none", lw=1.2, zorder=2)
            else:
                style = dict(ls="--", lw=1.4, zorder=3)
            ax.errorbar(xs, pts.mean[sel], yerr=pts.ci95[sel], color=colour, capsize=3, label=label, **style)
    if categorical:
        ax.set_xticks(range(len(levels)), [str(v) for v in levels])
    ax.set_xlabel(x)
    ax.set_ylabel(", ".join(p.metric for p in points))
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)


def run(args) -> int:
    import pyarrow.compute as pc

    res = read_results(args.sweep_dir)
    _check("--x", args.x, res.parameters, "parameter", res.path)
    if args.by is not None:
        _check("--by", args.by, [p for p in res.parameters if p != args.x], "parameter", res.path)
    for y in args.y:
        _check("--y", y, res.metrics, "metric", res.path)
    if args.out is not None and args.out.suffix.lower() != ".png":
        raise UserError(f"--out {args.out}: must be a .png file")
    ok = res.table.filter(pc.equal(res.table.column("status"), "ok"))
    if ok.num_rows == 0:
        raise UserError(f"{res.path}: no run with status ok (of {res.table.num_rows})")
    xs = _parameter(ok, args.x)
    bys = _parameter(ok, args.by) if args.by else None
    points = [group_points(y, _metric(ok, y), xs, bys) for y in args.y]
    safe = lambda s: s.replace("/", "_").replace("\\", "_")  # noqa: E731
    out = args.out or Path(args.sweep_dir) / f"{'_and_'.join(safe(y) for y in args.y)}_vs_{safe(args.x)}.png"
    what = f"{', '.join(args.y)} against {args.x}" + (f" by {args.by}" if args.by else "")
    title = f"{res.name}: {what}\nmean over the runs with status ok, 95 % t interval ({ok.num_rows} runs)"
    plot_points(points, args.x, args.by, title, out)
    print(f"{res.name}: {what}, {ok.num_rows} of {res.table.num_rows} runs with status ok -> {out}")
    print(format_table(points, args.x, args.by))
    return 0
