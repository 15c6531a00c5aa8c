"""Raw data products and exports: ``run --save-if`` (if.zarr, paths.parquet), ``reprocess`` bit for bit and
with a changed processing field, ``export`` to MCAP (read back with the mcap reader), CSV and MATLAB."""

from __future__ import annotations

import json
import math

import numpy as np
import pyarrow.parquet as pq
import pytest

from flightsim.cli import main
from flightsim.errors import UserError
from flightsim.record.raw_if import PATHS_NAME, RawRun
from flightsim.record.reprocess import reprocess
from flightsim.record.telemetry import read_telemetry
from flightsim.runner import Simulation
from flightsim.scenario import scenario_from_dict
from radar.frames import body_to_scene
from tests.flightsim.test_runner import hover_data


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    out = tmp_path_factory.mktemp("saved")
    table, _ = Simulation(scenario_from_dict(hover_data())).run(out, save_if=True)
    return out, table


def test_reprocess_unchanged_is_bit_identical(saved, tmp_path):
    run, table = saved
    again = reprocess(run, tmp_path / "re")
    assert again.schema.equals(table.schema, check_metadata=True)
    for name in table.column_names:  # bit for bit: the doubles' bytes, NaN and nulls included
        a, b = table.column(name).combine_chunks(), again.column(name).combine_chunks()
        assert a.equals(b), name
    assert read_telemetry(tmp_path / "re").equals(read_telemetry(run))


def test_reprocess_peak_differs_and_matches_a_fresh_run(saved, tmp_path):
    run, table = saved
    peak = reprocess(run, tmp_path / "peak", ["processing.single_method=peak"])
    assert not peak.column("agl_single_m").equals(table.column("agl_single_m"))
    data = hover_data()
    data["processing"]["single_method"] = "peak"
    fresh, _ = Simulation(scenario_from_dict(data)).run(tmp_path / "fresh")
    assert peak.equals(fresh)
    # both read the 20 m hover's slant range to within half a metre, a few centimetres apart (not a factor of two)
    lead, pk = (np.asarray(t.column("agl_single_m").to_numpy(zero_copy_only=False), float) for t in (table, peak))
    truth = np.asarray(table.column("agl_true_m").to_numpy(zero_copy_only=False), float)
    assert np.all(np.abs(lead - truth) < 0.5) and np.all(np.abs(pk - truth) < 0.5)
    assert np.all(np.abs(pk - lead) > 0) and np.all(np.abs(pk - lead) < 0.2)


def test_if_zarr_reads_with_xarray(saved):
    xr = pytest.importorskip("xarray")
    run, table = saved
    ds = xr.open_zarr(run / "if.zarr", consolidated=False)
    da = ds["if"]
    assert da.dims == ("frame", "element", "ramp", "sample")
    assert da.shape[:2] == (table.num_rows, 10)  # the single antenna and the 3 x 3 array
    assert da.encoding["chunks"] == (1, *da.shape[1:])  # one chunk a frame
    np.testing.assert_array_equal(ds["frame"].values, table.column("frame").to_numpy())
    np.testing.assert_array_equal(ds["sim_time_s"].values, table.column("sim_time_s").to_numpy())
    assert np.all(np.isfinite(da.values)) and float(np.abs(da.values).max()) > 0


def test_paths_parquet(saved):
    run, table = saved
    paths = pq.read_table(run / PATHS_NAME)
    for name in ("frame", "element", "delay_s", "delay_rate", "amplitude", "phase_rad", "kind", "object"):
        assert name in paths.column_names
    per_frame = np.bincount(paths.column("frame").to_numpy(), minlength=table.num_rows)
    np.testing.assert_array_equal(per_frame, table.column("n_paths").to_numpy())
    assert set(paths.column("kind").to_pylist()) <= {"los", "nlos"}
    # the LOS of a level hover: two-way delay 2 h / c, h the antenna's true height within a few centimetres (the
    # installation delay is the synthesis's, not the path's)
    k = table.num_rows - 1
    last = paths.filter(paths.column("frame").to_numpy() == k)
    los = last.filter(last.column("kind").to_numpy(zero_copy_only=False) == "los")
    assert los.num_rows > 0
    one_way_m = np.min(los.column("delay_s").to_numpy()) * 299_792_458.0 / 2
    assert one_way_m == pytest.approx(table.column("agl_true_m")[k].as_py(), abs=0.05)
    raw = RawRun(run)
    ps = raw.paths(0)
    amp = np.asarray(ps.amplitude)
    f0 = paths.filter(paths.column("frame").to_numpy() == 0)
    np.testing.assert_allclose(np.abs(amp), f0.column("amplitude").to_numpy(), rtol=1e-12, atol=0)


