"""Meshes that crash or fool FCL, and mesh files cut short: degenerate and duplicate faces are removed (counted
in a warning) before FCL sees them, a mesh with nothing left is refused, a truncated binary STL is named as
such."""

import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh

from radar.frames import body_to_scene
from terrain import generators as g
from terrain.collision import Airframe, CollisionWorld
from terrain.errors import TerrainError
from terrain.loaders import load_mesh
from terrain.scene import MeshCleanedWarning, Scene, clean_mesh

ROOT = Path(__file__).resolve().parents[2]

#: a 200 m ground square at z = 0 (faces 0, 1), then a collinear face, two with a repeated vertex, a face on
#: one point, a duplicate of face 0 and face 1 again in the other winding
DEGENERATE_OBJ = """\
v -100 -100 0
v 100 -100 0
v 100 100 0
v -100 100 0
v 0 0 0
v 1 0 0
v 2 0 0
v 100 -100 0
f 1 2 3
f 1 3 4
f 5 6 7
f 5 5 6
f 2 8 3
f 6 6 6
f 1 2 3
f 4 3 1
"""


def test_degenerate_and_duplicate_faces_are_removed_and_counted(tmp_path):
    path = tmp_path / "degenerate.obj"
    path.write_text(DEGENERATE_OBJ)
    with pytest.warns(MeshCleanedWarning, match=r"degenerate\.obj: removed 4 degenerate and 2 duplicate faces of 8"):
        mesh = load_mesh(path)
    assert mesh.faces.tolist() == [[0, 1, 2], [0, 2, 3]]
    assert np.asarray(mesh.vertices).shape == (8, 3)  # vertices untouched: indices keep their meaning


def test_a_clean_mesh_comes_back_as_it_is():
    mesh = g.flat_ground(100.0, pixel_m=10.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert clean_mesh(mesh, "ground") is mesh


def test_a_thin_but_real_triangle_is_kept_at_any_scale():
    # a 1 cm high sliver 10 km long is a face (sine 1e-6); three corners 1e-15 off a line are not
    for scale in (1e-3, 1.0, 1e4):
        v = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1e-6, 0], [0.5, 1e-15, 0]]) * scale
        mesh = trimesh.Trimesh(v, [[0, 1, 2], [0, 1, 3]], process=False)
        with pytest.warns(MeshCleanedWarning, match="removed 1 degenerate and 0 duplicate"):
            assert clean_mesh(mesh, "m").faces.tolist() == [[0, 1, 2]]


def test_a_mesh_of_only_degenerate_faces_is_refused(tmp_path):
    path = tmp_path / "line.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n")
    with pytest.raises(TerrainError, match=r"line\.obj: all 2 faces are degenerate \(2\) or duplicates \(0\)"):
        load_mesh(path)


def test_scene_and_collision_world_clean_what_they_are_given():
    v = np.array([[-50, -50, 0], [50, -50, 0], [50, 50, 0], [0, 0, 0], [1, 0, 0], [2, 0, 0]], float)
    raw = trimesh.Trimesh(v, [[0, 1, 2], [3, 4, 5], [3, 3, 4]], process=False)
    with pytest.warns(MeshCleanedWarning, match="scene object 'ground': removed 2 degenerate"):
        s = Scene().add("ground", raw, "concrete")
    assert s.n_triangles == 1
    with pytest.warns(MeshCleanedWarning, match="mesh: removed 2 degenerate"):
        world = CollisionWorld(raw)
    # 5 m above the ground triangle: the degenerate faces at z = 0 gave FCL a distance of 1e-323
    clear = world.clearance(Airframe(box_m=(1.0, 1.0, 0.2), gear_points_m=[[0, 0, 0.5]]), [20.0, -20.0, 5.0],
                            body_to_scene(0.0, 0.0, 0.0))
    assert clear.gear_m[0] == pytest.approx(5.0 - 0.5 - 0.01, abs=1e-6)  # level: the gear 0.5 m down
    assert clear.airframe_m == pytest.approx(5.0 - 0.1, abs=1e-6)
    with pytest.warns(MeshCleanedWarning, match="airframe.mesh: removed 2 degenerate"):
        af = Airframe(mesh=raw, gear_points_m=np.zeros((0, 3)))
    assert len(af.mesh.faces) == 1


def test_fcl_queries_on_meshes_full_of_degenerate_faces_do_not_crash():
    """python-fcl's signed distance segfaults on degenerate triangles (random meshes like these kill the
    process within a few hundred queries); through CollisionWorld they never reach it. In a child process, so
    a crash fails the test instead of killing the suite."""
    code = textwrap.dedent("""
        import warnings
        import numpy as np
        import trimesh
        from terrain.collision import Airframe, CollisionWorld
        warnings.simplefilter("ignore")
        rng = np.random.default_rng(1)
        for trial in range(150):
            v = rng.normal(size=(50, 3)) * 3
            f = rng.integers(0, 50, size=(60, 3))
            f[::3, 1] = f[::3, 0]
            v[::4] = v[1::4][: len(v[::4])]
            world = CollisionWorld(trimesh.Trimesh(v, f, process=False))
            af = Airframe(box_m=(1.0, 1.0, 0.3), gear_points_m=[[0.0, 0.0, 0.2]])
            world.contact(af, rng.normal(size=3), np.eye(3))
        print("ok")
    """)
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", (proc.returncode, proc.stderr[-2000:])


def test_a_truncated_binary_stl_is_named_as_such(tmp_path):
    whole = tmp_path / "box.stl"
    trimesh.creation.box((10.0, 10.0, 1.0)).export(whole)
    data = whole.read_bytes()
    assert len(data) == 84 + 50 * 12
    assert len(load_mesh(whole).faces) == 12
    cut = tmp_path / "cut.stl"
    cut.write_bytes(data[:300])
    with pytest.raises(TerrainError, match=r"cut\.stl: truncated binary STL \(its header counts 12 triangles, "
                                           r"684 bytes; the file has 300\)"):
        load_mesh(cut)
    cut.write_bytes(data[:60])
    with pytest.raises(TerrainError, match=r"cut\.stl: truncated binary STL \(60 bytes, shorter than its 84-byte"):
        load_mesh(cut)


def test_an_ascii_stl_still_loads(tmp_path):
    path = tmp_path / "tri.stl"
    path.write_text("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                    "endloop\nendfacet\nendsolid t\n")
    assert len(load_mesh(path).faces) == 1
