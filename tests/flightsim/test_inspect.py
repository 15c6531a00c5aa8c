import json

import numpy as np

from flightsim.cli import main
from flightsim.pipeline import contract_columns
from flightsim.record.rerun_log import FrameLog, RerunRecorder
from flightsim.record.telemetry import TelemetryWriter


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
