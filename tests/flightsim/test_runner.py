"""The runner: a hovering multirotor over flat ground, a few frames. Telemetry columns and units, the
recording's entity paths and frame count, bit-for-bit reproducibility, a failing run keeping its frames,
and the estimators against the closed-form geometry."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from flightsim.errors import UserError
from flightsim.pipeline import FramePipeline, contract_columns, contract_outputs
from flightsim.record.rerun_log import ENTITY_PATHS, read_rrd
from flightsim.record.telemetry import read_telemetry, units
from flightsim.runner import Simulation
from flightsim.scenario import scenario_from_dict

HOVER_M = 20.0
ANTENNA_OFFSET_M = 0.1  # mount below the CG (body z down)


def hover_data(**simulation):
    return {
        "simulation": {"name": "hover_test", "duration_s": 0.5, "seed": 5, **simulation},
        "aircraft": {"model": "earth_quad", "initial": {"position_enu_m": [0.0, 0.0, HOVER_M]},
                     "plan": [{"type": "hover", "duration_s": 30.0}]},
        "terrain": {"layers": [{"type": "flat", "size_m": 200.0, "material": "ground"}],
                    "materials": {"ground": {"base": "medium_dry_ground",
                                             "backscatter": {"model": "muhleman", "k": 0.0188, "c": 0.111}}}},
        "radar": {"preset": "landing_paper", "frame_rate_hz": 10.0, "installation_delay_m": 1.5,
                  "array": {"type": "ura", "nx": 3, "ny": 3}, "mount": {"position_m": [0.0, 0.0, ANTENNA_OFFSET_M]}},
        "processing": {"n_rays": 2048, "max_bounces": 1, "obstacles": False},
        "expect": {"bounds": [{"metric": "rmse", "estimate": "agl_array_m", "truth": "agl_true_m", "max": 0.5}],
                   "baseline": "constant_initial_altitude"},
    }


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    table, summary = Simulation(scenario_from_dict(hover_data())).run(out)
    return out, table, summary


def test_telemetry_contract(run_dir):
    out, table, summary = run_dir
    names = [c.name for c in contract_columns()]
    assert table.column_names[: len(names)] == names
    assert table.num_rows == summary["frames"] == 6  # t = 0, 0.1, ..., 0.5 s
    u = units(read_telemetry(out))
    assert u["agl_true_m"] == "m" and u["vz_true_mps"] == "m/s" and u["snr_db"] == "dB"
    t = table.column("sim_time_s").to_numpy()
    np.testing.assert_allclose(np.diff(t), 0.1, atol=1e-9)
    assert table.column("frame").to_pylist() == list(range(6))


def test_truth_and_estimators_over_flat_ground(run_dir):
    _, table, _ = run_dir
    col = {n: table.column(n).to_numpy(zero_copy_only=False) for n in table.column_names}
    # the antenna sits 0.1 m below the CG; over flat ground nadir and nearest-in-beam agree
    np.testing.assert_allclose(col["agl_true_m"], col["up_m"], atol=1e-6)
    np.testing.assert_allclose(col["nearest_in_beam_m"], col["agl_true_m"], atol=0.02)
    assert abs(col["agl_true_m"][0] - (HOVER_M - ANTENNA_OFFSET_M)) < 0.3
    # both altimeters within a fraction of the 0.75 m range resolution (c / 2B) of the truth
    assert np.all(col["agl_array_valid"]) and np.all(col["agl_single_valid"])
    assert np.max(np.abs(col["agl_array_m"] - col["agl_true_m"])) < 0.4
    assert np.max(np.abs(col["agl_single_m"] - col["nearest_in_beam_m"])) < 0.4
    # vertical speed from the up/down-ramp Doppler split: a few cm/s (one 0.75 m/s Doppler bin would fail)
    assert np.max(np.abs(col["vz_array_mps"] - col["vz_true_mps"])) < 0.1
    assert np.max(np.abs(col["vz_single_mps"] - col["vz_true_mps"])) < 0.1
    # clearance: the feet are 0.15 m below the CG
    assert np.all((col["clearance_m"] > HOVER_M - 0.5) & (col["clearance_m"] < HOVER_M))
    assert np.all(col["n_paths"] > 0)
    # SNR of the landing paper's radar at 20 m: tens of dB
    assert np.all((col["snr_db"] > 30) & (col["snr_db"] < 100))


def test_summary_contract(run_dir):
    out, _, _ = run_dir
    on_disk = json.loads((out / "summary.json").read_text())
    for key in ("schema_version", "frames", "sim_time_s", "wall_time_s", "seed", "planet", "end_reason",
                "touchdown", "crash", "gravity_mps2", "initial_atmosphere", "rmse", "expect", "provenance"):
        assert key in on_disk, key
    assert on_disk["end_reason"] == "duration" and on_disk["touchdown"] is None and on_disk["crash"] is None
    assert abs(on_disk["gravity_mps2"] - 9.8) < 0.05
    atm = on_disk["initial_atmosphere"]
    assert abs(atm["density_kg_m3"] - 1.225) < 0.01 and abs(atm["pressure_pa"] - 101_325) < 400
    prov = on_disk["provenance"]
    assert prov["ray_backend"] == "embree" and len(prov["scenario_hash"]) == 64
    # the array meets its bound, but a hover holds its altitude, so the constant-altitude baseline meets it
    # too: such a scenario proves nothing and the verdict says so
    assert all(b["pass"] for b in on_disk["expect"]["bounds"])
    assert on_disk["expect"]["baseline"]["fails"] is False and on_disk["expect"]["pass"] is False
    assert (out / "scenario.resolved.toml").exists()


def test_recording_reads_back(run_dir):
    out, table, _ = run_dir
    rrd = read_rrd(out / "recording.rrd")
    assert rrd.frames == table.num_rows
    assert {"frame", "sim_time"} <= set(rrd.timelines)
    must = {ENTITY_PATHS[k] for k in ("terrain", "aircraft", "rx_array", "trail", "rays_los", "hits",
                                      "beat_spectrum", "doa_spectrum", "range_time", "beam_footprint")}
    assert must <= set(rrd.entity_paths)
    for path in [o.plot for o in contract_outputs() if o.plot]:
        assert rrd.rows[path] == table.num_rows


def test_same_seed_same_telemetry_bit_for_bit():
    a = [f.estimates for f in Simulation(scenario_from_dict(hover_data(duration_s=0.2))).frames()]
    b = [f.estimates for f in Simulation(scenario_from_dict(hover_data(duration_s=0.2))).frames()]
    assert a == b or all(_same(x, y) for x, y in zip(a, b, strict=True))
    c = [f.estimates for f in Simulation(scenario_from_dict(hover_data(duration_s=0.2, seed=6))).frames()]
    assert any(not _same(x, y) for x, y in zip(a, c, strict=True))


def _same(x: dict, y: dict) -> bool:
    return x.keys() == y.keys() and all(
        (isinstance(v, float) and math.isnan(v) and math.isnan(y[k])) or v == y[k] for k, v in x.items())


def test_failing_run_keeps_its_frames(tmp_path, monkeypatch):
    sim = Simulation(scenario_from_dict(hover_data()))
    real = FramePipeline.frame

    def flaky(self, k, *a):
        if k == 3:
            raise RuntimeError("boom")
        return real(self, k, *a)

    monkeypatch.setattr(FramePipeline, "frame", flaky)
    with pytest.raises(RuntimeError, match="boom"):
        sim.run(tmp_path)
    table = read_telemetry(tmp_path)
    assert table.num_rows == 3
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["end_reason"] == "error" and summary["frames"] == 3 and "boom" in summary["error"]


def test_out_dir_must_be_empty(run_dir):
    out, _, _ = run_dir
    with pytest.raises(UserError, match="not empty"):
        Simulation(scenario_from_dict(hover_data(duration_s=0.1))).run(out)


def test_killed_run_keeps_its_frames(tmp_path):
    """SIGKILL in the middle of ``flightsim run``: the Arrow stream holds every finished frame."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    from flightsim.scenario import dumps_toml

    data = hover_data(duration_s=60.0)
    scen = tmp_path / "hover.toml"
    scen.write_text(dumps_toml(data))
    out = tmp_path / "run"
    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, PYTHONPATH=str(root) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "flightsim", "run", str(scen), "--out", str(out), "--quiet"],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            stream = out / "telemetry.arrows"
            if stream.exists() and stream.stat().st_size > 20_000:
                break
            time.sleep(0.2)
        # the pipelined loop's ray-stage worker (a forked child, on two cores or more)
        children = Path(f"/proc/{proc.pid}/task/{proc.pid}/children")
        workers = [int(c) for c in children.read_text().split()] if children.exists() else []
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    table = read_telemetry(out)
    assert table.num_rows >= 2
    assert table.column("frame").to_pylist() == list(range(table.num_rows))
    # the worker sees its pipe close and ends too, instead of waiting for a state forever
    deadline = time.monotonic() + 10
    alive = workers
    while alive and time.monotonic() < deadline:
        time.sleep(0.1)
        alive = [w for w in alive if _proc_state(w) != "Z"]
    for w in alive:
        os.kill(w, signal.SIGKILL)
    assert not alive, f"ray-stage worker {alive} outlived its killed run"


