"""The planned track of a scenario, dead-reckoned from its plan, and where it leaves a finite scene.

``flightsim validate`` warns when the track leaves the terrain: a run that flies past the scene's edge ends
with ``end_reason = "left_terrain"`` once its beam has found no terrain for a second (flightsim.run_state). The
track is the plan flown at its commanded speeds and headings without wind: each cruise, climb, glide or step
goes straight on at its airspeed (its heading, or the one before), a translation and an approach fly to their
point, a hover goes to its position and a vertical descent stays over its point. It is a warning's estimate,
not the flight.
"""

from __future__ import annotations

import math

import numpy as np

from flightsim.scenario.schema import BUILDING_LAYERS

#: Spacing of the track's samples, s.
TRACK_STEP_S = 1.0

#: Ground layers whose footprint follows from their fields: a rectangle (x0, x1, y0, y1) about their centre.
_CENTRED = ("flat", "tilted", "fractal", "craters")


def planned_track(cfg, step_s: float = TRACK_STEP_S) -> np.ndarray:
    """(n, 3) of (time s, east m, north m): the plan dead-reckoned every ``step_s`` up to the duration."""
    a = cfg.aircraft
    if a.initial is None:
        return np.zeros((0, 3))
    pos = np.asarray(a.initial.position_enu_m[:2], float)
    up = float(a.initial.position_enu_m[2])
    heading = math.radians(a.initial.heading_deg)
    legs = []  # (duration s, start (2,), velocity (2,))
    for seg in a.plan:
        kind = seg.type
        if kind in ("translate", "approach"):
            target = np.asarray(seg.target_enu_m if kind == "translate" else seg.touchdown_enu_m, float)[:2]
            speed = seg.speed_m_s if kind == "translate" else seg.airspeed_m_s
            d = target - pos
            dist = float(np.hypot(*d))
            t = min(dist / speed, seg.duration_s) if dist > 0 else 0.0
            v = d / dist * speed if dist > 0 else np.zeros(2)
            if kind == "approach":
                heading = math.radians(seg.heading_deg)
            legs.append((t, pos, v))
            pos = pos + v * t
            continue
        if kind == "hover":
            if seg.position_enu_m is not None:
                pos = np.asarray(seg.position_enu_m[:2], float)
            legs.append((seg.duration_s, pos, np.zeros(2)))
            continue
        if kind == "vertical_descent":
            legs.append((seg.duration_s, pos, np.zeros(2)))
            continue
        if getattr(seg, "heading_deg", None) is not None:
            heading = math.radians(seg.heading_deg)
        t = seg.duration_s
        if kind == "climb" and seg.altitude_m is not None and seg.vertical_speed_m_s:
            t = min(t, max(0.0, (seg.altitude_m - up) / seg.vertical_speed_m_s))
            up = seg.altitude_m
        v = seg.airspeed_m_s * np.array([math.sin(heading), math.cos(heading)])
        legs.append((t, pos, v))
        pos = pos + v * t
    duration = float(cfg.simulation.duration_s)
    times = np.arange(0.0, duration + 1e-9, step_s)
    out = np.empty((len(times), 3))
    out[:, 0] = times
    t0, last = 0.0, (0.0, pos, np.zeros(2))
    filled = np.zeros(len(times), bool)
    for leg in legs:
        t_leg, p0, v = leg
        sel = (times >= t0 - 1e-9) & (times <= t0 + t_leg + 1e-9) & ~filled
        out[sel, 1:] = p0 + np.outer(times[sel] - t0, v)
        filled |= sel
        t0 += t_leg
        last = leg
    rest = ~filled  # past the plan's end: the aircraft stays where the plan left it
    out[rest, 1:] = last[1] + last[2] * last[0] if legs else pos
    return out


def ground_rectangles(cfg) -> list[tuple[float, float, float, float]] | None:
    """The ground layers' footprints (x0, x1, y0, y1), m, or None when a ground layer's extent is known only
    from its file (build the scene to check those)."""
    rects = []
    for layer in cfg.terrain.layers:
        if layer.type in BUILDING_LAYERS or layer.type == "rocks":  # on the ground layers
            continue
        if layer.type not in _CENTRED or getattr(layer, "tile_m", None) is not None:
            return None  # known from its file, or streamed without bounds
        sx, sy = np.broadcast_to(np.asarray(layer.size_m, float), (2,))
        cx, cy = getattr(layer, "center_m", (0.0, 0.0))
        rects.append((cx - sx / 2, cx + sx / 2, cy - sy / 2, cy + sy / 2))
    return rects


def first_off_terrain(track: np.ndarray, on_terrain) -> tuple[float, float, float] | None:
    """(time s, east m, north m) of the first track sample ``on_terrain`` ((n, 2) -> (n,) bool) rejects."""
    if len(track) == 0:
        return None
    ok = np.asarray(on_terrain(track[:, 1:]), bool)
    off = np.flatnonzero(~ok)
    return None if len(off) == 0 else tuple(float(v) for v in track[off[0]])


