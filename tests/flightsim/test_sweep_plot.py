"""``flightsim sweep-plot`` on a real sweep's results.parquet: the printed means and t intervals, the PNG, errors."""

from __future__ import annotations

import math
import shutil
import struct
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest
from scipy import stats

from flightsim.cli import main
from flightsim.sweep import run_sweep

SWEEP = """
[sweep]
name = "pitch_small"
task = "pitch_doppler"
seed = 3
repeats = 3
[sweep.base]
trials = 4
[[sweep.parameter]]
field = "shape"
values = ["triangle", "sawtooth"]
[[sweep.parameter]]
field = "pitch_deg"
values = [-5.0, 0.0, 5.0]
"""


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory) -> Path:
    """18 runs of the pitch study (3 repeats of 2 shapes x 3 pitches), in this process."""
    root = tmp_path_factory.mktemp("plot")
    (root / "sweep.toml").write_text(SWEEP)
    report = run_sweep(root / "sweep.toml", root / "out", workers=0, progress=False)
    assert report.errors == 0
    return root / "out"


def _table(out: str) -> tuple[str, list[str], list[list[str]]]:
    """The summary line, the header and the rows that sweep-plot printed."""
    first, head, *rows = out.strip().splitlines()
    return first, head.split(), [r.split() for r in rows]


def _expected(rows: list[dict], metric: str, shape: str, pitch: float) -> tuple[int, float, float]:
    """n, mean and the 95 % t half-width of the ok runs at one point, with numpy and scipy."""
    v = np.array([r[metric] for r in rows if r["status"] == "ok" and r["shape"] == shape and r["pitch_deg"] == pitch])
    half = stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size) if v.size > 1 else math.nan
    return v.size, float(v.mean()), half


def _png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_sweep_plot_prints_the_mean_and_t_interval_of_every_point(sweep_dir, capsys):
    assert main(["sweep-plot", str(sweep_dir), "--x", "pitch_deg", "--y", "range_error_m", "--by", "shape"]) == 0
    first, head, rows = _table(capsys.readouterr().out)
    png = sweep_dir / "range_error_m_vs_pitch_deg.png"
    assert first.endswith(f"18 of 18 runs with status ok -> {png}")
    assert head == ["shape", "pitch_deg", "metric", "n", "mean", "ci95_half", "ci95_low", "ci95_high"]
    assert [(r[0], float(r[1])) for r in rows] == [(s, p) for s in ("sawtooth", "triangle") for p in (-5, 0, 5)]
    results = pq.read_table(sweep_dir / "results.parquet").to_pylist()
    for shape, pitch, metric, n, mean, half, low, high in rows:
        want_n, want_mean, want_half = _expected(results, metric, shape, float(pitch))
        assert int(n) == want_n == 3
        assert float(mean) == pytest.approx(want_mean, rel=1e-5, abs=1e-12)
        assert float(half) == pytest.approx(want_half, rel=1e-5, abs=0)
        assert float(low) == pytest.approx(want_mean - want_half, rel=1e-5, abs=1e-5 * want_half)
        assert float(high) == pytest.approx(want_mean + want_half, rel=1e-5, abs=1e-5 * want_half)
    assert float(rows[2][4]) == pytest.approx(-25.2, abs=0.2)  # the sawtooth at +5 deg: -v_r f_c / S
    assert _png_size(png) == (840, 540)  # 7 x 4.5 in at 120 dpi
    assert 15_000 < png.stat().st_size < 500_000  # lines, markers and text, not a blank canvas


def test_a_second_y_is_overlaid_and_a_metric_without_values_has_no_point(sweep_dir, tmp_path, capsys):
    out = tmp_path / "sub" / "doppler.png"
    args = ["sweep-plot", str(sweep_dir), "--x", "pitch_deg", "--y", "doppler_hz", "--y", "doppler_closed_form_hz",
            "--by", "shape", "--out", str(out)]
    assert main(args) == 0
    _, _, rows = _table(capsys.readouterr().out)
    by_key = {(r[0], float(r[1]), r[2]): r[3:] for r in rows}
    assert len(by_key) == 12
    # a sawtooth has no down ramp: its measured Doppler is NaN in every run, so the point has no run
    assert by_key[("sawtooth", 5.0, "doppler_hz")] == ["0", "nan", "-", "-", "-"]
    measured, closed = by_key[("triangle", 5.0, "doppler_hz")], by_key[("triangle", 5.0, "doppler_closed_form_hz")]
    assert int(measured[0]) == 3 and float(measured[1]) == pytest.approx(float(closed[1]), rel=0.01, abs=0)
    assert float(closed[1]) == pytest.approx(2 * 58.0 * math.sin(math.radians(5.0)) * 24.15e9 / 299_792_458.0,
                                             rel=1e-5, abs=0)
    assert _png_size(out) == (840, 540) and out.stat().st_size > 15_000


