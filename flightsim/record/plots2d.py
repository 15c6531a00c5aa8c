"""Plots drawn in a Rerun 2-D view: a line of decibels over an axis in its own unit (the beat spectrum over
range, a ULA's beam power over angle) with its axes, ticks and marked values, and a heat map (a URA's beam power
over azimuth and elevation) as a colour image. The viewer has no x-y plot of its own: these are the primitives
(strips, labelled points, an RGB image) a Spatial2DView shows. Screen y grows downwards, so a level is drawn at
``-(dB - top) * scale``: louder is higher."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: A perceptually ordered colour map (anchors of matplotlib's viridis), interpolated linearly.
_HEAT = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], dtype=float)


def heat_colours(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """(…, 3) uint8 colours of ``values`` on the heat map between ``lo`` and ``hi`` (NaN: the lowest)."""
    t = np.clip((np.nan_to_num(np.asarray(values, float), nan=lo) - lo) / max(hi - lo, 1e-12), 0.0, 1.0)
    x = t * (len(_HEAT) - 1)
    i = np.minimum(x.astype(int), len(_HEAT) - 2)
    f = (x - i)[..., None]
    return np.round(_HEAT[i] * (1 - f) + _HEAT[i + 1] * f).astype(np.uint8)


def heat_image(power_db: np.ndarray, span_db: float = 30.0) -> np.ndarray:
    """(rows, cols, 3) uint8: the top ``span_db`` of ``power_db`` (rows, cols) on the heat map."""
    finite = np.isfinite(power_db)
    top = float(np.max(power_db[finite])) if finite.any() else 0.0
    return heat_colours(power_db, top - span_db, top)


def _nice_step(span: float, ticks: int = 5) -> float:
    raw = max(span, 1e-12) / ticks
    mag = 10.0 ** math.floor(math.log10(raw))
    return next(m * mag for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * mag >= raw)


@dataclass(frozen=True)
class LinePlot:
    """A line plot's primitives in view coordinates: ``curve`` (n, 2); ``axes`` two strips (the x axis, the
    y axis); ``ticks`` (k, 2) with ``tick_labels``; ``marks`` vertical strips (m, 2, 2) with ``mark_labels`` and
    ``mark_colours`` (m,); the mapping ``y_of(dB)``."""

    curve: np.ndarray
    axes: list
    ticks: np.ndarray
    tick_labels: list
    marks: np.ndarray
    mark_labels: list
    mark_colours: list
    top_db: float
    scale: float

    def y_of(self, db) -> np.ndarray:
        return -(np.asarray(db, float) - self.top_db) * self.scale


def line_plot(x: np.ndarray, db: np.ndarray, x_unit: str, marks=(), span_db: float = 80.0,
              aspect: float = 2.5) -> LinePlot:
    """``db`` over ``x`` (in ``x_unit``), the top ``span_db`` shown, drawn ``aspect`` times wider than high;
    ``marks`` (label, x, colour) become vertical lines up from the x axis (those inside its x range), the first
    to the top and each next one 8 % of the height shorter, so that labels of close marks do not overlap."""
    x = np.asarray(x, float)
    db = np.asarray(db, float)
    finite = np.isfinite(db)
    top = 10.0 * math.ceil((float(np.max(db[finite])) if finite.any() else 0.0) / 10.0)
    floor = top - span_db
    x0, x1 = float(x[0]), float(x[-1])
    width = max(x1 - x0, 1e-9)
    scale = width / (aspect * span_db)
    plot = LinePlot(np.zeros((0, 2)), [], np.zeros((0, 2)), [], np.zeros((0, 2, 2)), [], [], top, scale)
    y = plot.y_of(np.clip(np.where(finite, db, floor), floor, top))
    bottom = float(plot.y_of(floor))
    step_x, step_y = _nice_step(width), _nice_step(span_db, 4)
    tx = np.arange(math.ceil(x0 / step_x) * step_x, x1 + 1e-9 * width, step_x)
    ty = np.arange(top, floor - 1e-9, -step_y)
    ticks = np.concatenate([np.column_stack([tx, np.full(tx.size, bottom)]),
                            np.column_stack([np.full(ty.size, x0), plot.y_of(ty)])])
    labels = [f"{v:g} {x_unit}" for v in tx] + [f"{v:g} dB" for v in ty]
    marks = [(label, float(v), c) for label, v, c in marks if np.isfinite(v) and x0 <= v <= x1]
    at = np.array([v for _, v, _ in marks], float)
    tops = 0.08 * bottom * np.arange(at.size)  # each mark's line a little shorter: their labels apart
    strips = np.stack([np.column_stack([at, np.full(at.size, bottom)]), np.column_stack([at, tops])], axis=1)
    return LinePlot(np.column_stack([x, y]), [np.array([[x0, bottom], [x1, bottom]]), np.array([[x0, bottom],
                                                                                              [x0, 0.0]])],
                    ticks, labels, strips, [m[0] for m in marks], [m[2] for m in marks], top, scale)
