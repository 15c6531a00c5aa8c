"""Reproductions of the papers' figures: a registry of figure functions and their writer.

A figure module in this package registers functions with :func:`figure` (a subpackage, such as
``detection``, by importing its figure modules in its ``__init__``). Each takes a :class:`FigureContext`
and returns a :class:`FigureResult`: the CSV columns, a matplotlib figure (drawn with :func:`pyplot`), and
the claims it checks (the paper's value beside the number this run measured). ``flightsim figures`` writes
one PNG and one CSV per figure and ``report.md`` with every claim.
"""

from __future__ import annotations

import csv
import importlib
import pkgutil
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Claim:
    """One checked statement: what is claimed, the paper's value, this run's value, and the verdict.

    ``passed`` is None for a value that is quoted beside ours, not asserted (a hardware measurement, or a
    paper number this model is not expected to reproduce: the note says why).
    """

    text: str
    paper: str
    measured: str
    passed: bool | None = None
    note: str = ""


@dataclass
class FigureResult:
    columns: dict[str, np.ndarray]
    figure: object  # matplotlib.figure.Figure
    claims: list[Claim] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class FigureContext:
    """What a figure function gets: the Monte Carlo trial count asked for (None: the figure's default,
    the paper's count) and a generator seeded from the run's seed and the figure's name."""

    name: str
    seed: int
    trials: int | None = None

    def trials_or(self, default: int) -> int:
        return default if self.trials is None else self.trials

    @property
    def rng(self) -> np.random.Generator:
        return np.random.default_rng([self.seed, zlib.crc32(self.name.encode())])


@dataclass(frozen=True)
class FigureSpec:
    name: str
    title: str
    source: str
    func: Callable[[FigureContext], FigureResult]


_REGISTRY: dict[str, FigureSpec] = {}


def figure(name: str, title: str, source: str):
    """Register a figure function under ``name`` (e.g. ``landing_fig11``); ``source`` names the paper's
    figure it reproduces, or says what it extends."""

    def decorator(func: Callable[[FigureContext], FigureResult]):
        if name in _REGISTRY:
            raise ValueError(f"figure {name!r} registered twice")
        _REGISTRY[name] = FigureSpec(name, title, source, func)
        return func

    return decorator


def registry() -> dict[str, FigureSpec]:
    """All figures, by name, after importing every figure module of this package."""
    for info in pkgutil.iter_modules(__path__):
        if not info.name.startswith("_"):
            importlib.import_module(f"{__name__}.{info.name}")
    return dict(sorted(_REGISTRY.items()))


def pyplot():
    """``matplotlib.pyplot``, for a figure function to draw with (imported when a figure is drawn, after
    :func:`run_figure` has chosen the backend)."""
    import matplotlib.pyplot as plt

    return plt


def run_figure(spec: FigureSpec, seed: int = 0, trials: int | None = None) -> FigureResult:
    import matplotlib

    matplotlib.use("Agg")
    return spec.func(FigureContext(spec.name, seed, trials))


def write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    """Write equal-length 1-D columns as CSV with a header row; floats with full precision."""
    arrays = {k: np.asarray(v) for k, v in columns.items()}
    lengths = {k: a.shape[0] for k, a in arrays.items()}
    if len(set(lengths.values())) > 1:
        raise ValueError(f"CSV columns of unequal length: {lengths}")
    n = next(iter(lengths.values()), 0)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(arrays))
        for i in range(n):
            w.writerow([_fmt(a[i]) for a in arrays.values()])


def _fmt(v) -> str:
    if isinstance(v, float | np.floating):
        return repr(float(v))
    if isinstance(v, np.bool_ | bool):
        return "true" if v else "false"
    if isinstance(v, np.integer):
        return str(int(v))
    return str(v)


def save_figure(result: FigureResult, spec: FigureSpec, out_dir: Path) -> tuple[Path, Path]:
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    png = out_dir / f"{spec.name}.png"
    csv_path = out_dir / f"{spec.name}.csv"
    write_csv(csv_path, result.columns)
    result.figure.savefig(png, dpi=120, bbox_inches="tight")
    plt.close(result.figure)
    return png, csv_path


def report_section(spec: FigureSpec, result: FigureResult | None, error: str | None, seconds: float) -> str:
    lines = [f"## {spec.name}: {spec.title}", "", f"Reproduces: {spec.source}. Took {seconds:.1f} s.", ""]
    if error is not None:
        lines += [f"**Failed:** {error}", ""]
        return "\n".join(lines)
    lines += [f"![{spec.name}]({spec.name}.png)", "", f"Data: [{spec.name}.csv]({spec.name}.csv)", ""]
    if result.claims:
        lines += ["| claim | paper | this run | verdict |", "| --- | --- | --- | --- |"]
        for c in result.claims:
            verdict = "quoted" if c.passed is None else ("pass" if c.passed else "FAIL")
            text = c.text + (f" ({c.note})" if c.note else "")
            lines.append(f"| {text} | {c.paper} | {c.measured} | {verdict} |")
        lines.append("")
    for note in result.notes:
        lines.append(f"- {note}")
    if result.notes:
        lines.append("")
    return "\n".join(lines)
