"""The ray backends behind one interface: Embree and FCL give the same hits, and a scene has one caster, of
its own backend, which its truth queries use."""

import sys
import threading

import numpy as np
import pytest

from terrain import generators as g
from terrain.collision import CollisionWorld
from terrain.errors import TerrainError
from terrain.ray_embree import EmbreeCaster
from terrain.ray_fcl import FCLCaster
from terrain.rays import BACKENDS, CASTERS, RayCaster
from terrain.scene import Scene


def _scene(backend: str = "embree") -> Scene:
    """Rough ground with city blocks on it; the same triangles for every backend."""
    rng = np.random.default_rng(7)
    s = Scene(seed=3, ray_backend=backend)
    s.add("ground", g.fractal_heightfield(rng, 400.0, 8.0, hurst=0.8, rms_height_m=1.0).to_mesh(), "medium_dry_ground")
    s.add("city", g.city_blocks(rng, 300.0, height_median_m=15.0), "concrete")
    return s


def _rays(n: int, seed: int):
    rng = np.random.default_rng(seed)
    o = np.column_stack([rng.uniform(-200, 200, n), rng.uniform(-200, 200, n), rng.uniform(2, 120, n)])
    d = rng.normal(size=(n, 3))
    d[: n // 2, 2] = -np.abs(d[: n // 2, 2])  # half of them downwards: roofs, walls and ground
    return o, d / np.linalg.norm(d, axis=1)[:, None]


@pytest.fixture(scope="module")
def scenes():
    return {b: _scene(b) for b in BACKENDS}


def test_the_registry_names_each_backend_class():
    assert CASTERS == {"embree": EmbreeCaster, "fcl": FCLCaster}
    assert all(CASTERS[b].backend == b for b in BACKENDS)
    assert BACKENDS[0] == "embree"  # the default


def test_backends_have_the_same_public_interface_and_tables(scenes):
    e, f = scenes["embree"].caster, scenes["fcl"].caster
    public = {n for n in dir(e) if not n.startswith("_")}
    assert public == {n for n in dir(f) if not n.startswith("_")}
    assert {"cast", "occluded", "distance_down", "backend", "mesh", "bounds", "epsilon_m"} <= public
    for name in ("triangle_normal", "triangle_v0", "triangle_e1", "triangle_e2", "triangle_material",
                 "triangle_object", "bounds"):
        assert np.array_equal(getattr(e, name), getattr(f, name)), name


def test_backends_give_the_same_hits(scenes):
    o, d = _rays(6000, 42)
    he = scenes["embree"].caster.cast(o, d)
    hf = scenes["fcl"].caster.cast(o, d)
    hit = np.isfinite(he.distance)
    assert np.array_equal(hit, np.isfinite(hf.distance))
    assert 0.3 < hit.mean() < 0.9
    # both are exact in float64 on the hit triangle: a wrong factor, or a float32 distance (1e-7), is far above
    assert np.max(np.abs(hf.distance[hit] / he.distance[hit] - 1)) < 1e-12
    assert np.max(np.abs(hf.point[hit] - he.point[hit])) < 1e-9
    same = he.triangle == hf.triangle  # a ray through a shared edge may name either triangle
    assert same.mean() > 0.999
    assert np.array_equal(he.normal[same], hf.normal[same], equal_nan=True)
    assert np.array_equal(he.material[same], hf.material[same]) and np.array_equal(he.object[same], hf.object[same])
    assert set(np.unique(he.object[hit])) == {0, 1}


def test_a_scene_with_fcl_answers_its_truth_through_its_fcl_caster(scenes, monkeypatch):
    s = _scene("fcl")
    caster = s.caster
    assert type(caster) is FCLCaster and s.caster is caster
    calls = []
    cast = caster.cast

    def spy(origins, directions, *args, **kwargs):
        calls.append(len(origins))
        return cast(origins, directions, *args, **kwargs)

    monkeypatch.setattr(caster, "cast", spy)
    rng = np.random.default_rng(1)
    p = np.column_stack([rng.uniform(-150, 150, 100), rng.uniform(-150, 150, 100), rng.uniform(20, 80, 100)])
    agl = s.agl_true_m(p)
    assert calls == [100]
    beams = [(np.array([x, 10.0, 50.0]), np.array([0.2, 0.0, -1.0]), 0.3) for x in (-100.0, 0.0, 60.0)]
    nearest = [s.nearest_in_beam_m(*b, n_rays=1024) for b in beams]
    assert len(calls) > 1 + len(beams) and calls[1] == 1024 + 65  # the cone's rays, then its candidates
    below = s.height_below_point(3.0, 4.0, 100.0)
    assert len(calls) > 1 + 2 * len(beams)  # FCL's distance_down is a one-ray cast

    e = scenes["embree"]
    assert type(e.caster) is EmbreeCaster
    agl_e = e.agl_true_m(p)
    assert np.all(np.isfinite(agl))
    assert np.max(np.abs(agl / agl_e - 1)) < 1e-12
    assert nearest == pytest.approx([e.nearest_in_beam_m(*b, n_rays=1024) for b in beams], rel=1e-12, abs=0)
    assert below == pytest.approx(e.height_below_point(3.0, 4.0, 100.0), rel=1e-12, abs=0)


def test_ray_caster_hands_back_the_scenes_own_caster():
    s = _scene("fcl")
    assert RayCaster(s) is s.caster and RayCaster(s, backend="fcl") is s.caster
    other = RayCaster(s, backend="embree")  # another backend: a caster of its own
    assert type(other) is EmbreeCaster and other is not RayCaster(s, backend="embree")
    assert CollisionWorld(s)._rays is s.caster
    default = _scene()
    assert type(RayCaster(default)) is EmbreeCaster and RayCaster(default, "embree") is default.caster
    assert type(RayCaster(g.flat_ground(10.0))) is EmbreeCaster  # a plain mesh: the default backend


def test_the_ray_backend_is_chosen_before_the_first_query():
    s = _scene()
    assert s.ray_backend == "embree"
    s.ray_backend = "fcl"
    assert type(s.caster) is FCLCaster
    s.ray_backend = "fcl"  # the same name: nothing changes
    with pytest.raises(TerrainError, match=r"^scene\.ray_backend: the scene's fcl caster is built already"):
        s.ray_backend = "embree"
    s.add("rock", g.boxes(np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]]), np.array([5.0]), np.array([1.0])),
          "concrete")  # a new mesh drops the caster: the backend may change again
    s.ray_backend = "embree"
    assert type(s.caster) is EmbreeCaster


