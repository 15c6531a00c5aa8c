"""Rocks and city blocks in tiles: each tile's objects come from the seed and the tile's index alone, an object
belongs to the tile holding its centre (none drawn twice or lost at a seam), the objects over an area are the same
whatever order the tiles were made in, and a streamed scene's truths are the same flying east or west."""

from __future__ import annotations

import numpy as np
import pytest

from terrain.scene import Scene
from terrain.tiled_objects import CityTiling, RockTiling
from terrain.tiles import LatticeTerrain, TileStream, Tiling

GROUND = LatticeTerrain(seed=11, pixel_m=4.0, height_m=2.0, rms_height_m=3.0, largest_m=512.0)
ROCKS = RockTiling(seed=5, tile_m=80.0, density_per_km2=3000.0, d_min_m=0.5, d_max_m=4.0, ground=GROUND)
CITY = CityTiling(seed=6, tile_m=160.0, block_m=60.0, street_m=15.0, lots_per_side=2, occupancy=0.7,
                  center=(3.0, -4.0), ground=GROUND)
AREA = [(a, b) for a in range(-2, 2) for b in range(-1, 2)]


def _rows(tiling, keys, what):
    """The objects of the tiles ``keys`` as rows, sorted: rocks (x, y, z, d, shape), buildings (x, y, sides, base)."""
    parts = []
    for k in keys:
        p = getattr(tiling, what)(*k)
        if isinstance(p, tuple):
            p = np.column_stack(p[:3])
        if p is not None and len(p):
            parts.append(p)
    out = np.concatenate(parts)
    return out[np.lexsort(out.T[::-1])]


def test_the_rocks_over_an_area_are_the_same_whatever_order_their_tiles_were_made_in():
    first = _rows(ROCKS, AREA, "rocks")
    other = RockTiling(**{**ROCKS.__dict__})
    for k in [(7, 7), (-5, 3)]:  # tiles elsewhere made first
        other.rocks(*k)
    again = _rows(other, AREA[::-1], "rocks")
    assert np.array_equal(first, again)
    # each rock in the tile that holds its centre (half-open squares): none twice, none lost at a seam
    for a, b in AREA:
        r = ROCKS.rocks(a, b)
        assert np.all((r[:, 0] >= a * 80.0) & (r[:, 0] < (a + 1) * 80.0)), (a, b)
        assert np.all((r[:, 1] >= b * 80.0) & (r[:, 1] < (b + 1) * 80.0)), (a, b)
    # the density asked for: 3000 per km^2 over 12 tiles of 80 m (Poisson, 230 expected, sd 15)
    assert len(first) == pytest.approx(3000.0 * 12 * 0.08**2, rel=0.25, abs=0)
    assert np.all((first[:, 3] >= 0.5) & (first[:, 3] <= 4.0))
    # resting on the ground: the centre at the ground's height there (bilinear between the lattice's nodes)
    hf = GROUND.heightfield(-40, 40, -20, 40)
    np.testing.assert_allclose(first[:, 2], hf.sample(first[:, :2]), rtol=0, atol=1e-9)
    # another seed, other rocks
    assert not np.array_equal(RockTiling(**{**ROCKS.__dict__, "seed": 99}).rocks(0, 0), ROCKS.rocks(0, 0))


def test_the_buildings_over_an_area_fill_every_lot_once_whatever_order_their_tiles_were_made_in():
    first = _rows(CITY, AREA, "buildings")
    again = _rows(CityTiling(**{**CITY.__dict__}), AREA[::-1], "buildings")
    assert np.array_equal(first, again)
    # the lots of the street grid whose centres lie in the area, each one once: centre, side 24 m (fill 0.8 of 30)
    lot = 7.5 + np.arange(-20, 20)[:, None] * 75.0 + np.array([15.0, 45.0])[None, :]
    xs, ys = np.sort((lot + 3.0).ravel()), np.sort((lot - 4.0).ravel())
    xs, ys = xs[(xs >= -320.0) & (xs < 320.0)], ys[(ys >= -160.0) & (ys < 320.0)]
    centres = first[:, :2]
    assert len(np.unique(centres, axis=0)) == len(centres)  # none twice
    on_grid = np.isin(centres[:, 0], xs) & np.isin(centres[:, 1], ys)
    assert np.all(on_grid)
    assert len(centres) == pytest.approx(0.7 * len(xs) * len(ys), rel=0.15, abs=0)  # occupancy 0.7
    assert np.all(first[:, 2:4] == 24.0)
    # names from the tile and the index in it, the same made again
    assert CITY.names(1, -1) == CityTiling(**{**CITY.__dict__}).names(1, -1)
    assert CITY.names(1, -1)[:2] == ["1_-1/0", "1_-1/1"]


