"""Off the mesh: no height is invented under the aircraft, and a run whose vertical and beam find no terrain for
a second ends with end_reason "left_terrain", never a touchdown."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from flightsim.errors import UserError
from flightsim.flying import terrain_height_fn
from flightsim.run_state import END_REASONS, LEFT_TERRAIN_S
from flightsim.runner import Simulation
from flightsim.scenario import scenario_from_dict

from .test_runner import hover_data


def _descent_off_the_mesh(**simulation):
    data = hover_data(duration_s=4.0, **simulation)
    data["aircraft"]["initial"]["position_enu_m"] = [500.0, 0.0, 3.0]  # the flat layer is 200 m wide
    data["aircraft"]["plan"] = [{"type": "vertical_descent", "rate_m_s": 1.0}]
    return data


def test_the_terrain_probe_gives_nan_where_there_is_no_surface():
    sim = Simulation(scenario_from_dict(_descent_off_the_mesh()))
    h = terrain_height_fn(sim.scene)
    assert h(0.0, 0.0) == 0.0
    assert math.isnan(h(500.0, 0.0))


def test_a_descent_off_the_mesh_ends_left_terrain_without_a_touchdown(tmp_path):
    assert "left_terrain" in END_REASONS
    sim = Simulation(scenario_from_dict(_descent_off_the_mesh()))
    table, summary = sim.run(tmp_path / "run")
    assert summary["end_reason"] == "left_terrain"
    assert summary["touchdown"] is None and summary["landing"] is None
    t = table.column("sim_time_s").to_numpy()
    assert np.all(np.isnan(table.column("agl_true_m").to_numpy(zero_copy_only=False)))
    assert summary["left_terrain"]["since_s"] == 0.0
    # the run stops at the first frame a second after the terrain was lost (10 frames per second)
    assert t[-1] == pytest.approx(LEFT_TERRAIN_S, abs=1e-6)
    assert summary["left_terrain"]["time_s"] == pytest.approx(LEFT_TERRAIN_S, abs=1e-6)
    # the flight saw no ground: it fell freely-ish below z = 0 instead of landing on an invented plane
    assert summary["left_terrain"]["position_enu_m"][2] < 3.0


def test_validate_warns_when_the_planned_track_leaves_the_scene(capsys, tmp_path):
    from flightsim.cli import main

    # mars_cruise with its crater field finite, 8 km wide: 120 s at 58 m/s from x = -3600 m stays on it, 300 s
    # does not; streamed in tiles (as shipped) it has no edge
    text = Path("scenarios/mars_cruise.toml").read_text()
    assert "tile_m = 1000.0\n" in text
    finite = tmp_path / "mars_cruise_finite.toml"
    finite.write_text(text.replace("tile_m = 1000.0\n", "size_m = [8000.0, 1500.0]\n"))
    assert main(["validate", str(finite)]) == 0
    assert "warning" not in capsys.readouterr().err
    assert main(["validate", str(finite), "--set", "simulation.duration_s=300"]) == 0
    err = capsys.readouterr().err
    assert "leaves the terrain at t = 132 s, (4056, 0) m" in err and "left_terrain" in err
    assert main(["validate", "scenarios/mars_cruise.toml", "--set", "simulation.duration_s=300"]) == 0
    assert "warning" not in capsys.readouterr().err


def test_the_planned_track_of_a_translation_and_a_hover():
    from flightsim.planned_track import planned_track

    data = hover_data(duration_s=30.0)
    data["aircraft"]["plan"] = [{"type": "translate", "target_enu_m": [100.0, 0.0, 20.0], "speed_m_s": 10.0},
                                {"type": "hover", "duration_s": 5.0, "position_enu_m": [100.0, 50.0, 20.0]}]
    track = planned_track(scenario_from_dict(data).config)
    assert track[5].tolist() == pytest.approx([5.0, 50.0, 0.0], abs=1e-9)
    assert track[10].tolist() == pytest.approx([10.0, 100.0, 0.0], abs=1e-9)
    assert track[12].tolist() == pytest.approx([12.0, 100.0, 50.0], abs=1e-9)
    assert track[30].tolist() == pytest.approx([30.0, 100.0, 50.0], abs=1e-9)


def test_validate_sees_a_dem_layers_edge_from_the_rasters_bounds(utm_dem):
    """A translation east over the 600 m x 500 m UTM tile (pixel centres from about -295 to 295 m east): without
    building the scene the track leaves the raster where the built scene's surface ends, for a layer read in one
    window and for a streamed one (which a built scene cannot tell), and a window narrower than the raster ends
    it at the window's edge."""
    from flightsim.planned_track import track_leaves_terrain
    from flightsim.scene_builder import build_scene

    from ..terrain.test_dem import EARTH_ORIGIN
    from ..terrain.test_dem import _scenario as dem_scenario

    def _scenario(*args, **kw):  # flown for 80 s
        return dem_scenario(*args, **kw).with_overrides(["simulation.duration_s=80.0"])

    plan = [{"type": "translate", "target_enu_m": [600.0, 20.0, 80.0], "speed_m_s": 10.0}]
    windowed = _scenario(utm_dem, "earth", EARTH_ORIGIN, plan=plan)
    t, e, n = track_leaves_terrain(windowed.config, None, windowed.base_dir)
    assert 28.0 <= t <= 31.0 and 290.0 <= e <= 310.0 and n == pytest.approx(t * 20.0 / 600.0 * 10.0, abs=1.0)
    scene = build_scene(windowed.config, np.random.default_rng(0), windowed.base_dir)[0]
    assert track_leaves_terrain(windowed.config, scene) == (t, e, n)
    streamed = _scenario(utm_dem, "earth", EARTH_ORIGIN, plan=plan, tile_px=16)
    assert track_leaves_terrain(streamed.config, None, streamed.base_dir) == (t, e, n)
    narrow = _scenario(utm_dem, "earth", EARTH_ORIGIN, plan=plan, window_m=200.0)
    t, e, _ = track_leaves_terrain(narrow.config, None, narrow.base_dir)
    assert 100.0 < e <= 110.0
    # the track over the raster alone: no warning
    short = _scenario(utm_dem, "earth", EARTH_ORIGIN, plan=[{"type": "translate", "target_enu_m": [200.0, 0.0, 80.0],
                                                             "speed_m_s": 10.0}])
    assert track_leaves_terrain(short.config, None, short.base_dir) is None
    # a raster on another planet: one line naming the layer
    mars = _scenario(utm_dem, "mars", (18.4, 77.5), plan=plan)
    with pytest.raises(UserError, match=r"^terrain.layers.0 \(tile\): .*utm.tif: the raster's CRS .* is on Earth"):
        track_leaves_terrain(mars.config, None, mars.base_dir)


@pytest.fixture
def utm_dem(tmp_path):
    from pyproj import Transformer

    from ..terrain.test_dem import EARTH_ORIGIN, PIXEL_M, _heights, _write

    e0, n0 = Transformer.from_crs("EPSG:4326", "EPSG:32633", always_xy=True).transform(EARTH_ORIGIN[1],
                                                                                        EARTH_ORIGIN[0])
    path = tmp_path / "utm.tif"
    _write(path, _heights(50, 60), "EPSG:32633", round(e0) - 300.0, round(n0) + 250.0, PIXEL_M)
    return path
