"""Ray casting: float64 refinement of Embree, and Embree against the FCL backend."""

import numpy as np
import pytest
import trimesh

from terrain import generators as g
from terrain.errors import TerrainError
from terrain.rays import RayCaster
from terrain.scene import Scene


@pytest.fixture(scope="module")
def city():
    rng = np.random.default_rng(11)
    s = Scene(seed=1)
    s.add("ground", g.fractal_heightfield(rng, 600.0, 10.0, hurst=0.8, rms_height_m=1.0).to_mesh(), "medium_dry_ground")
    s.add("city", g.city_blocks(rng, 500.0, height_median_m=20.0), "concrete")
    return s


@pytest.mark.parametrize("backend", ["embree", "fcl"])
@pytest.mark.parametrize("h", [0.3, 10.0, 1234.5678, 1e4])
def test_flat_ground_distance_exact(backend, h):
    mesh = g.flat_ground(1e5, height_m=-7.25)
    rc = RayCaster(mesh, backend=backend)
    rng = np.random.default_rng(0)
    n = 500
    o = np.column_stack([rng.uniform(-1e3, 1e3, n), rng.uniform(-1e3, 1e3, n), np.full(n, h - 7.25)])
    tilt = rng.uniform(0, 0.5, n)
    az = rng.uniform(0, 2 * np.pi, n)
    d = np.column_stack([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), -np.cos(tilt)])
    hits = rc.cast(o, d)
    expected = h / np.cos(tilt)
    assert np.max(np.abs(hits.distance / expected - 1)) < 1e-9
    assert np.allclose(hits.point[:, 2], -7.25, atol=1e-9 * h)
    assert np.allclose(hits.normal, [0, 0, 1])
    assert np.all(hits.material == 0) and np.all(hits.triangle >= 0)


def test_embree_and_fcl_agree_on_city(city):
    rng = np.random.default_rng(42)
    n = 10_000
    o = np.column_stack([rng.uniform(-300, 300, n), rng.uniform(-300, 300, n), rng.uniform(2, 150, n)])
    d = rng.normal(size=(n, 3))
    d[: n // 2, 2] = -np.abs(d[: n // 2, 2])  # half of them downwards: many hits on roofs, walls, ground
    d /= np.linalg.norm(d, axis=1)[:, None]
    he = RayCaster(city, "embree").cast(o, d)
    hf = RayCaster(city, "fcl").cast(o, d)
    hit_e, hit_f = np.isfinite(he.distance), np.isfinite(hf.distance)
    assert np.array_equal(hit_e, hit_f)
    assert hit_e.sum() > 5000
    rel = np.abs(he.distance[hit_e] - hf.distance[hit_e]) / he.distance[hit_e]
    assert rel.max() < 1e-6
    # object ids agree where distances agree (ties at shared edges give the same object here)
    assert np.mean(he.object[hit_e] == hf.object[hit_e]) > 0.999
    assert set(np.unique(he.object[hit_e])) == {0, 1}


def test_occluded_agrees_and_is_open(city):
    rng = np.random.default_rng(3)
    n = 3000
    o = np.column_stack([rng.uniform(-250, 250, n), rng.uniform(-250, 250, n), rng.uniform(5, 80, n)])
    t = np.column_stack([rng.uniform(-250, 250, n), rng.uniform(-250, 250, n), rng.uniform(5, 80, n)])
    oe = RayCaster(city, "embree").occluded(o, t)
    of = RayCaster(city, "fcl").occluded(o, t)
    assert 0.05 < oe.mean() < 0.95
    assert np.mean(oe == of) > 0.999
    # a segment from a surface point to a point above is not blocked by the surface it starts on
    rc = RayCaster(g.flat_ground(100.0))
    start = np.array([[1.0, 2.0, 0.0], [3.0, 4.0, 0.0]])
    up = np.array([0.0, 0.0, 5.0])
    assert not rc.occluded(start, start + up).any()
    assert rc.occluded(start + up, start - up).all()


def test_cast_skips_the_start_surface_with_tmin():
    box = trimesh.creation.box((2.0, 2.0, 2.0))
    rc = RayCaster(box)
    o = np.array([[0.0, 0.0, 1.0]])  # on the top face, looking down through the box
    hits = rc.cast(o, [[0.0, 0.0, -1.0]], tmin=1e-6)
    assert hits.distance[0] == pytest.approx(2.0, rel=1e-12, abs=0)


def test_bad_input():
    rc = RayCaster(g.flat_ground(10.0))
    with pytest.raises(TerrainError, match="directions"):
        rc.cast(np.zeros((2, 3)), np.zeros((2, 3)))
    with pytest.raises(TerrainError, match="origins"):
        rc.cast(np.full((1, 3), np.nan), np.ones((1, 3)))
    with pytest.raises(TerrainError, match="backend"):
        RayCaster(g.flat_ground(10.0), backend="optix")


def test_moller_trumbore_rows_form_hits_a_triangle_at_the_plane_distance():
    from terrain.rays import moller_trumbore

    o = np.array([[0.2, 0.2, 5.0], [2.0, 2.0, 5.0]])
    d = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, -1.0]])
    v0 = np.zeros((2, 3))
    e1 = np.tile([1.0, 0.0, 0.0], (2, 1))
    e2 = np.tile([0.0, 1.0, 0.0], (2, 1))
    t, u, v = moller_trumbore(o, d, v0, e1, e2)
    assert t[0] == 5.0 and (u[0], v[0]) == (0.2, 0.2)
    assert u[1] + v[1] > 1.0  # outside the triangle: the caller rejects it by its barycentrics


@pytest.mark.parametrize("backend", ["embree", "fcl"])
def test_distance_down_is_the_one_ray_cast(city, backend):
    """The FDM's per-step terrain probe gives the same distance as a cast of that ray: roofs, walls'
    feet, ground and points off the scene (inf), and a point exactly on the ground (0)."""
    rc = RayCaster(city, backend)
    rng = np.random.default_rng(5)
    n = 400
    o = np.column_stack([rng.uniform(-400, 400, n), rng.uniform(-400, 400, n), rng.uniform(1, 120, n)])
    expected = rc.cast(o, np.broadcast_to([0.0, 0.0, -1.0], o.shape)).distance
    got = np.array([rc.distance_down(*p) for p in o])
    assert np.array_equal(np.isfinite(got), np.isfinite(expected))
    assert np.isinf(got).sum() > 100 and np.isfinite(got).sum() > 150  # the field is 600 m across
    fin = np.isfinite(got)
    assert np.max(np.abs(got[fin] - expected[fin])) <= 1e-9 * np.max(expected[fin])
    flat = RayCaster(g.flat_ground(100.0, height_m=2.0), backend)
    assert flat.distance_down(3.0, -4.0, 2.0) == pytest.approx(0.0, abs=1e-9)
    assert flat.distance_down(3.0, -4.0, 12.5) == pytest.approx(10.5, rel=1e-12, abs=0)
    with pytest.raises(TerrainError, match="origin"):
        rc.distance_down(0.0, float("nan"), 10.0)
