"""Scene, materials, generators, loaders and truth queries."""

import numpy as np
import pytest
import trimesh

from terrain import generators as g
from terrain.errors import TerrainError
from terrain.loaders import load_heightfield, load_mesh
from terrain.materials import MATERIALS, Material, material
from terrain.scene import Scene


def test_itu_concrete_values_at_10_ghz():
    # ITU-R P.2040 Table 3, concrete: eps' = 5.24, sigma = 0.0462 f^0.7822
    m = MATERIALS["concrete"]
    assert m.relative_permittivity(10e9) == pytest.approx(5.24)
    assert m.conductivity_s_m(10e9) == pytest.approx(0.0462 * 10**0.7822)
    eps = m.complex_permittivity(10e9)
    # eps'' = 17.98 sigma / f_GHz (P.2040 eq. 31)
    assert -eps.imag == pytest.approx(17.98 * m.conductivity_s_m(10e9) / 10, rel=1e-3, abs=0)
    assert MATERIALS["medium_dry_ground"].relative_permittivity(4.3e9) == pytest.approx(15 * 4.3**-0.1)


def test_material_validation():
    with pytest.raises(TerrainError, match="near_nadir"):
        material("concrete", near_nadir="both")
    with pytest.raises(TerrainError, match="target_class"):
        Material("x", (2, 0, 0, 0), target_class="cloud")
    with pytest.raises(TerrainError, match="unknown name"):
        material("unobtainium")


def test_scene_concatenation_and_ids():
    rng = np.random.default_rng(0)
    s = Scene(seed=7)
    s.add("ground", g.flat_ground(400.0, pixel_m=50.0), "medium_dry_ground")
    s.add("city", g.city_blocks(rng, 300.0), "concrete")
    n_ground = len(s.objects[0].mesh.faces)
    assert s.n_triangles == n_ground + len(s.objects[1].mesh.faces)
    assert np.all(s.triangle_object[:n_ground] == 0) and np.all(s.triangle_object[n_ground:] == 1)
    assert s.materials[s.triangle_material[-1]].name == "concrete"
    with pytest.raises(TerrainError, match="duplicate"):
        s.add("city", g.flat_ground(10.0), "concrete")


def test_generators_are_seeded_and_bounded():
    a = g.fractal_heightfield(np.random.default_rng(3), 256.0, 2.0, hurst=0.7, rms_height_m=1.5)
    b = g.fractal_heightfield(np.random.default_rng(3), 256.0, 2.0, hurst=0.7, rms_height_m=1.5)
    assert np.array_equal(a.z, b.z)
    assert np.sqrt(np.mean(a.z**2)) == pytest.approx(1.5)
    s = g.fractal_heightfield(np.random.default_rng(3), 256.0, 2.0, hurst=0.7, rms_slope=0.1)
    gy, gx = np.gradient(s.z, 2.0)
    assert np.sqrt(np.mean(gx**2 + gy**2)) == pytest.approx(0.1)
    with pytest.raises(TerrainError, match="exceed"):
        g.fractal_heightfield(np.random.default_rng(0), 1e5, 1.0)


def test_fractal_spectrum_slope_follows_hurst():
    # radially averaged PSD ~ k^-(2H+2): fit the log-log slope over mid frequencies
    h = 0.6
    hf = g.fractal_heightfield(np.random.default_rng(1), 1023.0, 1.0, hurst=h, rms_height_m=1.0)
    p = np.abs(np.fft.fft2(hf.z)) ** 2
    k = np.hypot(*np.meshgrid(np.fft.fftfreq(hf.z.shape[1]), np.fft.fftfreq(hf.z.shape[0])))
    bins = np.logspace(np.log10(0.01), np.log10(0.2), 12)
    idx = np.digitize(k.ravel(), bins)
    kk = [k.ravel()[idx == i].mean() for i in range(1, len(bins))]
    pp = [p.ravel()[idx == i].mean() for i in range(1, len(bins))]
    slope = np.polyfit(np.log(kk), np.log(pp), 1)[0]
    assert slope == pytest.approx(-(2 * h + 2), abs=0.25)


def test_crater_depth_to_diameter_and_power_law():
    rng = np.random.default_rng(5)
    d = g.crater_diameters(rng, 1e8, 10.0, 1000.0, 200.0, slope=2.0)
    # cumulative N(>D) ~ D^-2: N(>20) / N(>10) = 1/4
    ratio = np.sum(d > 20) / np.sum(d > 10)
    assert ratio == pytest.approx(0.25, abs=0.03)
    flat = g.HeightField(np.zeros((201, 201)), (-100.0, -100.0), 1.0)
    one = g.add_craters(flat, np.random.default_rng(0), np.array([80.0]))
    depth = one.z.max() - one.z.min()
    # rim crest to floor: (0.2 + 0.04) D ... measured crest-to-floor over D (Pike 1977: d/D about 0.2)
    assert depth / 80.0 == pytest.approx(0.2, abs=0.02)
    assert one.z.max() == pytest.approx(0.04 * 80.0, rel=0.05, abs=0)


