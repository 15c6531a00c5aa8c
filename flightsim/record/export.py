"""A run's data in other formats (``flightsim export RUN --format mcap|csv|mat --out FILE``).

- ``mcap``: one message a frame on each channel, logged (and published) at the frame's simulation time, JSON
  encoded with a JSON schema: ``/pose`` (Foxglove's ``foxglove.PoseInFrame``: the antenna's position and the
  body's true attitude in the ``enu`` scene frame, docs/conventions.md), ``/scene`` (``foxglove.SceneUpdate``:
  the aircraft as a box entity at that pose), ``/altimeter`` (``flightsim.Altimeter``: the telemetry row, every
  column, null where invalid; each property's description carries its unit) and ``/events`` (``flightsim.Events``:
  the frame's events, saved with ``--save-if``; empty lists otherwise);
- ``csv``: the telemetry, a header line of column names, null cells empty, list cells as JSON;
- ``mat``: a MATLAB file (v5) with struct ``telemetry`` (one vector a column, NaN where null; list columns as
  cells), struct ``units``, and with ``--save-if`` ``if_samples`` (frame x element x ramp x sample) and
  ``if_frame``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa

from flightsim.errors import UserError
from flightsim.record.telemetry import read_telemetry

FORMATS = ("mcap", "csv", "mat")


def _columns(table: pa.Table) -> dict[str, list]:
    return {name: table.column(name).to_pylist() for name in table.column_names}


def _null_safe(v):
    """A cell for JSON: None for a float that is not finite (NaN is not JSON)."""
    if isinstance(v, float) and not np.isfinite(v):
        return None
    if isinstance(v, list):
        return [_null_safe(x) for x in v]
    return v


# --- MCAP ---------------------------------------------------------------------------------------------------
def _vec(*names):
    return {"type": "object", "properties": {n: {"type": "number"} for n in names}}


_TIME = {"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0},
                                          "nsec": {"type": "integer", "minimum": 0}}}
_POSE = {"type": "object", "properties": {"position": _vec("x", "y", "z"), "orientation": _vec("x", "y", "z", "w")}}
POSE_IN_FRAME = {"title": "foxglove.PoseInFrame", "type": "object",
                 "properties": {"timestamp": _TIME, "frame_id": {"type": "string"}, "pose": _POSE}}
_CUBE = {"type": "object",
         "properties": {"pose": _POSE, "size": _vec("x", "y", "z"), "color": _vec("r", "g", "b", "a")}}
_ENTITY = {"type": "object", "properties": {
    "timestamp": _TIME, "frame_id": {"type": "string"}, "id": {"type": "string"}, "lifetime": _TIME,
    "frame_locked": {"type": "boolean"}, "metadata": {"type": "array"}, "arrows": {"type": "array"},
    "cubes": {"type": "array", "items": _CUBE}, "spheres": {"type": "array"}, "cylinders": {"type": "array"},
    "lines": {"type": "array"}, "triangles": {"type": "array"}, "texts": {"type": "array"},
    "models": {"type": "array"}}}
SCENE_UPDATE = {"title": "foxglove.SceneUpdate", "type": "object",
                "properties": {"deletions": {"type": "array"}, "entities": {"type": "array", "items": _ENTITY}}}
EVENTS = {"title": "flightsim.Events", "type": "object", "properties": {
    "frame": {"type": "integer"}, "sim_time_s": {"type": "number"},
    "events": {"type": "array", "items": {"type": "object", "properties": {
        "level": {"type": "string", "enum": ["INFO", "WARN", "ERROR"]}, "text": {"type": "string"}}}}}}


def _json_type(t: pa.DataType) -> dict:
    if pa.types.is_boolean(t):
        return {"type": ["boolean", "null"]}
    if pa.types.is_integer(t):
        return {"type": ["integer", "null"]}
    if pa.types.is_floating(t):
        return {"type": ["number", "null"]}
    if pa.types.is_list(t):
        return {"type": ["array", "null"], "items": _json_type(t.value_type)}
    return {"type": ["string", "null"]}


def altimeter_schema(schema: pa.Schema) -> dict:
    """The JSON schema of the telemetry row: a property a column, its unit in the description."""
    props = {}
    for f in schema:
        meta = {k.decode(): v.decode() for k, v in (f.metadata or {}).items()}
        props[f.name] = {**_json_type(f.type), "description": f"{meta.get('description', '')} "
                         f"[{meta.get('unit', '')}]".strip()}
    return {"title": "flightsim.Altimeter", "type": "object", "properties": props}


def quaternions(roll, pitch, yaw) -> np.ndarray:
    """(n, 4) x, y, z, w of the body (FRD) -> scene (ENU) rotation, radar.frames.body_to_scene, per frame."""
    from scipy.spatial.transform import Rotation

    from radar.frames import NED_TO_ENU

    body_to_ned = Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll]))
    return (Rotation.from_matrix(NED_TO_ENU) * body_to_ned).as_quat()


def _stamp(ns: int) -> dict:
    return {"sec": int(ns // 1_000_000_000), "nsec": int(ns % 1_000_000_000)}


def write_mcap(run_dir: Path, out: Path, box_m=(0.5, 0.5, 0.2)) -> int:
    """The MCAP file of a run; returns the messages written."""
    from mcap.writer import Writer

    table = read_telemetry(run_dir)
    cols = _columns(table)
    n = table.num_rows
    t_ns = np.round(np.asarray(cols["sim_time_s"], float) * 1e9).astype(np.int64)
    pos = np.column_stack([np.asarray(cols[c], float) for c in ("east_m", "north_m", "up_m")])
    quat = quaternions(*(np.asarray(cols[c], float) for c in ("roll_rad", "pitch_rad", "yaw_rad")))
    events = _saved_events(run_dir, n)
    messages = 0
    with open(out, "wb") as fh:
        w = Writer(fh)
        w.start(profile="", library="flightsim")
        ids = {}
        for topic, schema in (("/pose", POSE_IN_FRAME), ("/scene", SCENE_UPDATE),
                              ("/altimeter", altimeter_schema(table.schema)), ("/events", EVENTS)):
            sid = w.register_schema(schema["title"], "jsonschema", json.dumps(schema).encode())
            ids[topic] = w.register_channel(topic, "json", sid)
        for k in range(n):
            stamp = _stamp(int(t_ns[k]))
            pose = {"position": dict(zip("xyz", map(float, pos[k]), strict=True)),
                    "orientation": dict(zip("xyzw", map(float, quat[k]), strict=True))}
            entity = {"timestamp": stamp, "frame_id": "enu", "id": "aircraft", "lifetime": _stamp(0),
                      "frame_locked": False, "metadata": [], "arrows": [], "spheres": [], "cylinders": [],
                      "lines": [], "triangles": [], "texts": [], "models": [],
                      "cubes": [{"pose": pose, "size": dict(zip("xyz", map(float, box_m), strict=True)),
                                 "color": {"r": 0.9, "g": 0.5, "b": 0.1, "a": 1.0}}]}
            row = {name: _null_safe(cols[name][k]) for name in table.column_names}
            payloads = {"/pose": {"timestamp": stamp, "frame_id": "enu", "pose": pose},
                        "/scene": {"deletions": [], "entities": [entity]},
                        "/altimeter": row,
                        "/events": {"frame": row["frame"], "sim_time_s": row["sim_time_s"],
                                    "events": [{"level": lv, "text": tx} for lv, tx in events[k]]}}
            for topic, msg in payloads.items():
                w.add_message(ids[topic], log_time=int(t_ns[k]), publish_time=int(t_ns[k]), sequence=k,
                              data=json.dumps(msg, allow_nan=False).encode())
                messages += 1
        w.finish()
    return messages


def _saved_events(run_dir: Path, n: int) -> list:
    from flightsim.record.raw_if import IF_NAME, RawRun

    if not (Path(run_dir) / IF_NAME).is_dir():
        return [[] for _ in range(n)]
    raw = RawRun(run_dir)
    return [raw.events(k) for k in range(n)]


# --- CSV, MAT -----------------------------------------------------------------------------------------------
def write_csv(run_dir: Path, out: Path) -> int:
    """The telemetry as CSV; returns the rows written."""
    import pyarrow.csv as pacsv

    table = read_telemetry(run_dir)
    for i, f in enumerate(table.schema):
        if pa.types.is_list(f.type):  # CSV has no list cells: JSON text
            cells = [None if v is None else json.dumps(_null_safe(v)) for v in table.column(i).to_pylist()]
            field = pa.field(f.name, pa.string(), metadata=f.metadata)
            table = table.set_column(i, field, pa.array(cells, pa.string()))
    pacsv.write_csv(table, str(out))
    return table.num_rows


def _mat_column(col: pa.ChunkedArray):
    t = col.type
    if pa.types.is_list(t):
        cells = np.empty(len(col), dtype=object)
        for i, v in enumerate(col.to_pylist()):
            cells[i] = np.array([np.nan if x is None else x for x in (v or [])], float)
        return cells
    if pa.types.is_boolean(t) and col.null_count == 0:
        return np.asarray(col.to_numpy(zero_copy_only=False), bool)
    if (pa.types.is_integer(t) and col.null_count == 0) or pa.types.is_string(t):
        return col.to_numpy(zero_copy_only=False)
    return np.asarray(col.cast(pa.float64()).fill_null(np.nan).to_numpy(zero_copy_only=False), float)


def write_mat(run_dir: Path, out: Path) -> int:
    """The telemetry (and the saved IF) as a MATLAB file; returns the frames written."""
    import scipy.io

    from flightsim.record.raw_if import IF_NAME, RawRun

    table = read_telemetry(run_dir)
    units = {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in table.schema}
    data: dict = {"telemetry": {name: _mat_column(table.column(name)) for name in table.column_names},
                  "units": units}
    if (Path(run_dir) / IF_NAME).is_dir():
        raw = RawRun(run_dir)
        data["if_samples"] = np.asarray(raw.if_array[: raw.n_frames])
        data["if_frame"] = raw.column("frame")
        if "n_samples" in raw.columns and np.any(raw.column("n_samples") != raw.if_array.shape[-1]):
            data["if_n_samples"] = raw.column("n_samples")  # radar modes: each frame's own, the rest zeros
    scipy.io.savemat(str(out), data, do_compression=True, long_field_names=True, oned_as="column")
    return table.num_rows


WRITERS = {"mcap": write_mcap, "csv": write_csv, "mat": write_mat}


def export(run_dir: Path, fmt: str, out: Path) -> int:
    if fmt not in WRITERS:
        raise UserError(f"--format {fmt!r}: one of {', '.join(FORMATS)}")
    return WRITERS[fmt](Path(run_dir), Path(out))