def test_only_ok_runs_count_and_a_point_of_one_run_has_no_interval(sweep_dir, tmp_path, capsys):
    target = tmp_path / "edited"
    shutil.copytree(sweep_dir, target)
    table = pq.read_table(target / "results.parquet")
    ids = table.column("run_id").to_pylist()
    shapes, pitches = table.column("shape").to_pylist(), table.column("pitch_deg").to_pylist()
    bad = [i for i, s, p in zip(ids, shapes, pitches, strict=True) if s == "triangle" and p == 5.0][:2]
    bad += [i for i, s, p in zip(ids, shapes, pitches, strict=True) if s == "sawtooth" and p == 0.0][:1]
    failed = pc.is_in(table.column("run_id"), pa.array(bad))
    table = table.set_column(table.column_names.index("status"), "status",
                             pc.if_else(failed, "error", table.column("status")))
    table = table.set_column(table.column_names.index("range_error_m"), "range_error_m",
                             pc.if_else(failed, 1e6, table.column("range_error_m")))
    pq.write_table(table, target / "results.parquet")
    assert main(["sweep-plot", str(target), "--x", "pitch_deg", "--y", "range_error_m", "--by", "shape"]) == 0
    first, _, rows = _table(capsys.readouterr().out)
    assert "15 of 18 runs with status ok" in first
    by_key = {(r[0], float(r[1])): r[3:] for r in rows}
    edited = table.to_pylist()
    n, mean, _ = _expected(edited, "range_error_m", "triangle", 5.0)
    assert n == 1 and by_key[("triangle", 5.0)][0] == "1" and by_key[("triangle", 5.0)][2:] == ["-", "-", "-"]
    assert float(by_key[("triangle", 5.0)][1]) == pytest.approx(mean, rel=1e-5, abs=0)
    n, mean, half = _expected(edited, "range_error_m", "sawtooth", 0.0)
    assert n == 2 and by_key[("sawtooth", 0.0)][0] == "2"
    assert float(by_key[("sawtooth", 0.0)][1]) == pytest.approx(mean, rel=1e-5, abs=1e-12)
    assert float(by_key[("sawtooth", 0.0)][2]) == pytest.approx(half, rel=1e-5, abs=0)  # t_{0.975, 1} = 12.7


def test_a_string_parameter_on_x_is_a_categorical_axis(sweep_dir, tmp_path, capsys):
    out = tmp_path / "by_shape.png"
    assert main(["sweep-plot", str(sweep_dir), "--x", "shape", "--y", "range_error_m", "--by", "pitch_deg",
                 "--out", str(out)]) == 0
    _, head, rows = _table(capsys.readouterr().out)
    assert head[:2] == ["pitch_deg", "shape"] and len(rows) == 6
    assert _png_size(out) == (840, 540)


@pytest.mark.parametrize(("args", "message"), [
    (["--x", "pitch", "--y", "range_error_m"],
     "--x pitch: no such parameter in {path}; parameters: shape, pitch_deg"),
    (["--x", "pitch_deg", "--y", "range_err"], "--y range_err: no such metric in {path}; metrics: "
     "radial_velocity_closed_form_mps, radial_velocity_mps, doppler_hz,"),
    (["--x", "pitch_deg", "--y", "status"], "--y status: no such metric in {path}; metrics: "),
    (["--x", "pitch_deg", "--y", "range_error_m", "--by", "pitch_deg"],
     "--by pitch_deg: no such parameter in {path}; parameters: shape"),
    (["--x", "range_error_m", "--y", "pitch_deg"], "--x range_error_m: no such parameter in {path}; parameters: "),
    (["--x", "pitch_deg", "--y", "range_error_m", "--out", "plot.jpg"], "--out plot.jpg: must be a .png file"),
])
def test_bad_flags_are_one_line_errors_naming_the_flag_and_the_columns(sweep_dir, capsys, args, message):
    assert main(["sweep-plot", str(sweep_dir), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("flightsim sweep-plot: error: " + message.format(path=sweep_dir / "results.parquet"))


def test_a_directory_without_results_is_a_one_line_error(tmp_path, capsys):
    assert main(["sweep-plot", str(tmp_path), "--x", "pitch_deg", "--y", "doppler_hz"]) == 2
    err = capsys.readouterr().err
    assert err == f"flightsim sweep-plot: error: {tmp_path}: no results.parquet (not a sweep's output directory, " \
                  "or no run has finished)\n"
