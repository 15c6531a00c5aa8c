"""A scene: named meshes, each with a material, concatenated into one triangle mesh with per-triangle
material and object ids; and the truth queries the scoring needs (height below a point, ``agl_true_m``,
``nearest_in_beam_m``).

Every mesh is cleaned as it enters (:func:`clean_mesh`): degenerate faces (two corners on one vertex, or
three collinear corners) and duplicate faces are removed, with a :class:`MeshCleanedWarning` counting
them. FCL's distance queries crash the process (SIGSEGV) or report a bogus contact on such faces.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import trimesh

from terrain.errors import TerrainError
from terrain.materials import Material, material
from terrain.ray_base import Caster, check_mesh
from terrain.rays import DEFAULT_BACKEND, check_backend, new_caster

#: Upper bound on the triangles of one scene (memory: about 100 bytes per triangle with the BVHs).
MAX_SCENE_TRIANGLES = 20_000_000
#: A face is degenerate when twice its area is at most this fraction of its longest edge squared (the sine of
#: its smallest angle, roughly): three collinear corners in float64, whatever the mesh's scale.
DEGENERATE_SINE = 1e-12


class MeshCleanedWarning(UserWarning):
    """A mesh had degenerate or duplicate faces, which were removed; the message names the mesh and counts
    them."""


def clean_mesh(mesh: trimesh.Trimesh, name: str) -> trimesh.Trimesh:
    """``mesh`` without its degenerate and duplicate faces, checked first (:func:`check_mesh`).

    Degenerate: two corners with one vertex index or one position, or three collinear corners (twice the
    area at most :data:`DEGENERATE_SINE` times the longest edge squared). Duplicate: the same three vertex
    positions as an earlier face, in either winding; the first is kept. The same mesh comes back when nothing
    is removed (no copy); otherwise a new one (unprocessed, the vertices untouched) and a
    :class:`MeshCleanedWarning` naming ``name`` with the counts. A mesh with nothing left is a
    :class:`TerrainError`.
    """
    check_mesh(mesh, name)
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    a = v[f[:, 0]]
    e1, e2 = v[f[:, 1]] - a, v[f[:, 2]] - a
    cross = np.stack([e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1], e1[:, 2] * e2[:, 0] - e1[:, 0] * e2[:, 2],
                      e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]])
    twice_area_sq = np.einsum("ij,ij->j", cross, cross)
    e3 = e2 - e1
    longest_sq = np.maximum(np.maximum(np.einsum("ij,ij->i", e1, e1), np.einsum("ij,ij->i", e2, e2)),
                            np.einsum("ij,ij->i", e3, e3))
    # NaN-safe; a zero-length edge gives area 0
    degenerate = ~(twice_area_sq > (DEGENERATE_SINE * longest_sq) ** 2)
    # duplicates by position: the vertices at one place share one id, and a face is its sorted ids; a stable
    # sort keeps the first of equal faces first
    place = np.ascontiguousarray(v + 0.0).view(np.dtype((np.void, 24))).ravel()  # + 0.0: -0.0 is 0.0
    _, same = np.unique(place, return_inverse=True)
    key = np.sort(same.reshape(-1)[f], axis=1)
    order = np.lexsort(key.T[::-1])
    ranked = key[order]
    duplicate = np.zeros(len(f), dtype=bool)
    duplicate[order[1:]] = np.all(ranked[1:] == ranked[:-1], axis=1)
    duplicate &= ~degenerate
    n_deg, n_dup = int(degenerate.sum()), int(duplicate.sum())
    if n_deg == 0 and n_dup == 0:
        return mesh
    keep = ~(degenerate | duplicate)
    if not keep.any():
        raise TerrainError(f"{name}: all {len(f)} faces are degenerate ({n_deg}) or duplicates ({n_dup})")
    warnings.warn(f"{name}: removed {n_deg} degenerate and {n_dup} duplicate faces of {len(f)}",
                  MeshCleanedWarning, stacklevel=2)
    return trimesh.Trimesh(v, f[keep], process=False)


@dataclass(frozen=True)
class SceneObject:
    """One named mesh of a scene and the name of its material."""

    name: str
    mesh: trimesh.Trimesh
    material: str


class Scene:
    """Named meshes with materials.

    Parameters
    ----------
    seed : int
        The scene's seed: it fixes the scatterers (positions and phases per facet) that propagation
        attaches to the terrain, so speckle is a property of the scene.
    ray_backend : {"embree", "fcl"}
        The backend of the scene's one ray caster (:attr:`caster`), which the truth queries use; settable
        until the caster is built (the first query, or ``caster``; adding a mesh drops it).

    Attributes (after :meth:`add`)
    ------------------------------
    mesh : trimesh.Trimesh
        All objects concatenated; triangle i of the scene is ``mesh.faces[i]``.
    triangle_material : (n_tri,) int
        Index into :attr:`materials` of each triangle's material.
    triangle_object : (n_tri,) int
        Index into :attr:`objects` of each triangle's object.
    caster : terrain.ray_base.Caster
        The scene's ray caster, built on first use.
    """

    def __init__(self, seed: int = 0, ray_backend: str = DEFAULT_BACKEND) -> None:
        if not isinstance(seed, int | np.integer) or seed < 0:
            raise TerrainError(f"scene.seed: must be a non-negative integer, got {seed!r}")
        self.seed = int(seed)
        self.ray_backend = ray_backend
        self.objects: list[SceneObject] = []
        self.materials: list[Material] = []
        #: object name -> terrain.tiles.TileStream of the objects made in tiles around the aircraft (follow)
        self.streams: dict = {}

    @property
    def ray_backend(self) -> str:
        """The backend of :attr:`caster` ("embree" or "fcl"); a new name only until the caster is built."""
        return self._ray_backend

    @ray_backend.setter
    def ray_backend(self, name: str) -> None:
        name = check_backend(name, "scene.ray_backend")
        if "_caster" in self.__dict__ and name != self._ray_backend:
            raise TerrainError(f"scene.ray_backend: the scene's {self._ray_backend} caster is built already; "
                               f"choose {name!r} before the first query")
        self._ray_backend = name

    # ----------------------------------------------------------------------------------------- building
    def add(self, name: str, mesh: trimesh.Trimesh, mat: Material | str, empty: bool = False) -> Scene:
        """Add a mesh under a unique name with a material (a :class:`Material` or a library name); ``empty``: a
        mesh without faces is taken as it is (a stream of objects with none around the aircraft yet)."""
        if any(o.name == name for o in self.objects):
            raise TerrainError(f"scene.objects: duplicate name {name!r}")
        if not (empty and len(mesh.faces) == 0):
            mesh = clean_mesh(mesh, f"scene object {name!r}")
        mat = material(mat) if isinstance(mat, str) else mat
        known = {m.name: m for m in self.materials}
        if mat.name in known and known[mat.name] != mat:
            raise TerrainError(f"scene.materials: two different materials named {mat.name!r}")
        if mat.name not in known:
            self.materials.append(mat)
        n = sum(len(o.mesh.faces) for o in self.objects) + len(mesh.faces)
        if n > MAX_SCENE_TRIANGLES:
            raise TerrainError(f"scene: {n} triangles exceed the limit of {MAX_SCENE_TRIANGLES}")
        self.objects.append(SceneObject(name, mesh, mat.name))
        for key in ("mesh", "top_m", "triangle_material", "triangle_object", "triangle_key", "_caster"):
            self.__dict__.pop(key, None)
        return self

    def replace(self, name: str, mesh: trimesh.Trimesh) -> Scene:
        """Put a new mesh in object ``name`` (its material kept); the caches and the caster are rebuilt on the
        next query (hold :class:`FollowingCaster` to follow them)."""
        if len(mesh.faces) or not (name in self.streams and self.streams[name].objects):
            check_mesh(mesh, f"scene object {name!r}")
        k = self.object_id(name)
        self.objects[k] = SceneObject(name, mesh, self.objects[k].material)
        n = sum(len(o.mesh.faces) for o in self.objects)
        if n > MAX_SCENE_TRIANGLES:
            raise TerrainError(f"scene: {n} triangles exceed the limit of {MAX_SCENE_TRIANGLES}")
        for key in ("mesh", "top_m", "triangle_material", "triangle_object", "triangle_key", "_caster"):
            self.__dict__.pop(key, None)
        return self

    def stream(self, name: str, stream, mat: Material | str, points_xy) -> Scene:
        """Add object ``name`` made of a terrain.tiles.TileStream's tiles around ``points_xy`` (n, 2); a stream of
        objects (rocks, buildings) may have none there yet."""
        stream.update(points_xy)
        mesh = stream.mesh()
        if mesh is None:
            raise TerrainError(f"scene object {name!r}: no terrain in the tiles around {np.asarray(points_xy)[0]}")
        self.add(name, mesh, mat, empty=stream.objects)
        if len(self.objects[-1].mesh.faces) != len(mesh.faces):
            raise TerrainError(f"scene object {name!r}: its tiles hold degenerate or duplicate faces")
        self.streams[name] = stream
        return self

    def follow(self, points_xy) -> bool:
        """Update every streamed object to the tiles around ``points_xy`` (the aircraft's predicted footprint,
        (n, 2) metres); whether the scene changed."""
        changed = False
        for name, stream in self.streams.items():
            if stream.update(points_xy):
                mesh = stream.mesh()
                if mesh is not None:  # past the terrain's end: the last tiles stay
                    self.replace(name, mesh)
                    changed = True
        return changed

    def material_id(self, name: str) -> int:
        for i, m in enumerate(self.materials):
            if m.name == name:
                return i
        raise TerrainError(f"scene.materials: no material named {name!r}")

    def material_specs(self) -> dict[int, dict]:
        """Plain data per material id (name, ITU (a, b, c, d), backscatter model by name, near-nadir carrier,
        target class, roughness, texture, correlation time): what the radar side turns into its radio materials
        without importing terrain."""
        return {i: {"name": m.name, "itu_abcd": m.itu_abcd, "backscatter": dict(m.backscatter),
                    "near_nadir": m.near_nadir, "target_class": m.target_class, "rms_height_m": m.rms_height_m,
                    "texture_shape": m.texture_shape, "texture_cell_m": m.texture_cell_m,
                    "correlation_time_s": m.correlation_time_s}
                for i, m in enumerate(self.materials)}

    def object_id(self, name: str) -> int:
        for i, o in enumerate(self.objects):
            if o.name == name:
                return i
        raise TerrainError(f"scene.objects: no object named {name!r}")

    def _require_objects(self) -> None:
        if not self.objects:
            raise TerrainError("scene: no objects (add a mesh first)")

    @cached_property
    def mesh(self) -> trimesh.Trimesh:
        self._require_objects()
        vertices, faces, offset = [], [], 0
        for o in self.objects:
            vertices.append(np.asarray(o.mesh.vertices, dtype=np.float64))
            faces.append(np.asarray(o.mesh.faces, dtype=np.int64) + offset)
            offset += len(o.mesh.vertices)
        return trimesh.Trimesh(np.concatenate(vertices), np.concatenate(faces), process=False)

    @cached_property
    def top_m(self) -> float:
        """Height of the scene's highest vertex, m (a cast from above it meets every surface)."""
        return float(self.mesh.bounds[1, 2])

    @cached_property
    def triangle_object(self) -> np.ndarray:
        self._require_objects()
        return np.repeat(np.arange(len(self.objects)), [len(o.mesh.faces) for o in self.objects])

    @cached_property
    def triangle_material(self) -> np.ndarray:
        ids = np.array([self.material_id(o.material) for o in self.objects], dtype=np.int64)
        return ids[self.triangle_object]

    @cached_property
    def triangle_key(self) -> np.ndarray | None:
        """(n_tri,) int64 key of each triangle that does not depend on which tiles are loaded, for the hashes that
        fix the scatterers (radar.propagation.scatterers): a streamed object's face by its tile and its index in
        the tile (terrain.tiles.TileStream.face_keys), another object's by its index in the object, each mixed
        with the object's index. None for a scene without streamed objects (its triangle indices are stable)."""
        if not self.streams:
            return None
        from terrain.tiles import tile_face_keys

        keys = []
        for k, o in enumerate(self.objects):
            s = self.streams.get(o.name)
            local = s.face_keys() if s is not None else tile_face_keys(-1, -1, len(o.mesh.faces))
            keys.append(tile_face_keys(k, 0, 1).view(np.uint64) ^ local.view(np.uint64))
        return np.concatenate(keys).view(np.int64)

    def triangle_name(self, triangle: int) -> str:
        """The name of what triangle ``triangle`` belongs to: its object's, and for a streamed rock or building
        also the one it is in its tile, ``"object/a_b/k"`` (terrain.tiles.TileStream.part_of_face)."""
        k = int(self.triangle_object[triangle])
        name = self.objects[k].name
        stream = self.streams.get(name)
        if stream is not None:
            first = int(np.searchsorted(self.triangle_object, k))
            part = stream.part_of_face(int(triangle) - first)
            if part is not None:
                return f"{name}/{part}"
        return name

    @property
    def n_triangles(self) -> int:
        return int(len(self.mesh.faces))

    @property
    def caster(self) -> Caster:
        """The scene's one ray caster (of :attr:`ray_backend`), built on first use. The truth queries cast
        with it, and ``terrain.rays.RayCaster(scene)`` hands it out for the scene's backend."""
        return self._caster

    @cached_property
    def _caster(self) -> Caster:
        return new_caster(self, self.ray_backend)

    def wrap_caster(self, wrapper) -> None:
        """Route the scene's own queries (truth, heights) through ``wrapper(caster)`` from now on: a
        benchmark's timer of them. The wrapper must keep the caster's interface; adding a mesh drops it with
        the caster."""
        self.__dict__["_caster"] = wrapper(self.caster)

    # ------------------------------------------------------------------------------------ truth queries
    def height_below(self, points: np.ndarray) -> np.ndarray:
        """Height (scene z, metres) of the first surface straight below each point; NaN where none.

        points : (n, 3) float, metres. Returns (n,) float, metres.
        """
        points = _points(points, "points")
        down = np.broadcast_to([0.0, 0.0, -1.0], points.shape)
        hits = self._caster.cast(points, down)
        return np.where(np.isfinite(hits.distance), points[:, 2] - hits.distance, np.nan)

    def height_below_point(self, x_m: float, y_m: float, z_m: float) -> float:
        """``height_below`` of one point as a float (NaN where nothing is below), without the array
        set-up: the FDM's terrain probe at every step."""
        d = self._caster.distance_down(float(x_m), float(y_m), float(z_m))
        return float(z_m) - d if math.isfinite(d) else math.nan

    def terrain_height(self, xy: np.ndarray) -> np.ndarray:
        """Height of the top-most surface at horizontal positions ``xy`` (n, 2) metres; NaN off the scene."""
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        if xy.shape[1] != 2:
            raise TerrainError(f"xy: shape {xy.shape}, expected (n, 2)")
        top = self.mesh.bounds[1, 2] + 1.0 + 1e-6 * self.mesh.scale
        return self.height_below(np.column_stack([xy, np.full(len(xy), top)]))

    def agl_true_m(self, antenna_positions: np.ndarray) -> np.ndarray:
        """Vertical distance from each antenna to the first surface directly below (a roof over a roof).

        antenna_positions : (n, 3) float, metres. Returns (n,) float, metres (inf where nothing is below).
        """
        points = _points(antenna_positions, "antenna_positions")
        down = np.broadcast_to([0.0, 0.0, -1.0], points.shape)
        return self._caster.cast(points, down).distance

    def nearest_in_beam_m(self, antenna_position: np.ndarray, boresight: np.ndarray, half_angle_rad: float,
                          n_rays: int = 4096) -> float:
        """Shortest range from the antenna to any surface inside a cone around the boresight.

        The minimum is taken over (i) ``n_rays`` rays filling the cone (a golden-angle spiral, uniform in
        solid angle), its axis and its rim, (ii) the foot of the perpendicular from the antenna onto the plane
        of every triangle those rays hit, when it lies on that triangle, inside the cone and in view (the
        exact nearest point of a facet), (iii) the nearest points of those triangles' edges and the mesh
        vertices inside the cone, when in view (roof edges and corners). Exact when the nearest point is a
        facet interior point, an edge point or a vertex of a triangle the rays see; otherwise (the cone's
        rim cutting a facet) at most the ray spacing off. ``inf`` when the cone sees nothing.

        antenna_position : (3,) float, metres; boresight : (3,) float (normalised here);
        half_angle_rad : float, radians, in (0, pi/2].
        """
        p = np.asarray(antenna_position, dtype=float).reshape(3)
        b = np.asarray(boresight, dtype=float).reshape(3)
        if not np.all(np.isfinite(p)) or not np.all(np.isfinite(b)) or np.linalg.norm(b) == 0:
            raise TerrainError("antenna_position/boresight: must be finite, boresight non-zero")
        if not 0.0 < half_angle_rad <= np.pi / 2:
            raise TerrainError(f"half_angle_rad: must lie in (0, pi/2], got {half_angle_rad}")
        b = b / np.linalg.norm(b)
        cos_lim = np.cos(half_angle_rad)
        caster = self._caster
        dirs = cone_directions(b, half_angle_rad, n_rays)
        hits = caster.cast(np.broadcast_to(p, dirs.shape), dirs)
        best = float(np.min(hits.distance, initial=np.inf))

        tri = np.unique(hits.triangle[hits.triangle >= 0])
        n = caster.triangle_normal[tri]
        a = caster.triangle_v0[tri]
        feet = p[None, :] - np.einsum("ij,ij->i", p[None, :] - a, n)[:, None] * n
        # nearest points on the edges of those triangles (roof and wall edges)
        ends = np.stack([a, a + caster.triangle_e1[tri], a + caster.triangle_e2[tri]], axis=1)  # (k, 3, 3)
        e0 = ends.reshape(-1, 3)
        e1 = np.roll(ends, -1, axis=1).reshape(-1, 3)
        seg = e1 - e0
        with np.errstate(divide="ignore", invalid="ignore"):
            f = np.clip(np.einsum("ij,ij->i", p[None, :] - e0, seg) / np.einsum("ij,ij->i", seg, seg), 0.0, 1.0)
        edge_pts = e0 + np.nan_to_num(f)[:, None] * seg
        verts = self.mesh.vertices
        rel = verts - p
        r = np.linalg.norm(rel, axis=1)
        corners = verts[(r > 0) & (rel @ b >= cos_lim * r) & (r < best)]
        cand = np.concatenate([feet, edge_pts, corners])
        rel = cand - p
        r = np.linalg.norm(rel, axis=1)
        ok = (r > 0) & (rel @ b >= cos_lim * r * (1 - 1e-12)) & (r < best)
        if np.any(ok):
            cand, r = cand[ok], r[ok]
            # in view and on a surface: the first hit towards the candidate is the candidate itself
            hits = caster.cast(np.broadcast_to(p, cand.shape), (cand - p) / r[:, None])
            seen = np.abs(hits.distance - r) <= 1e-9 * r + 1e-9
            if np.any(seen):
                best = min(best, float(np.min(r[seen])))
        return best


