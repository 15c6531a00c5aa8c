"""DEM layers: GeoTIFFs written here with rasterio (a UTM tile on Earth, equirectangular tiles in the IAU Mars 2015
CRSs) land in the scene's ENU patch with each pixel's height at its position; the wrong planet, and a descent
over a no-data hole, are one-line errors naming the layer; only a window around the flight is read."""

from __future__ import annotations

import math

import numpy as np
import pytest
import rasterio
from affine import Affine
from pyproj import CRS, Transformer

from flightsim.errors import UserError
from flightsim.fdm import EARTH, MARS, SceneFrame
from flightsim.scenario import scenario_from_dict
from flightsim.scene_builder import build_scene

EARTH_ORIGIN = (45.0, 15.2)  # UTM zone 33N (central meridian 15 E)
MARS_ORIGIN = (18.4, 77.5)
PIXEL_M = 10.0
NODATA = -9999.0


def _write(path, z, crs, west, north, pixel):
    transform = Affine(pixel, 0.0, west, 0.0, -pixel, north)
    with rasterio.open(path, "w", driver="GTiff", height=z.shape[0], width=z.shape[1], count=1, dtype="float32",
                       crs=crs, transform=transform, nodata=NODATA) as dst:
        dst.write(z.astype(np.float32), 1)


def _heights(ny, nx):
    """Known elevations: a tilted plane with a ripple, 0.3 m per pixel east and 0.2 m per pixel south."""
    r, c = np.mgrid[0:ny, 0:nx]
    return 250.0 + 0.3 * c - 0.2 * r + 2.0 * np.sin(c / 3.0) * np.cos(r / 4.0)


def _scenario(path, planet, origin, position=(0.0, 0.0, 80.0), plan=None, **layer):
    model = "earth_quad" if planet == "earth" else "mars_airplane"
    return scenario_from_dict({
        "simulation": {"name": "dem_test", "duration_s": 1.0, "planet": planet, "origin_lat_deg": origin[0],
                       "origin_lon_deg": origin[1]},
        "aircraft": {"model": model, "initial": {"position_enu_m": list(position)},
                     "plan": plan or [{"type": "hover", "duration_s": 1.0}]},
        "terrain": {"layers": [{"type": "dem", "name": "tile", "path": path.name, "vertical_datum": "ellipsoid",
                                **layer}]},
        "radar": {"preset": "landing_paper" if planet == "earth" else "mars_table2"},
    }, base_dir=path.parent)


def _scene(sc):
    return build_scene(sc.config, np.random.default_rng(0), sc.base_dir)[0]


@pytest.fixture(scope="module")
def utm_tile(tmp_path_factory):
    """60 x 50 pixels of 10 m in UTM 33N, its centre near the scene origin."""
    path = tmp_path_factory.mktemp("dem") / "utm.tif"
    e0, n0 = Transformer.from_crs("EPSG:4326", "EPSG:32633", always_xy=True).transform(EARTH_ORIGIN[1],
                                                                                        EARTH_ORIGIN[0])
    z = _heights(50, 60)
    west, north = round(e0) - 300.0, round(n0) + 250.0
    _write(path, z, "EPSG:32633", west, north, PIXEL_M)
    return path, z, west, north


def _check_pixel(scene, enu, height_m, pixel_m):
    """The scene's surface at the sample's ENU position is its height (1 cm), and a mesh vertex sits there."""
    got = scene.terrain_height(enu[None, :2])[0]
    assert got == pytest.approx(enu[2], abs=0.01)
    v = scene.mesh.vertices
    k = int(np.argmin(np.hypot(*(v[:, :2] - enu[:2]).T)))
    assert math.hypot(*(v[k, :2] - enu[:2])) < pixel_m / 2
    assert v[k, 2] == pytest.approx(enu[2], abs=0.01)


@pytest.mark.parametrize("row, col", [(25, 30), (7, 44), (41, 9)])
def test_a_utm_pixel_lands_at_its_enu_position_with_its_height(utm_tile, row, col):
    path, z, west, north = utm_tile
    sc = _scenario(path, "earth", EARTH_ORIGIN, window_m=400.0)
    scene = _scene(sc)
    # the pixel's centre, independently: UTM -> WGS84 geodetic -> the scenario's ENU frame
    e, n = west + (col + 0.5) * PIXEL_M, north - (row + 0.5) * PIXEL_M
    lon, lat = Transformer.from_crs("EPSG:32633", "EPSG:4326", always_xy=True).transform(e, n)
    frame = SceneFrame(EARTH, math.radians(EARTH_ORIGIN[0]), math.radians(EARTH_ORIGIN[1]))
    enu = frame.geodetic_to_enu(math.radians(lat), math.radians(lon), float(np.float32(z[row, col])))
    _check_pixel(scene, np.asarray(enu, float), z[row, col], PIXEL_M)
    # the tangent plane drops below the ellipsoid by d^2 / 2R: a few cm over this tile, and the grid
    # convergence turns UTM's north about 0.14 deg from the scene's here
    assert abs(enu[2] - z[row, col]) < 0.05