def _proc_state(pid: int) -> str:
    """A process's state letter from /proc ("Z" once it is gone)."""
    from pathlib import Path

    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return "Z"


def test_serve_web_serves_the_viewer_and_the_recording_until_ctrl_c(tmp_path):
    """``flightsim run --serve-web``: the run completes, a gRPC server takes the recording and the web
    viewer answers over HTTP; Ctrl-C (SIGINT) ends the command with every file written."""
    import os
    import signal
    import socket
    import subprocess
    import sys
    import time
    import urllib.parse
    import urllib.request
    from pathlib import Path

    from flightsim.scenario import dumps_toml

    scen = tmp_path / "hover.toml"
    scen.write_text(dumps_toml(hover_data(duration_s=1.0)))
    out = tmp_path / "run"
    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, PYTHONPATH=str(root) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    err_path = tmp_path / "stderr.txt"

    def free_port():
        with socket.socket() as sock:
            sock.bind(("127.0.0.1", 0))
            return sock.getsockname()[1]

    web_port, grpc_port = free_port(), free_port()
    with open(err_path, "w") as err:
        proc = subprocess.Popen([sys.executable, "-m", "flightsim", "run", str(scen), "--out", str(out), "--quiet",
                                 "--serve-web", "--web-port", str(web_port), "--grpc-port", str(grpc_port)],
                                env=env, stdout=err, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and "served at" not in err_path.read_text():
            assert proc.poll() is None, err_path.read_text()
            time.sleep(0.2)
        text = err_path.read_text()
        assert "served at" in text, text
        page = text.split("served at", 1)[1].split()[0]
        assert page.startswith(f"http://127.0.0.1:{web_port}/?url=rerun%2Bhttp")
        url = urllib.parse.unquote(page.split("?url=", 1)[1])  # the recording's address the page opens
        assert url.startswith("rerun+http://") and f":{grpc_port}/" in url
        with socket.create_connection(("127.0.0.1", grpc_port), timeout=5):
            pass
        with urllib.request.urlopen(page, timeout=10) as resp:
            assert resp.status == 200
            assert b"<html" in resp.read(4096).lower()
        while time.monotonic() < deadline and not (out / "summary.json").exists():  # served while it flies
            assert proc.poll() is None, err_path.read_text()
            time.sleep(0.2)
        assert (out / "summary.json").exists() and (out / "recording.rrd").exists()
        os.kill(proc.pid, signal.SIGINT)
        assert proc.wait(timeout=30) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["end_reason"] == "duration"
    assert summary["frames"] == read_telemetry(out).num_rows >= 1


def _telemetry_of(sim: Simulation) -> tuple[list[dict], str, dict | None]:
    rows = [f.estimates for f in sim.frames()]
    return rows, sim.state.end_reason, sim.state.crash


@pytest.mark.parametrize("kind", ["process", "thread"])
@pytest.mark.parametrize("case", ["urban", "crash", "touchdown"])
def test_pipelined_frame_loop_gives_the_serial_telemetry_bit_for_bit(case, kind):
    """The pipelined loop (the next frame's ray stage in a worker, a forked process or a thread, beside this
    frame's processing) against the serial one: the same frames, the same numbers, the same end (an urban
    descent among buildings, a glider's crash between frames, a multirotor's touchdown)."""
    from pathlib import Path

    from flightsim import raystage
    from flightsim.scenario import load_scenario
    from tests.flightsim.test_crash import glider_into_the_plain

    if kind == "process" and not raystage.process_available():
        pytest.skip("no fork here: the pipelined loop uses a thread")

    def build(pipeline):
        if case == "urban":
            path = Path(__file__).resolve().parents[2] / "scenarios" / "earth_landing_urban.toml"
            return Simulation(load_scenario(path, overrides=["simulation.duration_s=4.0",
                                                             "processing.n_rays=1024"]), pipeline=pipeline)
        if case == "crash":
            return Simulation(scenario_from_dict(glider_into_the_plain()), pipeline=pipeline)
        data = hover_data(duration_s=10.0)  # from 2 m at 1 m/s onto the ground
        data["aircraft"] = {"model": "earth_quad", "initial": {"position_enu_m": [0.0, 0.0, 2.0]},
                            "plan": [{"type": "vertical_descent", "rate_m_s": 1.0}]}
        return Simulation(scenario_from_dict(data), pipeline=pipeline)

    assert build(True)._pipelined() and not build(False)._pipelined()
    before = raystage.set_worker_kind(kind)
    try:
        piped_sim = build(True)
        piped = _telemetry_of(piped_sim)
    finally:
        raystage.set_worker_kind(before)
    assert piped_sim.ray_stage_worker == kind
    serial = _telemetry_of(build(False))
    assert len(serial[0]) == len(piped[0]) > 3
    assert all(_same(x, y) for x, y in zip(serial[0], piped[0], strict=True))
    assert serial[1:] == piped[1:]
    assert serial[1] == {"urban": "duration", "crash": "crash", "touchdown": "touchdown"}[case]


def test_ray_backend_fcl_is_the_one_caster_of_the_rays_and_the_truth():
    """terrain.ray_backend = "fcl": the ray stage and the scene's truth queries cast through one FCL caster, and
    its truth agrees with Embree's over flat ground."""
    from terrain.ray_fcl import FCLCaster

    data = hover_data(duration_s=0.1)
    data["terrain"]["ray_backend"] = "fcl"
    sim = Simulation(scenario_from_dict(data))
    assert isinstance(sim.scene.caster, FCLCaster) and sim.caster is sim.scene.caster
    fcl = next(iter(sim.frames())).estimates
    embree = next(iter(Simulation(scenario_from_dict(hover_data(duration_s=0.1))).frames())).estimates
    assert fcl["agl_true_m"] == pytest.approx(embree["agl_true_m"], abs=1e-9)
    assert fcl["nearest_in_beam_m"] == pytest.approx(embree["nearest_in_beam_m"], abs=1e-6)
