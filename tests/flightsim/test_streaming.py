"""A run over streamed tiles: the tiles follow the aircraft during the run, its truths are the untiled
generator's, rocks and city blocks stream with the ground, a frame's paths over the same ground are the same
whichever way its tiles were loaded, and the paper's 30-minute Mars cruise runs in bounded memory (slow)."""

from __future__ import annotations

import itertools
import json
import resource
import subprocess
import sys

import numpy as np
import pytest

from flightsim.record.telemetry import read_telemetry
from flightsim.runner import Simulation
from flightsim.scenario import scenario_from_dict
from flightsim.scene_builder import footprint_points, tile_stream
from radar.frames import NED_TO_ENU
from radar.propagation import Pose, propagate
from terrain.scene import Scene

from .test_runner import hover_data


def _translate_over_tiles():
    data = hover_data(duration_s=3.0)
    data["terrain"]["layers"] = [{"type": "fractal", "tile_m": 40.0, "pixel_m": 2.0, "rms_height_m": 0.5,
                                  "material": "ground"}]
    data["aircraft"]["plan"] = [{"type": "translate", "target_enu_m": [200.0, 0.0, 20.0], "speed_m_s": 8.0}]
    return scenario_from_dict(data)


def test_the_tiles_follow_the_aircraft_and_the_truths_are_the_untiled_fields():
    sc = _translate_over_tiles()
    sim = Simulation(sc)
    assert sim.scene.streams and not sim._pipelined()
    made0 = sim.scene.streams["fractal_0"].made
    frames = list(sim.frames())
    stream = sim.scene.streams["fractal_0"]
    assert stream.made > made0 and len(stream.tiles) <= 25  # made ahead, dropped behind
    east = np.array([f.estimates["east_m"] for f in frames])
    assert east[-1] - east[0] > 10.0
    # the same generator untiled over the flown area gives the same heights under the antenna
    lattice = tile_stream(sc.config.terrain.layers[0], sc.config, 0).tiling.terrain
    hf = lattice.heightfield(-20, 120, -20, 20)
    ref = Scene(seed=0).add("g", hf.to_mesh(), "medium_dry_ground")
    for f in frames:
        e = f.estimates
        p = np.array([[e["east_m"], e["north_m"], e["up_m"]]])
        assert np.isfinite(e["agl_true_m"])
        assert e["agl_true_m"] == pytest.approx(float(ref.agl_true_m(p)[0]), abs=1e-9)


def _rocky_city(**layers):
    data = hover_data(duration_s=1.0)
    data["terrain"]["layers"] = [
        {"type": "fractal", "tile_m": 40.0, "pixel_m": 2.0, "rms_height_m": 0.5, "material": "ground"},
        {"type": "rocks", "tile_m": 40.0, "density_per_km2": 30000.0, "d_min_m": 0.5, "d_max_m": 2.0},
        {"type": "city_blocks", "tile_m": 100.0, "block_m": 30.0, "street_m": 20.0, "lots_per_side": 1,
         "height_median_m": 8.0, "name": "city", **layers}]
    return scenario_from_dict(data)


def test_rocks_and_city_blocks_stream_with_the_ground():
    sim = Simulation(_rocky_city())
    assert set(sim.scene.streams) == {"fractal_0", "rocks_1", "city"}
    assert sim.building_names == ("city",)
    mats = {o.name: o.material for o in sim.scene.objects}
    assert mats["rocks_1"] == "very_dry_ground" and mats["city"] == "concrete"
    rocks = sim.scene.streams["rocks_1"]
    assert sum(len(rocks.tiling.rocks(*k)) for k in rocks.tiles) > 0
    # a rock stands on the streamed ground: its lowest point below the ground there, its top above
    (a, b), mesh = next((k, m) for k, m in rocks.loaded())
    r = rocks.tiling.rocks(a, b)[0]
    ground = sim.scene.streams["fractal_0"].tiling.terrain.heightfield(-50, 50, -50, 50).sample(r[None, :2])[0]
    v = mesh.vertices[:42]  # the first rock's icosphere
    assert v[:, 2].min() < ground < v[:, 2].max()
    assert r[2] == pytest.approx(ground, abs=1e-9)


def _paths_at(sim, track):
    """The paths of one frame at the track's last point after the scene followed the track."""
    for p, q in itertools.pairwise(track):
        sim.scene.follow(footprint_points([*p, 0.0], [*(q - p), 0.0]))
    s = sim.setup
    mode = s.modes[0]
    x, y = track[-1] + [0.37, 0.61]  # off the grid's nodes and edges: a ray there could land on either triangle
    pose = Pose(np.array([x, y, 12.0]), NED_TO_ENU @ s.r_mount, np.array([3.0, 0.0, -0.5]), np.zeros(3), 0.4)
    return propagate(sim.caster, mode.materials, mode.front, pose, sim.cfg.simulation.seed, s.settings)


def test_a_frames_paths_over_the_same_ground_are_the_same_whichever_way_the_tiles_were_loaded():
    east = np.column_stack([np.arange(0.0, 131.0, 10.0), np.zeros(14)])
    west = np.column_stack([np.arange(400.0, 129.0, -10.0), np.zeros(28)])
    a, b = Simulation(_rocky_city()), Simulation(_rocky_city())
    pa = _paths_at(a, east)
    pb = _paths_at(b, west)
    # the tiles loaded differ (ahead of the aircraft each way: x from 80 to 200 m flying east, to 160 m flying
    # west), so the scenes' triangle indices do
    assert set(a.scene.streams["fractal_0"].tiles) != set(b.scene.streams["fractal_0"].tiles)
    assert a.scene.n_triangles != b.scene.n_triangles
    # the paths from the ground both hold (grazing rays reach past it, to the tiles only one has)
    sa, sb = (_common(p) for p in (pa, pb))
    assert sa.sum() > 1000 and np.any(pa.object_id[sa] == a.scene.object_id("rocks_1"))
    np.testing.assert_allclose(pa.delay_s[sa], pb.delay_s[sb], rtol=1e-12, atol=0)
    # complex amplitudes: the speckle's phases too
    np.testing.assert_allclose(pa.amplitude[sa], pb.amplitude[sb], rtol=1e-9, atol=0)
    # with the triangle indices as the scatterers' keys the speckle would not be the same
    b.scene.caster.triangle_key = None
    pc = _paths_at(b, west[-1:])
    sc = _common(pc)
    assert sc.sum() != sa.sum() or not np.allclose(pc.amplitude[sc], pa.amplitude[sa], rtol=0.1)


def _common(paths):
    x, y = paths.point[:, 0], paths.point[:, 1]
    return (x >= 80.0) & (x < 160.0) & (y >= -40.0) & (y < 40.0)


@pytest.mark.slow
def test_the_30_minute_mars_cruise_runs_in_bounded_memory(tmp_path):
    """``flightsim run scenarios/mars_cruise.toml --duration 1800``: peak memory below 2 GB (0.96 GB measured;
    the former 110 km mesh took 8.5 GB), a truth on every frame. About 34 minutes on a shared 2-core machine."""
    out = tmp_path / "cruise"
    subprocess.run([sys.executable, "-m", "flightsim", "run", "scenarios/mars_cruise.toml", "--out", str(out),
                    "--duration", "1800"], check=True, capture_output=True)
    peak_gb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024**2
    assert peak_gb < 2.0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["end_reason"] == "duration" and summary["frames"] >= 1800
    t = read_telemetry(out)
    for col in ("agl_true_m", "nearest_in_beam_m", "vz_true_mps"):
        assert np.all(np.isfinite(t.column(col).to_numpy(zero_copy_only=False))), col