def test_reprocess_refuses_other_fields_and_runs_without_if(saved, tmp_path, capsys):
    run, _ = saved
    assert main(["reprocess", str(run), "--out", str(tmp_path / "a"), "--set", "simulation.seed=3"]) == 2
    assert "processing.* fields only" in capsys.readouterr().err
    with pytest.raises(UserError, match="--save-if"):
        reprocess(tmp_path, tmp_path / "b")
    assert main(["reprocess", str(run), "--out", str(tmp_path / "c"), "--scenario-dir", str(tmp_path / "no")]) == 2
    assert "--scenario-dir" in capsys.readouterr().err
    import shutil

    import zarr

    killed = tmp_path / "killed"  # a store without the frame state (neither the closed run's arrays nor `state`)
    shutil.copytree(run, killed)
    zarr.open_group(str(killed / "if.zarr"), mode="r+").attrs.pop("n_elements")
    with pytest.raises(UserError, match="killed"):
        reprocess(killed, tmp_path / "d")


def test_cli_run_save_if_and_reprocess(saved, tmp_path, capsys):
    run, _ = saved
    out = tmp_path / "cli"
    assert main(["run", str(run / "scenario.resolved.toml"), "--out", str(out), "--duration", "0.2", "--save-if",
                 "--quiet"]) == 0
    assert (out / "if.zarr").is_dir() and (out / PATHS_NAME).is_file()
    assert main(["reprocess", str(out), "--out", str(tmp_path / "re"), "--scenario-dir", str(run)]) == 0
    assert read_telemetry(tmp_path / "re").equals(read_telemetry(out))
    # --overwrite clears the store (a directory) with the other files
    assert main(["run", str(run / "scenario.resolved.toml"), "--out", str(out), "--duration", "0.1", "--quiet",
                 "--overwrite"]) == 0
    assert not (out / "if.zarr").exists()
    # the scenario's own switch does what the flag does
    assert main(["run", str(run / "scenario.resolved.toml"), "--out", str(out), "--duration", "0.1", "--quiet",
                 "--overwrite", "--set", "output.save_if=true"]) == 0
    assert RawRun(out).n_frames == read_telemetry(out).num_rows
    capsys.readouterr()