def _scene():
    scene = Scene(seed=1)
    start = [[-500.0, 10.0]]
    scene.stream("ground", TileStream(Tiling(GROUND, 40), radius_m=100.0), "mars_regolith", start)
    scene.stream("rocks", TileStream(ROCKS, radius_m=100.0), "mars_rock", start)
    scene.stream("city", TileStream(CITY, radius_m=100.0), "concrete", start)
    return scene


def _truths_along(xs: np.ndarray):
    scene = _scene()
    agl, nib = [], []
    ahead = np.sign(xs[-1] - xs[0]) * 200.0
    for x in xs:
        scene.follow([[x, 10.0], [x + ahead, 10.0]])
        p = np.array([x, 10.0, 120.0])
        agl.append(scene.agl_true_m(p[None])[0])
        nib.append(scene.nearest_in_beam_m(p, [0.0, 0.0, -1.0], np.radians(20.0), n_rays=512))
    return np.array(agl), np.array(nib), scene


def test_flying_east_and_west_over_streamed_rocks_and_city_blocks_gives_the_same_truths():
    xs = np.arange(-500.0, 500.0, 41.0)
    east_agl, east_nib, scene = _truths_along(xs)
    west_agl, west_nib, _ = _truths_along(xs[::-1])
    np.testing.assert_allclose(east_agl, west_agl[::-1], rtol=0, atol=1e-9)
    # to rounding: a point on a seam is on the triangles of both tiles
    np.testing.assert_allclose(east_nib, west_nib[::-1], rtol=0, atol=1e-9)
    # roofs under some of the points: the buildings are in the truths (the ground is within 12 m of 2 m)
    assert np.any(east_agl < 120.0 - 25.0) and np.any(east_agl > 120.0 - 20.0)
    city = scene.streams["city"]
    assert city.made > len(city.tiles)  # tiles made ahead and dropped behind


def test_a_stream_of_objects_may_hold_none_around_the_aircraft():
    empty = RockTiling(seed=1, tile_m=10.0, density_per_km2=1e-3)
    scene = Scene(seed=1)
    scene.stream("ground", TileStream(Tiling(GROUND, 10), radius_m=20.0), "mars_regolith", [[0.0, 0.0]])
    scene.stream("rocks", TileStream(empty, radius_m=20.0), "mars_rock", [[0.0, 0.0]])
    assert len(scene.objects[1].mesh.faces) == 0
    scene.follow([[100.0, 0.0]])
    assert scene.agl_true_m(np.array([[100.0, 0.0, 50.0]]))[0] == pytest.approx(
        50.0 - GROUND.heightfield(25, 26, 0, 1).z[0, 0], abs=1e-9)


def test_a_streamed_building_is_named_by_its_tile_and_index_whichever_way_it_was_reached():
    from terrain.collision import Airframe, CollisionWorld

    a, b = 1, 0
    centres, _, base, heights = CITY.buildings(a, b)
    k = int(np.argmax(heights))
    inside = np.array([*centres[k], base[k] + heights[k]])  # the airframe through its roof
    names = []
    loaded = []
    for start, ahead in (([[-400.0, 10.0]], 200.0), ([[900.0, 10.0]], -200.0)):  # flying east, then west
        scene = Scene(seed=1)
        scene.stream("ground", TileStream(Tiling(GROUND, 40), radius_m=100.0), "mars_regolith", start)
        scene.stream("city", TileStream(CITY, radius_m=100.0), "concrete", start)
        scene.follow([inside[:2], inside[:2] + [ahead, 0.0]])
        loaded.append(set(scene.streams["city"].tiles))
        world = CollisionWorld(scene)
        contact = world.contact(Airframe(box_m=(1.0, 1.0, 1.0)), inside, np.eye(3))
        assert contact.kind == "crash"
        names.append(contact.objects)
    assert loaded[0] != loaded[1]  # other tiles beside it: other triangle indices
    assert names[0] == names[1] == (f"city/{CITY.names(a, b)[k]}",)
    assert CITY.names(a, b)[k] == f"1_0/{k}"