@pytest.mark.parametrize("bad", ["optix", "Embree", "", 3, None])
def test_a_bad_backend_name_is_a_one_line_error_naming_the_field(bad):
    with pytest.raises(TerrainError) as err:
        Scene(ray_backend=bad)
    msg = str(err.value)
    assert msg == f"scene.ray_backend: must be one of ('embree', 'fcl'), got {bad!r}"
    s = Scene()
    with pytest.raises(TerrainError, match=r"^scene\.ray_backend: must be one of"):
        s.ray_backend = bad
    if bad is not None:  # None asks RayCaster for the default backend
        with pytest.raises(TerrainError, match=r"^backend: must be one of"):
            RayCaster(g.flat_ground(10.0), backend=bad)


def test_a_shared_caster_casts_the_same_from_two_threads():
    """A scene's one caster may serve a pipelined ray stage beside the truth queries and the FDM's probes:
    from two threads at once (its scratch arrays growing meanwhile) it casts what a caster of its own does."""
    s = _scene()
    caster = s.caster  # fresh: nothing cast yet
    reference = RayCaster(_scene("fcl"), "embree")  # another Embree caster on the same triangles
    o, d = _rays(4000, 9)
    sizes = [50, 400, 1500, 4000, 7, 2500]
    expected = [reference.cast(o[:k], d[:k]).distance for k in sizes]
    probes = o[:40]
    down = [reference.distance_down(*q) for q in probes]
    errors = []

    def work(order):
        try:
            for _ in range(3):
                for i in order:
                    assert np.array_equal(caster.cast(o[: sizes[i]], d[: sizes[i]]).distance, expected[i])
                    assert [caster.distance_down(*q) for q in probes] == down
        except Exception as exc:  # an assertion in a thread: reported by the test itself
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(order,)) for order in (range(6), range(5, -1, -1))]
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # switch threads as often as the interpreter can: the races show, if any
    try:
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    assert not errors, errors