class FollowingCaster:
    """The current caster of a scene whose objects change (:meth:`Scene.follow`): every attribute is the scene's
    caster's at the time it is read."""

    def __init__(self, scene: Scene) -> None:
        self._scene = scene

    def __getattr__(self, name):
        return getattr(self._scene.caster, name)


def cone_directions(boresight: np.ndarray, half_angle_rad: float, n: int) -> np.ndarray:
    """(n + 65, 3) unit vectors: the axis, a golden-angle spiral filling the cone (uniform in solid angle)
    and 64 on its rim."""
    i = np.arange(n) + 0.5
    cos_t = 1.0 - (i / n) * (1.0 - np.cos(half_angle_rad))
    phi = i * np.pi * (3.0 - np.sqrt(5.0))
    rim_phi = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    cos_t = np.concatenate([[1.0], cos_t, np.full(64, np.cos(half_angle_rad))])
    phi = np.concatenate([[0.0], phi, rim_phi])
    sin_t = np.sqrt(np.clip(1 - cos_t**2, 0, None))
    local = np.column_stack([sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t])
    return local @ orthonormal_frame(boresight)


def orthonormal_frame(axis: np.ndarray) -> np.ndarray:
    """(3, 3) rows e1, e2, axis: a right-handed orthonormal frame whose third row is ``axis``."""
    z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(ref, z)
    x /= np.linalg.norm(x)
    return np.vstack([x, np.cross(z, x), z])


def _points(points, name: str) -> np.ndarray:
    points = np.atleast_2d(np.asarray(points, dtype=float))
    if points.ndim != 2 or points.shape[1] != 3:
        raise TerrainError(f"{name}: shape {points.shape}, expected (n, 3)")
    if not np.all(np.isfinite(points)):
        raise TerrainError(f"{name}: non-finite coordinates")
    return points
