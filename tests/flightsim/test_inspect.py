"""flightsim inspect and flightsim recover on whole run directories and on what killed, crashed or disk-full
runs leave behind."""

import json
import struct

import numpy as np

from flightsim.cli import main
from flightsim.pipeline import contract_columns
from flightsim.record import rrd_file
from flightsim.record.rerun_log import FrameLog, RerunRecorder
from flightsim.record.telemetry import PARQUET_NAME, STREAM_NAME, TelemetryWriter, read_telemetry


def test_inspect_reads_back_a_run_directory(tmp_path, capsys):
    with (TelemetryWriter(tmp_path, contract_columns()) as w,
          RerunRecorder(tmp_path / "recording.rrd", recording_id="t", series={"plots/agl/true": "agl_true_m"}) as rec):
        for i in range(3):
            w.write({"frame": i, "sim_time_s": float(i)})
            rec.log_frame(FrameLog(i, float(i), np.zeros(3), np.eye(3), {"agl_true_m": 1.0}))
    (tmp_path / "summary.json").write_text(json.dumps({"frames": 3, "end_reason": "duration"}))
    assert main(["inspect", str(tmp_path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["telemetry"]["rows"] == 3
    assert info["recording"]["frames"] == 3
    assert "plots/agl/true" in info["recording"]["entity_paths"]
    assert info["summary"]["end_reason"] == "duration"


def test_inspect_missing_target_is_one_line_error(tmp_path, capsys):
    assert main(["inspect", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no such file" in err


def test_inspect_corrupt_rrd_is_one_line_error(tmp_path, capsys):
    bad = tmp_path / "x.rrd"
    bad.write_bytes(b"not a recording")
    assert main(["inspect", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "x.rrd" in err


def _recorded_run(out, frames=5):
    """A run directory's telemetry stream (not compacted) and finished recording of ``frames`` frames."""
    w = TelemetryWriter(out, contract_columns())
    with RerunRecorder(out / "recording.rrd", recording_id="t", series={"plots/agl/true": "agl_true_m"}) as rec:
        for i in range(frames):
            w.write({"frame": i, "sim_time_s": float(i)})
            rec.log_frame(FrameLog(i, float(i), np.zeros(3), np.eye(3), {"agl_true_m": 1.0}))
    return w


def _message_ends(path):
    """The byte offsets where each message of an .rrd file ends (its framing: rrd_file's docstring)."""
    data = path.read_bytes()
    ends, off = [], rrd_file.FILE_HEADER_BYTES
    while off + rrd_file.MESSAGE_HEADER_BYTES <= len(data):
        _, length = struct.unpack_from("<QQ", data, off)
        off += rrd_file.MESSAGE_HEADER_BYTES + length
        if off > len(data):
            break
        ends.append(off)
    return ends


def test_a_finished_recording_is_whole_to_the_scanner(tmp_path):
    _recorded_run(tmp_path)
    rrd = tmp_path / "recording.rrd"
    before = rrd.read_bytes()
    extent = rrd_file.scan(rrd)
    assert not extent.truncated and extent.complete == len(before) and extent.messages == len(_message_ends(rrd))
    assert rrd_file.cut_to_complete(rrd) == 0 and rrd.read_bytes() == before


def test_inspect_and_recover_read_every_complete_batch_of_a_cut_stream_and_recording(tmp_path, capsys):
    """A killed or disk-full run: the telemetry stream cut inside its 5th batch, the recording inside a message
    past its 3rd frame. inspect reads 4 rows and the frames before the cut, leaving the files alone; recover
    compacts the stream and cuts the recording, after which inspect reads the same."""
    _recorded_run(tmp_path)
    stream = tmp_path / STREAM_NAME
    whole = stream.read_bytes()
    (tmp_path / "probe").mkdir()
    w = TelemetryWriter(tmp_path / "probe", contract_columns())  # the same rows: where each batch ends
    sizes = []
    for i in range(5):
        w.write({"frame": i, "sim_time_s": float(i)})
        sizes.append((tmp_path / "probe" / STREAM_NAME).stat().st_size)
    stream.write_bytes(whole[: (sizes[3] + sizes[4]) // 2])  # inside the 5th batch
    rrd = tmp_path / "recording.rrd"
    full = rrd_file.scan(rrd)
    ends = _message_ends(rrd)
    cut = (ends[-3] + ends[-2]) // 2  # inside a message: the footer and a frame's messages lost
    rrd.write_bytes(rrd.read_bytes()[:cut])
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    assert main(["inspect", str(tmp_path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["telemetry"] == {"rows": 4, "columns": [c.name for c in contract_columns()],
                                 "file": STREAM_NAME, "complete": False}
    assert info["recording"]["truncated_bytes"] == cut - ends[-3]
    frames = info["recording"]["frames"]
    assert 1 <= frames <= 5 and full.messages > len(ends) - 2
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before  # read, not changed
    assert main(["recover", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "compacted telemetry.arrows to telemetry.parquet (4 rows)" in out
    assert f"cut recording.rrd to its last complete message ({cut - ends[-3]} bytes dropped)" in out
    assert "no summary.json: the run was killed before it ended" in out
    assert rrd.stat().st_size == ends[-3] and not stream.exists()
    assert read_telemetry(tmp_path).column("frame").to_pylist() == [0, 1, 2, 3]
    assert main(["inspect", str(tmp_path), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["recording"]["frames"] == frames and again["recording"]["truncated_bytes"] == 0
    assert again["telemetry"]["rows"] == 4 and again["telemetry"]["file"] == PARQUET_NAME
    assert main(["recover", str(tmp_path)]) == 0 and "nothing to repair" in capsys.readouterr().out


def test_inspect_reads_a_stream_a_crash_left_empty(tmp_path, capsys):
    """A process that died before its first frame (the FCL segfault did) leaves a stream with its schema and no
    batch, which inspect reports as 0 rows; a 0-byte stream (no schema) is reported, not a traceback."""
    TelemetryWriter(tmp_path, contract_columns())  # never closed: the schema alone is on disk
    assert main(["inspect", str(tmp_path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["telemetry"]["rows"] == 0 and len(info["telemetry"]["columns"]) == len(contract_columns())
    (tmp_path / STREAM_NAME).write_bytes(b"")
    assert main(["inspect", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "telemetry: 0 rows, 0 columns in telemetry.arrows (cut short" in out
    assert "the stream holds no schema: the run ended before it wrote one" in out
    assert main(["recover", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "telemetry.arrows: holds no schema" in err
