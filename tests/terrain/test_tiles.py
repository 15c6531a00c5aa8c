"""Tiled terrain: tiles are deterministic from the seed and their index, seams match exactly, the tiles equal the
untiled generator over the same area, a stream keeps only the tiles around the aircraft, and the scene's truths
do not depend on the direction the tiles were made in."""

from __future__ import annotations

import numpy as np
import pytest

from terrain.generators import HeightField, add_craters
from terrain.scene import Scene
from terrain.tiles import CraterSpec, LatticeTerrain, TileStream, Tiling

CRATERS = CraterSpec(d_min_m=40.0, d_max_m=300.0, density_per_km2=60.0, depth_ratio=0.1, rim_ratio=0.03)
TERRAIN = LatticeTerrain(seed=11, pixel_m=8.0, height_m=3.0, rms_height_m=5.0, hurst=0.8, largest_m=1024.0,
                         craters=CRATERS)
TILING = Tiling(TERRAIN, tile_px=40)  # 320 m tiles


def test_the_tiles_equal_the_untiled_field_over_the_same_area():
    n = TILING.tile_px
    whole = TERRAIN.heightfield(-n, 2 * n, -n, n)  # 3 x 2 tiles, untiled
    for a in (-1, 0, 1):
        for b in (-1, 0):
            t = TILING.tile(a, b)
            i0, j0 = (a + 1) * n, (b + 1) * n
            np.testing.assert_allclose(t.z, whole.z[j0:j0 + n + 1, i0:i0 + n + 1], rtol=0, atol=1e-9)
            assert t.origin == (a * 320.0, b * 320.0)
    # the relief and the craters are there: tens of metres across the area
    assert np.ptp(whole.z) > 20.0


def test_seams_match_exactly_and_a_tile_is_the_same_made_again():
    left, right = TILING.tile(0, 0), TILING.tile(1, 0)
    assert np.array_equal(left.z[:, -1], right.z[:, 0])
    below, above = TILING.tile(0, 0), TILING.tile(0, 1)
    assert np.array_equal(below.z[-1, :], above.z[0, :])
    assert np.array_equal(TILING.tile(3, -2).z, Tiling(LatticeTerrain(**TERRAIN.__dict__), 40).tile(3, -2).z)
    other = Tiling(LatticeTerrain(**{**TERRAIN.__dict__, "seed": 12}), 40).tile(3, -2)
    assert np.max(np.abs(other.z - TILING.tile(3, -2).z)) > 1.0


def test_the_relief_has_the_asked_rms_height():
    flat = LatticeTerrain(seed=3, pixel_m=8.0, rms_height_m=5.0, largest_m=512.0)
    z = flat.heightfield(0, 1000, 0, 1000).z
    assert np.std(z) == pytest.approx(5.0, rel=0.25, abs=0)


def test_the_craters_have_the_profile_of_add_craters():
    one = LatticeTerrain(seed=5, pixel_m=4.0, craters=CraterSpec(100.0, 101.0, 30.0, 2.0, 0.2, 0.04))
    hf = one.heightfield(-300, 300, -300, 300)
    craters = one.craters_near(-1200.0, 1200.0, -1200.0, 1200.0)
    assert len(craters) > 20
    # the same craters stamped with terrain.generators.add_craters at their centres give the same field
    flat = HeightField(np.zeros_like(hf.z), hf.origin, hf.pixel_m)

    class Fixed:
        def __init__(self, xy):
            self.xy = xy
            self.k = 0

        def random(self, n):
            u = self.xy[self.k] if self.k < 2 else None
            self.k += 1
            return u

    span = (flat.z.shape[1] - 1) * flat.pixel_m
    u = [(craters[:, 0] - flat.origin[0]) / span, (craters[:, 1] - flat.origin[1]) / span]
    ref = add_craters(flat, Fixed(u), craters[:, 2], 0.2, 0.04)
    np.testing.assert_allclose(hf.z, ref.z, rtol=0, atol=1e-9)


def _agl_along(stream: TileStream, xs: np.ndarray) -> np.ndarray:
    scene = Scene(seed=1)
    scene.stream("ground", stream, "mars_regolith", [[xs[0], 0.0]])
    out = []
    for x in xs:
        scene.follow([[x, 0.0], [x + np.sign(xs[-1] - xs[0]) * 400.0, 0.0]])
        out.append(scene.agl_true_m(np.array([[x, 17.0, 500.0]]))[0])
    return np.array(out), scene


def test_flying_east_and_west_sees_the_same_terrain_with_bounded_tiles():
    xs = np.arange(-1500.0, 1500.0, 37.0)
    east, scene = _agl_along(TileStream(TILING, radius_m=200.0), xs)
    west, _ = _agl_along(TileStream(TILING, radius_m=200.0), xs[::-1])
    assert np.all(np.isfinite(east))
    np.testing.assert_allclose(east, west[::-1], rtol=0, atol=1e-9)
    stream = scene.streams["ground"]
    assert len(stream.tiles) <= 9 and stream.made >= 10  # tiles were made ahead and dropped behind
    # and the streamed scene's surface is the untiled field's (bilinear between nodes is the same triangles)
    hf = TERRAIN.heightfield(150, 200, -20, 20)
    ref = Scene(seed=1).add("g", hf.to_mesh(), "mars_regolith")
    pts = np.column_stack([np.linspace(1290.0, 1590.0, 50), np.linspace(-150.0, 150.0, 50)])
    np.testing.assert_allclose(scene.terrain_height(pts), ref.terrain_height(pts), rtol=0, atol=1e-9)