def test_a_geographic_srtm_like_tile_lands_at_its_enu_position(tmp_path):
    """EPSG:4326 declares latitude first; the raster's x is still the longitude (1 arc-second pixels)."""
    px = 1.0 / 3600.0
    z = _heights(30, 40)
    west, north = EARTH_ORIGIN[1] - 20 * px, EARTH_ORIGIN[0] + 15 * px
    path = tmp_path / "srtm.tif"
    _write(path, z, "EPSG:4326", west, north, px)
    scene = _scene(_scenario(path, "earth", EARTH_ORIGIN, window_m=900.0))
    frame = SceneFrame(EARTH, math.radians(EARTH_ORIGIN[0]), math.radians(EARTH_ORIGIN[1]))
    for row, col in [(15, 20), (4, 33), (26, 6)]:
        lat, lon = north - (row + 0.5) * px, west + (col + 0.5) * px
        enu = frame.geodetic_to_enu(math.radians(lat), math.radians(lon), float(np.float32(z[row, col])))
        _check_pixel(scene, np.asarray(enu, float), z[row, col], 21.8)  # 1" is 30.9 m north, 21.8 m east here


def test_a_geoid_datum_raises_the_heights_by_its_undulation(utm_tile):
    path = utm_tile[0]
    a = _scene(_scenario(path, "earth", EARTH_ORIGIN, window_m=200.0)).terrain_height([[3.0, -7.0]])[0]
    b = _scene(_scenario(path, "earth", EARTH_ORIGIN, window_m=200.0, vertical_datum="geoid",
                         datum_height_m=47.5)).terrain_height([[3.0, -7.0]])[0]
    assert b - a == pytest.approx(47.5, abs=0.01)


def _sphere_ecef(r, lat, lon, h):
    return (r + h) * np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])


def _ocentric_ecef(a, b, lat_c, lon, h):
    """A point h above the ellipsoid (a, b) over the surface point of planetocentric latitude lat_c."""
    r = a * b / math.hypot(b * math.cos(lat_c), a * math.sin(lat_c))
    p = r * np.array([math.cos(lat_c) * math.cos(lon), math.cos(lat_c) * math.sin(lon), math.sin(lat_c)])
    lat_g = math.atan2(a * a * math.sin(lat_c), b * b * math.cos(lat_c))
    return p + h * np.array([math.cos(lat_g) * math.cos(lon), math.cos(lat_g) * math.sin(lon), math.sin(lat_g)])


@pytest.mark.parametrize("code", ["IAU_2015:49910", "IAU_2015:49912"])
def test_a_mars_equirectangular_pixel_lands_at_its_enu_position(tmp_path, code):
    """A CTX-like 20 m tile in the IAU Mars 2015 equirectangular CRS, on the sphere (49910) and on the
    planetocentric ellipsoid (49912)."""
    crs = CRS(code)
    pixel = 20.0
    # both IAU CRSs declare (easting, northing) and (latitude, longitude): no always_xy, which pyproj does not
    # apply to a planetocentric CRS
    fwd = Transformer.from_crs(crs.geodetic_crs, crs)
    frame = SceneFrame(MARS, math.radians(MARS_ORIGIN[0]), math.radians(MARS_ORIGIN[1]))
    # the scenario's origin is geodetic on the planet's ellipsoid: its planetocentric latitude is 0.20 deg less
    o = frame.origin_ecef_m
    lat_c = math.degrees(math.atan2(o[2], math.hypot(o[0], o[1])))
    assert MARS_ORIGIN[0] - lat_c == pytest.approx(0.20, abs=0.01)
    x0, y0 = fwd.transform(lat_c, MARS_ORIGIN[1])
    z = _heights(40, 50) - 2500.0
    west, north = round(x0) - 500.0, round(y0) + 400.0
    path = tmp_path / "mars.tif"
    _write(path, z, code, west, north, pixel)
    scene = _scene(_scenario(path, "mars", MARS_ORIGIN, position=(0.0, 0.0, 1500.0), window_m=700.0))
    inv = Transformer.from_crs(crs, crs.geodetic_crs)
    a, b = crs.ellipsoid.semi_major_metre, crs.ellipsoid.semi_minor_metre
    for row, col in [(20, 25), (5, 41), (33, 8)]:
        lat, lon = inv.transform(west + (col + 0.5) * pixel, north - (row + 0.5) * pixel)
        h = float(np.float32(z[row, col]))
        if a == b:
            ecef = _sphere_ecef(a, math.radians(lat), math.radians(lon), h)
        else:
            ecef = _ocentric_ecef(a, b, math.radians(lat), math.radians(lon), h)
        _check_pixel(scene, frame.ecef_to_enu(ecef), z[row, col], pixel)