def in_rectangles(rects):
    """The ``on_terrain`` test of a list of rectangles (x0, x1, y0, y1)."""
    r = np.asarray(rects, float).reshape(-1, 4)

    def inside(xy: np.ndarray) -> np.ndarray:
        x, y = xy[:, :1], xy[:, 1:2]
        return np.any((x >= r[:, 0]) & (x <= r[:, 1]) & (y >= r[:, 2]) & (y <= r[:, 3]), axis=1)

    return inside


def scene_frame_of(cfg):
    """The scenario's ENU patch on its planet (flightsim.fdm.SceneFrame)."""
    from flightsim.fdm import EARTH, MARS, SceneFrame

    s = cfg.simulation
    return SceneFrame(MARS if s.planet == "mars" else EARTH, math.radians(s.origin_lat_deg),
                      math.radians(s.origin_lon_deg), s.origin_alt_m)


def dem_window(layer, cfg) -> tuple[float, float, float, float]:
    """The scene rectangle (x0, x1, y0, y1) a dem layer reads: ``window_m`` about ``center_m``, or the planned
    track's extent (:func:`planned_track`) plus ``margin_m``."""
    if layer.window_m is not None:
        sx, sy = np.broadcast_to(np.asarray(layer.window_m, float), (2,))
        cx, cy = layer.center_m
        return cx - sx / 2, cx + sx / 2, cy - sy / 2, cy + sy / 2
    track = planned_track(cfg)
    xy = track[:, 1:] if len(track) else np.zeros((1, 2))
    m = layer.margin_m
    return (float(xy[:, 0].min() - m), float(xy[:, 0].max() + m), float(xy[:, 1].min() - m),
            float(xy[:, 1].max() + m))


def dem_cover(layer, cfg, base_dir, index: int = 0):
    """The ``on_terrain`` test of a dem layer from its raster's bounds alone (its metadata, no pixel read): a point
    is on it where it lies between the raster's outer pixel centres (the mesh's vertices), and, for a layer read
    in one window (no ``tile_px``), inside that window (:func:`dem_window`). No-data holes inside
    are not seen. A raster that cannot be read is a UserError naming the layer."""
    from pathlib import Path

    from flightsim.errors import UserError
    from terrain.dem import DemSource
    from terrain.errors import TerrainError

    frame = scene_frame_of(cfg)
    try:
        src = DemSource(Path(base_dir) / layer.path, cfg.simulation.planet, frame.ecef_to_enu, frame.enu_to_ecef,
                        layer.vertical_datum, layer.datum_height_m, layer.z_scale, layer.band)
    except TerrainError as err:
        raise UserError(f"terrain.layers.{index} ({layer.name or 'dem'}): {err}") from None
    window = None if layer.tile_px is not None else dem_window(layer, cfg)

    def inside(xy: np.ndarray) -> np.ndarray:
        cr = src.pixel_of(xy)
        ok = (cr[:, 0] >= 0.5) & (cr[:, 0] <= src.width - 0.5) & (cr[:, 1] >= 0.5) & (cr[:, 1] <= src.height - 0.5)
        if window is not None:
            ok &= in_rectangles([window])(xy)
        return ok

    return inside


def track_leaves_terrain(cfg, scene=None, base_dir=None) -> tuple[float, float, float] | None:
    """Where the planned track first leaves the terrain, (time s, east m, north m), or None (it stays on it, or
    the scene's extent is not known without building it and ``scene`` is None). With ``scene`` (a built
    terrain.scene.Scene) a point is on the terrain where the scene has a surface under it. Without it, the ground
    layers' rectangles, and with ``base_dir`` (the scenario's folder) the dem layers' raster bounds (:func:`dem_cover`);
    a point is on the terrain where one of them covers it."""
    track = planned_track(cfg)
    if scene is not None and scene.streams:
        return None  # streamed tiles: the scene has no edge
    if scene is not None:
        return first_off_terrain(track, lambda xy: np.isfinite(scene.terrain_height(xy)))
    dems = [(i, layer) for i, layer in enumerate(cfg.terrain.layers) if layer.type == "dem"]
    if dems and base_dir is not None and len(track):
        rest = cfg.model_copy(update={"terrain": cfg.terrain.model_copy(update={"layers": [
            layer for layer in cfg.terrain.layers if layer.type != "dem"]})})
        rects = ground_rectangles(rest)
        if rects is None:
            return None
        tests = [dem_cover(layer, cfg, base_dir, i) for i, layer in dems] + [in_rectangles(rects)]
        return first_off_terrain(track, lambda xy: np.any([t(xy) for t in tests], axis=0))
    rects = ground_rectangles(cfg)
    if rects is None:
        return None
    return first_off_terrain(track, in_rectangles(rects))
