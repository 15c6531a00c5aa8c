import os
import subprocess
import sys
import textwrap

import pyarrow.parquet as pq
import pytest

from flightsim.pipeline import contract_columns
from flightsim.record.telemetry import (
    PARQUET_NAME,
    STREAM_NAME,
    TelemetryWriter,
    compact,
    read_telemetry,
    units,
)

TELEMETRY_COLUMNS = contract_columns()


def test_rows_compact_to_parquet_with_units_and_nan_for_missing(tmp_path):
    with TelemetryWriter(tmp_path, TELEMETRY_COLUMNS) as w:
        for i in range(5):
            w.write({"frame": i, "sim_time_s": 0.1 * i, "agl_true_m": 10.0 - i, "agl_single_valid": i % 2 == 0})
    assert not (tmp_path / STREAM_NAME).exists()
    table = pq.read_table(tmp_path / PARQUET_NAME)
    assert table.num_rows == 5
    assert table.column_names == [c.name for c in TELEMETRY_COLUMNS]
    assert table["agl_true_m"].to_pylist() == [10.0, 9.0, 8.0, 7.0, 6.0]
    assert table["agl_array_m"].to_pylist() == [None] * 5  # invalid is null, never 0 nor NaN
    assert table["agl_array_m"].null_count == 5
    u = units(table)
    assert u["sim_time_s"] == "s" and u["vz_true_mps"] == "m/s" and u["snr_db"] == "dB"


def test_unknown_column_is_an_error(tmp_path):
    w = TelemetryWriter(tmp_path, TELEMETRY_COLUMNS)
    with pytest.raises(KeyError, match="agl_tru_m"):
        w.write({"agl_tru_m": 1.0})
    w.close()


def test_a_killed_writer_keeps_its_frames(tmp_path):
    # a child process writes 7 rows and is killed without closing; its frames must survive
    code = textwrap.dedent(
        f"""
        import os, signal
        from flightsim.pipeline import contract_columns
        from flightsim.record.telemetry import TelemetryWriter
        w = TelemetryWriter({str(tmp_path)!r}, contract_columns())
        for i in range(7):
            w.write({{"frame": i, "sim_time_s": float(i)}})
        os.kill(os.getpid(), signal.SIGKILL)
        """
    )
    env = dict(os.environ, PYTHONPATH=os.getcwd())
    proc = subprocess.run([sys.executable, "-c", code], env=env, cwd=os.getcwd())
    assert proc.returncode != 0
    assert read_telemetry(tmp_path).num_rows == 7  # readable before compaction
    table = compact(tmp_path)
    assert table["frame"].to_pylist() == list(range(7))
    assert (tmp_path / PARQUET_NAME).exists()
