"""The bench's landing sweep file and the peer's table of ray counts (without Sionna RT: its side faked)."""

from pathlib import Path

from flightsim.bench import landing
from flightsim.bench import peer as bench_peer
from flightsim.shipped import scenario
from flightsim.sweep import load_sweep
from flightsim.sweep.plan import expand_runs


def test_landing_sweep_is_the_shipped_landing_with_its_own_seeds(tmp_path):
    base = Path(scenario("earth_landing_urban.toml")).resolve()
    f = tmp_path / "landing.toml"
    f.write_text(landing.sweep_text(base, 2, 2.0))
    sweep = load_sweep(f, allow_outside_paths=True)
    assert sweep.task == "scenario" and sweep.base == str(base)
    runs = expand_runs(sweep)
    assert len(runs) == 2 and runs[0].seed != runs[1].seed
    assert runs[0].overrides == {"output.rerun": False, "simulation.duration_s": 2.0}
    f.write_text(landing.sweep_text(base, 2, None))
    assert expand_runs(load_sweep(f, allow_outside_paths=True))[0].overrides == {"output.rerun": False}


def test_peer_reports_every_ray_count_of_its_table(monkeypatch):
    monkeypatch.setattr(bench_peer, "sionna_version", lambda: "fake")
    monkeypatch.setattr(bench_peer, "PEER_RAYS", (256, 512))

    def fake_sionna(n_rays, repeats, warmup=1):
        pos = bench_peer.element_positions_m()
        delay = 2 * bench_peer.HEIGHT_M / 299_792_458.0
        return {"median_s": 1e-3 * n_rays / 256, "paths": n_rays // 4, "ground_delay_s": [delay] * len(pos),
                "element_positions_m": pos.tolist(), "versions": {"sionna-rt": "fake"}}

    monkeypatch.setattr(bench_peer, "run_sionna", fake_sionna)
    r = bench_peer.peer_stage(quick=True)
    for k in ("256", "512"):
        assert r[f"sionna_ratio_{k}"] == r[f"peer_sionna_{k}_s"] / r[f"peer_ours_{k}_s"] > 0
    assert r["peer_sionna_512_paths"] == 128 and r["sionna_ratio"] > 0 and bench_peer._k(65536) == "64k"