def test_a_raster_of_the_wrong_planet_is_a_one_line_error(utm_tile):
    path = utm_tile[0]
    with pytest.raises(UserError) as err:
        _scene(_scenario(path, "mars", MARS_ORIGIN, position=(0.0, 0.0, 1500.0), window_m=200.0))
    msg = str(err.value)
    assert "\n" not in msg
    assert "terrain.layers.0 (tile)" in msg and "utm.tif" in msg and "on Earth" in msg and "on Mars" in msg


def test_only_a_window_around_the_flight_is_read(utm_tile, monkeypatch):
    path, z, *_ = utm_tile
    import terrain.dem as dem

    seen = {}
    real = dem._grid_mesh

    def spy(enu, valid):
        seen["shape"] = valid.shape
        return real(enu, valid)

    monkeypatch.setattr(dem, "_grid_mesh", spy)
    # a hover at the origin: the planned track's extent plus a 60 m margin
    _scene(_scenario(path, "earth", EARTH_ORIGIN, margin_m=60.0))
    ny, nx = seen["shape"]
    assert 12 <= ny <= 17 and 12 <= nx <= 17  # 120 m across at 10 m, plus a pixel around it
    assert ny * nx < z.size / 10


def test_a_descent_over_a_no_data_hole_is_refused_before_the_run(tmp_path, utm_tile):
    _, z, west, north = utm_tile
    holed = z.copy()
    holed[20:31, 25:36] = NODATA  # around the tile's centre pixel (25, 30), near the scene origin
    path = tmp_path / "holed.tif"
    _write(path, holed, "EPSG:32633", west, north, PIXEL_M)
    descent = [{"type": "vertical_descent", "rate_m_s": 1.0}]
    sc = _scenario(path, "earth", EARTH_ORIGIN, position=(0.0, 0.0, 300.0), plan=descent, window_m=400.0)
    with pytest.raises(UserError) as err:
        _scene(sc)
    msg = str(err.value)
    assert "\n" not in msg and "terrain.layers.0 (tile)" in msg and "no-data" in msg
    # the same descent away from the hole builds, and the hole has no surface
    sc = _scenario(path, "earth", EARTH_ORIGIN, position=(-150.0, 100.0, 300.0), plan=descent, window_m=400.0)
    scene = _scene(sc)
    assert np.isnan(scene.terrain_height([[0.0, 0.0]])[0])
    assert np.isfinite(scene.terrain_height([[-150.0, 100.0]])[0])


def test_dem_tiles_have_exact_seams_and_equal_the_untiled_window(utm_tile):
    from terrain.dem import DemSource, DemTiling
    from terrain.scene import Scene
    from terrain.tiles import TileStream

    path = utm_tile[0]
    frame = SceneFrame(EARTH, math.radians(EARTH_ORIGIN[0]), math.radians(EARTH_ORIGIN[1]))
    src = DemSource(path, "earth", frame.ecef_to_enu, frame.enu_to_ecef, "ellipsoid")
    tiling = DemTiling(src, 16)
    left, right = tiling.tile_mesh(1, 1), tiling.tile_mesh(2, 1)
    # the shared column of pixel centres: the same vertices in both tiles, bit for bit
    shared = {tuple(v) for v in left.vertices} & {tuple(v) for v in right.vertices}
    assert len(shared) == 17
    whole = Scene(seed=0).add("g", _scene(_scenario(path, "earth", EARTH_ORIGIN, window_m=400.0)).mesh,
                              "medium_dry_ground")
    xs = np.linspace(-150.0, 150.0, 41)
    pts = np.column_stack([xs, 0.3 * xs - 20.0])
    seen = []
    for order in (xs, xs[::-1]):  # flown east, then west
        scene = Scene(seed=0)
        scene.stream("g", TileStream(tiling, radius_m=80.0), "medium_dry_ground", [[order[0], 0.0]])
        h = []
        for x in order:
            scene.follow([[x, 0.3 * x - 20.0]])
            h.append(scene.terrain_height([[x, 0.3 * x - 20.0]])[0])
        seen.append(np.array(h if order is xs else h[::-1]))
    np.testing.assert_allclose(seen[0], seen[1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(seen[0], whole.terrain_height(pts), rtol=0, atol=1e-9)
    src.close()


def test_a_streamed_dem_layer_builds_from_its_first_tiles(utm_tile):
    scene = _scene(_scenario(utm_tile[0], "earth", EARTH_ORIGIN, tile_px=16))
    assert scene.streams and len(scene.streams["tile"].tiles) <= 9
    assert np.isfinite(scene.terrain_height([[0.0, 0.0]])[0])