def test_export_mcap(saved, tmp_path):
    from mcap.reader import make_reader

    run, table = saved
    out = tmp_path / "run.mcap"
    assert main(["export", str(run), "--format", "mcap", "--out", str(out)]) == 0
    n = table.num_rows
    with open(out, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        channels = {c.topic: c for c in summary.channels.values()}
        assert set(channels) == {"/pose", "/scene", "/altimeter", "/events"}
        names = {t: summary.schemas[c.schema_id].name for t, c in channels.items()}
        assert names == {"/pose": "foxglove.PoseInFrame", "/scene": "foxglove.SceneUpdate",
                         "/altimeter": "flightsim.Altimeter", "/events": "flightsim.Events"}
        for c in channels.values():
            schema = summary.schemas[c.schema_id]
            assert schema.encoding == "jsonschema" and c.message_encoding == "json"
            assert json.loads(schema.data)["type"] == "object"
        msgs: dict = {t: [] for t in channels}
        for _, channel, message in reader.iter_messages():
            msgs[channel.topic].append((message.log_time, message.publish_time, json.loads(message.data)))
    t_ns = np.round(table.column("sim_time_s").to_numpy() * 1e9).astype(np.int64)
    for topic, got in msgs.items():
        assert len(got) == n, topic  # one message a frame a channel
        assert [g[0] for g in got] == list(t_ns) == [g[1] for g in got]
    alt = [m[2] for m in msgs["/altimeter"]]
    assert set(alt[0]) == set(table.column_names)
    agl = table.column("agl_array_m").to_pylist()
    assert [a["agl_array_m"] for a in alt] == agl
    # the pose: the antenna's position and the true attitude as a quaternion of body_to_scene
    k = n - 1
    pose = msgs["/pose"][k][2]["pose"]
    q = pose["orientation"]
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    row = {c: table.column(c)[k].as_py() for c in ("roll_rad", "pitch_rad", "yaw_rad", "up_m")}
    np.testing.assert_allclose(r, body_to_scene(row["roll_rad"], row["pitch_rad"], row["yaw_rad"]), atol=1e-12)
    assert pose["position"]["z"] == row["up_m"]
    assert math.isclose(msgs["/pose"][k][2]["timestamp"]["sec"] + msgs["/pose"][k][2]["timestamp"]["nsec"] * 1e-9,
                        table.column("sim_time_s")[k].as_py(), rel_tol=0, abs_tol=1e-9)
    assert msgs["/scene"][k][2]["entities"][0]["cubes"][0]["pose"] == pose
    assert all(m[2]["events"] == [] or m[2]["events"][0]["level"] in ("INFO", "WARN", "ERROR") for m in msgs["/events"])


def test_export_csv_and_mat(saved, tmp_path, capsys):
    import pyarrow.csv as pacsv
    import scipy.io

    run, table = saved
    assert main(["export", str(run), "--format", "csv", "--out", str(tmp_path / "t.csv")]) == 0
    csv = pacsv.read_csv(tmp_path / "t.csv")
    assert csv.column_names == table.column_names and csv.num_rows == table.num_rows
    np.testing.assert_array_equal(csv.column("agl_true_m").to_numpy(), table.column("agl_true_m").to_numpy())
    assert main(["export", str(run), "--format", "csv", "--out", str(tmp_path / "t.csv")]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert main(["export", str(run), "--format", "mat", "--out", str(tmp_path / "t.mat")]) == 0
    mat = scipy.io.loadmat(tmp_path / "t.mat", squeeze_me=True, struct_as_record=False)
    np.testing.assert_array_equal(mat["telemetry"].agl_true_m, table.column("agl_true_m").to_numpy())
    assert mat["units"].agl_true_m == "m"
    raw = RawRun(run)
    np.testing.assert_array_equal(mat["if_samples"], raw.if_array[:])
    assert mat["if_samples"].shape[0] == table.num_rows


def _same(a, b) -> None:
    """Two telemetry tables bit for bit: schema, metadata, every column's bytes (NaN and nulls included)."""
    assert a.schema.equals(b.schema, check_metadata=True)
    for name in a.column_names:
        assert a.column(name).combine_chunks().equals(b.column(name).combine_chunks()), name


def test_save_if_with_radar_modes_reprocesses_bit_for_bit(tmp_path):
    """The Mars descent switching from mars_20hz to its low mode at 2.5 km, the low mode sampling I/Q at half
    the samples a ramp: each frame's IF is saved in its own mode's samples and type (padded to the largest), and
    reprocess gives the run's telemetry bit for bit."""
    from flightsim.shipped import scenario

    run = tmp_path / "run"
    sets = ["output.rerun=false", "aircraft.initial.position_enu_m=[-20000.0,0.0,2510.0]",
            "radar.modes.0.samples_per_ramp=512", 'radar.modes.0.sampling="iq"', "processing.n_rays=1024"]
    assert main(["run", str(scenario("mars_descent.toml")), "--out", str(run), "--duration", "5", "--save-if",
                 "--quiet", *(a for s in sets for a in ("--set", s))]) == 0
    table = read_telemetry(run)
    modes = table.column("radar_mode").to_pylist()
    assert modes[0] == 0 and modes[-1] == 1  # both modes flown
    raw = RawRun(run)
    assert raw.if_array.shape[3] == 1024 and raw.if_array.dtype == np.complex128
    np.testing.assert_array_equal(raw.column("n_samples"), np.where(np.array(modes) == 1, 512, 1024))
    for k, m in enumerate(modes):
        x = raw.if_samples(k)
        assert x.shape[-1] == (512 if m else 1024) and x.dtype == (np.complex128 if m else np.float64)
        assert np.all(raw.if_array[k][..., x.shape[-1]:] == 0)  # the padding
    reprocess(run, tmp_path / "re", scenario_dir=scenario("mars_descent.toml").parent)
    _same(table, read_telemetry(tmp_path / "re"))


def test_a_killed_save_if_run_reprocesses_its_finished_frames(saved, tmp_path):
    """``flightsim run --save-if`` SIGKILLed mid-flight: its IF, per-frame state and paths stream hold every frame
    it finished, and reprocess gives those frames' telemetry bit for bit."""
    import os
    import signal
    import subprocess
    import sys
    import time

    import zarr

    from flightsim.record.raw_if import PATHS_STREAM

    run, _ = saved
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "flightsim.cli", "run", str(run / "scenario.resolved.toml"), "--out",
                             str(out), "--duration", "30", "--save-if", "--quiet"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    try:
        deadline, frames = time.monotonic() + 300, 0
        while frames < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
            try:
                frames = zarr.open_group(str(out / "if.zarr"), mode="r")["if"].shape[0]
            except Exception:  # not there yet, or its metadata mid-write
                frames = 0
        assert proc.poll() is None, proc.stderr.read()[-2000:]
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert (out / PATHS_STREAM).is_file() and not (out / PATHS_NAME).exists() and not (out / "summary.json").exists()
    raw = RawRun(out)
    assert not raw.closed and raw.n_frames >= 3
    again = reprocess(out, tmp_path / "re", scenario_dir=run)
    flown = read_telemetry(out)  # the telemetry stream the kill left
    assert again.num_rows == raw.n_frames and flown.num_rows >= raw.n_frames
    _same(flown.slice(0, again.num_rows), again)
