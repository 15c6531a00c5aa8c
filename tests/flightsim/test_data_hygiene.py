"""What a user sees of a run's data: telemetry that SQL reads right (an invalid value is null, so DuckDB's ``avg``
leaves it out), every column with a unit and a description, a printed summary naming each error's truth and
the run's files, and commands that stop quietly when their reader goes away."""

import math
import subprocess
import sys
from pathlib import Path

import pyarrow as pa
import pytest

from flightsim.cli import main
from flightsim.estimators import ESTIMATORS
from flightsim.pipeline import FRAME_OUTPUTS, mode_output
from flightsim.record.telemetry import Column, TelemetryWriter, read_telemetry

ROOT = Path(__file__).resolve().parents[2]
URBAN_SHORT = ["--set", "simulation.duration_s=2.0", "--set", "radar.frame_rate_hz=4.0", "--set",
               "processing.n_rays=2048", "--set", "output.rerun=false"]


def test_not_finite_floats_are_written_as_null_and_read_back_as_nan(tmp_path):
    cols = [Column("frame", pa.int64(), "1", "frame"), Column("x_m", pa.float64(), "m", "x"),
            Column("items_m", pa.list_(pa.float64()), "m", "items")]
    with TelemetryWriter(tmp_path, cols) as w:
        w.write({"frame": 0, "x_m": math.nan, "items_m": [1.0, math.nan]})
        w.write({"frame": 1, "x_m": math.inf, "items_m": None})
        w.write({"frame": 2, "x_m": 2.5})
    t = read_telemetry(tmp_path)
    assert t["x_m"].to_pylist() == [None, None, 2.5]
    assert t["items_m"].to_pylist() == [[1.0, None], None, None]
    assert [math.isnan(v) for v in t["x_m"].to_numpy()] == [True, True, False]  # NaN again in numpy


def test_every_column_has_a_unit_and_a_description():
    outputs = list(FRAME_OUTPUTS) + [mode_output(("a", "b"))]
    for cls in ESTIMATORS.values():
        outputs += list(cls.outputs)
    from flightsim.estimators.single import TRIANGLES

    outputs.append(TRIANGLES)
    missing = [o.name for o in outputs if not o.unit or not o.description.strip()]
    assert not missing, missing


def test_urban_telemetry_in_sql_matches_the_summary_and_run_prints_its_files(tmp_path, capsys):
    duckdb = pytest.importorskip("duckdb")
    out = tmp_path / "run"
    assert main(["run", str(ROOT / "scenarios" / "earth_landing_urban.toml"), "--out", str(out), "--quiet",
                 *URBAN_SHORT]) == 0
    printed = capsys.readouterr().out
    import json

    summary = json.loads((out / "summary.json").read_text())
    parquet = str(out / "telemetry.parquet")
    con = duckdb.connect()
    mae = con.execute(f"select avg(abs(agl_array_m - agl_true_m)) from '{parquet}'").fetchone()[0]
    want = summary["rmse"]["agl_array_m"]["mean_abs_error"]
    assert math.isfinite(mae) and mae == pytest.approx(want, rel=1e-12, abs=0)
    assert summary["rmse"]["agl_array_m"]["rmse"] >= mae > 0
    # no NaN left in any float column: an invalid value is null, and some are (no obstacle in every frame)
    table = read_telemetry(out)
    floats = [f.name for f in table.schema if pa.types.is_floating(f.type)]
    nans = con.execute("select " + ", ".join(f"count(*) filter (where isnan({c}))" for c in floats)
                       + f" from '{parquet}'").fetchone()
    assert dict(zip(floats, nans)) == dict.fromkeys(floats, 0)
    assert table["obstacle_range_m"].null_count > 0 and table["obstacle_valid"].null_count == 0
    # the printed summary names each error's truth, and the run ends by naming its directory and files
    assert "agl_single_m vs nearest_in_beam_m" in printed and "agl_array_m vs agl_true_m" in printed
    assert "agl_single_m vs agl_true_m" in printed  # also_against
    tail = printed.rstrip().splitlines()
    files = [ln.split()[0] for ln in tail[-3:]]
    assert tail[-4] == f"run directory: {out}"
    assert files == ["scenario.resolved.toml", "summary.json", "telemetry.parquet"]


def test_a_closed_pipe_ends_quietly():
    proc = subprocess.run(f"'{sys.executable}' -m flightsim.cli schema | head -n 2", shell=True, cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.stdout.splitlines()[0] == "{"
    assert proc.stderr == ""