def test_rocks_and_city_meshes():
    rng = np.random.default_rng(2)
    ground = g.HeightField(np.zeros((11, 11)), (0.0, 0.0), 10.0)
    r = g.rocks(rng, ground, 50)
    assert len(r.faces) == 50 * 80
    city = g.city_blocks(rng, 400.0, height_median_m=20.0, height_sigma=0.3)
    boxes = city.split(only_watertight=False)
    assert all(b.is_watertight and b.volume > 0 for b in boxes[:10])
    heights = city.vertices[:, 2].reshape(-1, 8).max(axis=1)
    assert np.median(heights) == pytest.approx(20.1, rel=0.2, abs=0)


def test_heightfield_mesh_and_sampling():
    z = np.arange(12.0).reshape(3, 4)
    hf = g.HeightField(z, (10.0, 20.0), 2.0)
    assert hf.sample([[12.0, 22.0]])[0] == pytest.approx(5.0)
    m = hf.to_mesh()
    assert len(m.faces) == 2 * 3 * 2
    assert np.all(m.face_normals[:, 2] > 0)


def test_loaders_npy_png_tiff(tmp_path):
    from PIL import Image

    z = (np.arange(20, dtype=np.uint16).reshape(4, 5) * 100)
    np.save(tmp_path / "h.npy", z.astype(float))
    Image.fromarray(z).save(tmp_path / "h.png")
    Image.fromarray(z.astype(np.float32)).save(tmp_path / "h.tif")
    for name in ("h.npy", "h.png", "h.tif"):
        hf = load_heightfield(tmp_path / name, pixel_m=2.0, origin=(100.0, 50.0))
        # row 0 of the raster is the north edge: it becomes the last row (largest y)
        assert np.array_equal(hf.z[-1], z[0].astype(float)), name
        assert hf.origin == (100.0, 50.0 - 3 * 2.0)
    # GeoTIFF tags: pixel scale and tie point
    im = Image.fromarray(z.astype(np.float32))
    im.save(tmp_path / "geo.tif", tiffinfo={33550: (5.0, 5.0, 0.0), 33922: (0.0, 0.0, 0.0, 1000.0, 2000.0, 0.0)})
    hf = load_heightfield(tmp_path / "geo.tif")
    assert hf.pixel_m == 5.0
    assert hf.origin == pytest.approx((1002.5, 2000.0 - 2.5 - 3 * 5.0))


def test_loader_errors_name_the_file(tmp_path):
    with pytest.raises(TerrainError, match=r"nope.npy: no such file"):
        load_heightfield(tmp_path / "nope.npy", pixel_m=1.0)
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not a png")
    with pytest.raises(TerrainError, match=r"bad.png: cannot read"):
        load_heightfield(bad, pixel_m=1.0)
    nan = np.ones((3, 3))
    nan[1, 1] = np.nan
    np.save(tmp_path / "nan.npy", nan)
    with pytest.raises(TerrainError, match=r"nan.npy: 1 non-finite"):
        load_heightfield(tmp_path / "nan.npy", pixel_m=1.0)
    np.save(tmp_path / "ok.npy", np.ones((3, 3)))
    with pytest.raises(TerrainError, match=r"ok.npy: pixel_m is required"):
        load_heightfield(tmp_path / "ok.npy")
    empty = tmp_path / "empty.obj"
    empty.write_text("# nothing\n")
    with pytest.raises(TerrainError, match=r"empty.obj"):
        load_mesh(empty)
    junk = tmp_path / "junk.stl"
    junk.write_bytes(b"\x00\x01garbage")
    with pytest.raises(TerrainError, match=r"junk.stl"):
        load_mesh(junk)


@pytest.mark.parametrize("suffix", ["obj", "stl", "ply", "glb"])
def test_mesh_roundtrip(tmp_path, suffix):
    box = trimesh.creation.box((2.0, 3.0, 4.0))
    path = tmp_path / f"box.{suffix}"
    box.export(path)
    m = load_mesh(path)
    assert len(m.faces) == 12
    assert m.bounds == pytest.approx(box.bounds)


def test_truth_queries_over_a_roof():
    s = Scene()
    s.add("ground", g.flat_ground(200.0, height_m=2.0), "medium_dry_ground")
    s.add("house", g.boxes(np.array([[0.0, 0.0]]), np.array([[20.0, 20.0]]), np.array([2.0]), np.array([10.0])),
          "concrete")
    pts = np.array([[0.0, 0.0, 50.0], [50.0, 0.0, 50.0]])
    assert s.agl_true_m(pts) == pytest.approx([38.0, 48.0], rel=1e-12, abs=0)
    assert s.height_below(pts) == pytest.approx([12.0, 2.0], rel=1e-12, abs=0)
    assert s.terrain_height([[50.0, 50.0]])[0] == pytest.approx(2.0, abs=1e-9)
    # beside the house looking down with a 30 deg cone: the roof corner region is nearer than the ground
    p = np.array([20.0, 0.0, 30.0])
    near = s.nearest_in_beam_m(p, [0, 0, -1], np.radians(30))
    # roof edge at x = 10, z = 12: in the cone (angle atan(10/18) = 29.05 deg); range sqrt(10^2 + 18^2)
    assert near == pytest.approx(np.hypot(10.0, 18.0), rel=1e-6, abs=0)
    # a narrow cone sees only the ground: 28 m straight down
    assert s.nearest_in_beam_m(p, [0, 0, -1], np.radians(5)) == pytest.approx(28.0, rel=1e-9, abs=0)
