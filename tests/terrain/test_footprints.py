"""Footprints layers: GeoJSON building polygons with heights, placed through their CRS and extruded onto a DEM."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from flightsim.errors import UserError
from flightsim.fdm import EARTH, SceneFrame
from flightsim.scenario import scenario_from_dict
from flightsim.scene_builder import build_scene

from .test_dem import EARTH_ORIGIN, _heights, _write

FRAME = SceneFrame(EARTH, math.radians(EARTH_ORIGIN[0]), math.radians(EARTH_ORIGIN[1]))


def _lonlat(xy):
    """Scene (x, y) on the ground -> WGS84 (lon, lat) in degrees, through the scene frame."""
    xy = np.asarray(xy, float)
    lat, lon, _ = FRAME.enu_to_geodetic(np.column_stack([xy, np.zeros(len(xy))]))
    return np.column_stack([np.degrees(lon), np.degrees(lat)])


BOX = [(-40.0, -30.0), (-10.0, -30.0), (-10.0, -5.0), (-40.0, -5.0)]
ELL = [(10.0, 10.0), (50.0, 10.0), (50.0, 20.0), (20.0, 20.0), (20.0, 45.0), (10.0, 45.0)]  # concave
YARD = [(-60.0, 10.0), (-20.0, 10.0), (-20.0, 50.0), (-60.0, 50.0)]  # with two courtyards
COURTS = [[(-50.0, 20.0), (-40.0, 20.0), (-40.0, 40.0), (-50.0, 40.0)], [(-35.0, 30.0), (-25.0, 25.0), (-25.0, 45.0)]]


@pytest.fixture(scope="module")
def city(tmp_path_factory):
    from pyproj import Transformer

    d = tmp_path_factory.mktemp("city")
    e0, n0 = Transformer.from_crs("EPSG:4326", "EPSG:32633", always_xy=True).transform(EARTH_ORIGIN[1],
                                                                                        EARTH_ORIGIN[0])
    _write(d / "dem.tif", _heights(40, 40), "EPSG:32633", round(e0) - 200.0, round(n0) + 200.0, 10.0)
    feats = [{"type": "Feature", "properties": {"height": 12.0},
              "geometry": {"type": "Polygon", "coordinates": [_lonlat(BOX + BOX[:1]).tolist()]}},
             {"type": "Feature", "properties": {},
              "geometry": {"type": "MultiPolygon", "coordinates": [[_lonlat(ELL).tolist()]]}},
             {"type": "Feature", "properties": {"name": "a path"},
              "geometry": {"type": "LineString", "coordinates": [[15.2, 45.0], [15.21, 45.0]]}},
             {"type": "Feature", "properties": {"height": 20.0},
              "geometry": {"type": "Polygon", "coordinates": [_lonlat(r).tolist() for r in [YARD, *COURTS]]}}]
    (d / "buildings.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    return d


def _scenario(d, planet="earth", ground=None, **layer):
    return scenario_from_dict({
        "simulation": {"name": "city", "planet": planet, "origin_lat_deg": EARTH_ORIGIN[0],
                       "origin_lon_deg": EARTH_ORIGIN[1]},
        "aircraft": {"model": "earth_quad" if planet == "earth" else "mars_airplane",
                     "initial": {"position_enu_m": [0.0, 0.0, 80.0]}, "plan": [{"type": "hover", "duration_s": 1.0}]},
        "terrain": {"layers": [
            ground or {"type": "dem", "name": "ground", "path": "dem.tif", "vertical_datum": "ellipsoid",
                       "window_m": 300.0},
            {"type": "footprints", "name": "buildings", "path": "buildings.geojson", "default_height_m": 30.0,
             **layer}]},
        "radar": {"preset": "landing_paper"},
    }, base_dir=d)


def test_buildings_stand_on_the_dem_at_their_place_with_their_heights(city):
    scene, buildings = build_scene(_scenario(city).config, np.random.default_rng(0), city)
    assert buildings == ("buildings",)
    obj = next(o for o in scene.objects if o.name == "buildings")
    assert obj.mesh.is_watertight
    ground = next(o for o in scene.objects if o.name == "ground")
    dem = scene.__class__(seed=0)
    dem.add("g", ground.mesh, "medium_dry_ground")
    for ring, h in ((BOX, 12.0), (ELL, 30.0)):
        lowest = float(np.min(dem.terrain_height(np.asarray(ring))))
        # the roof: the lowest ground under the corners plus the height, at the footprint's corners (1 cm)
        inner = np.asarray(ring[0]) + np.sign(np.asarray(ring[2]) - np.asarray(ring[0])) * 1.0
        assert scene.terrain_height(inner[None])[0] == pytest.approx(lowest + h, abs=0.01)
        v = obj.mesh.vertices
        for corner in ring:
            assert np.min(np.hypot(*(v[:, :2] - corner).T)) < 0.01
    # the L's notch is open ground, not roof
    notch = np.array([[40.0, 35.0]])
    assert scene.terrain_height(notch)[0] == pytest.approx(dem.terrain_height(notch)[0], abs=1e-9)


def test_courtyards_are_cut_out_of_their_building(city):
    scene, _ = build_scene(_scenario(city).config, np.random.default_rng(0), city)
    obj = next(o for o in scene.objects if o.name == "buildings")
    assert obj.mesh.is_watertight and obj.mesh.is_winding_consistent
    dem = scene.__class__(seed=0)
    dem.add("g", next(o for o in scene.objects if o.name == "ground").mesh, "medium_dry_ground")
    lowest = float(np.min(dem.terrain_height(np.asarray(YARD))))
    # open ground in each courtyard, roof around them
    courts = np.array([[-45.0, 30.0], [-28.0, 35.0]])
    np.testing.assert_allclose(scene.terrain_height(courts), dem.terrain_height(courts), rtol=0, atol=1e-9)
    roof = np.array([[-55.0, 30.0], [-37.5, 30.0], [-30.0, 15.0], [-22.0, 48.0]])
    np.testing.assert_allclose(scene.terrain_height(roof), lowest + 20.0, rtol=0, atol=0.01)
    # seen from inside a courtyard, a wall faces it: a ray from its middle towards the roof's edge meets a wall
    mid = np.array([[-45.0, 30.0, lowest + 10.0]])
    hit = scene.caster.cast(mid, np.array([[-1.0, 0.0, 0.0]]))
    assert hit.distance[0] == pytest.approx(5.0, abs=0.01)
    # the prism's volume is the footprint's area less the courtyards' times its height over the sunk base
    import trimesh

    c = obj.mesh.triangles_center
    yard = trimesh.Trimesh(obj.mesh.vertices, obj.mesh.faces[(c[:, 0] < -15.0) & (c[:, 1] > 5.0)])
    assert yard.is_watertight
    assert yard.volume == pytest.approx((40 * 40 - 10 * 20 - 0.5 * 10 * 20) * 20.1, rel=1e-6, abs=0)


def test_an_inner_ring_outside_its_outer_ring_names_the_feature(city, tmp_path):
    bad = json.loads((city / "buildings.geojson").read_text())
    bad["features"][3]["geometry"]["coordinates"][1] = _lonlat([(-70.0, 20.0), (-40.0, 20.0), (-40.0, 40.0)]).tolist()
    (tmp_path / "buildings.geojson").write_text(json.dumps(bad))
    (tmp_path / "dem.tif").write_bytes((city / "dem.tif").read_bytes())
    with pytest.raises(UserError, match=r"features.3.geometry: an inner ring leaves its outer ring"):
        build_scene(_scenario(tmp_path).config, np.random.default_rng(0), tmp_path)


def test_footprints_on_mars_need_their_crs(city):
    with pytest.raises(UserError, match=r"terrain.layers.1 \(buildings\): crs: required on mars"):
        build_scene(_scenario(city, planet="mars", ground={"type": "flat"}).config, np.random.default_rng(0), city)


def test_a_bad_height_names_the_feature(city, tmp_path):
    bad = json.loads((city / "buildings.geojson").read_text())
    bad["features"][0]["properties"]["height"] = "tall"
    (tmp_path / "buildings.geojson").write_text(json.dumps(bad))
    (tmp_path / "dem.tif").write_bytes((city / "dem.tif").read_bytes())
    with pytest.raises(UserError) as err:
        build_scene(_scenario(tmp_path).config, np.random.default_rng(0), tmp_path)
    assert "features.0.properties.height" in str(err.value) and "\n" not in str(err.value)
