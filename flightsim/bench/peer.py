"""A peer side by side for ``flightsim bench``: Sionna RT's per-element path solve against ours, on the same
small scene.

The scene: a flat 400 m square of medium dry ground and one 16 m x 16 m x 20 m concrete box whose near wall
stands 17 m east of nadir; the radar hovers 60 m up with one transmit element and an 8-element (4 x 2,
half-wavelength) receive array in the horizontal plane, at 4.3 GHz, two bounces at most. Both solvers shoot
the same number of rays from the transmitter (ours over the two-way beam, Sionna over the whole sphere) and
solve every receive element on its own (Sionna: ``synthetic_array=False``). Ours is
:func:`radar.propagation.propagate` (diffuse backscatter, the near-nadir Fresnel reflection and the double
bounces); Sionna's is ``PathSolver`` with specular and diffuse reflection, no line of sight between the
co-located antennas and no refraction. Each time is the median of repeated solves after a warm-up;
``sionna_ratio`` = Sionna's time / ours (above 1: ours is faster).

Sionna RT is an optional extra, never a dependency: without it the stage reports ``sionna_ratio: None`` and
``sionna: "not installed"``. Its solve runs in a child process (``python -m flightsim.bench.peer SPEC``)
because Dr.Jit's LLVM backend aborts the whole process when the system's libLLVM is too old for it.

The two scenes are checked to be one: the ground's reflection below the radar (the LOS path) must come at
the same delay in both, element by element (``peer_ground_delay_diff_s``).
"""

from __future__ import annotations

import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from flightsim.allocator import frame_settings
from radar.constants import SPEED_OF_LIGHT_M_S

CARRIER_HZ = 4.3e9
HEIGHT_M = 60.0
GROUND_SIZE_M = 400.0
BUILDING_CENTER_XY = (25.0, 0.0)
BUILDING_SIZE_XY = (16.0, 16.0)
BUILDING_HEIGHT_M = 20.0
ARRAY_SHAPE = (4, 2)  # rows x columns, half a wavelength apart
MAX_DEPTH = 2
#: Sionna's scattering coefficient S (diffusely scattered energy S^2 = -10 dB, as our sigma0 of -10 dB)
SCATTERING_COEFFICIENT = 10.0 ** (-10.0 / 20.0)
CHILD_TIMEOUT_S = 900.0
#: The beam ray counts the peer is compared at (the goal's ``sionna_ratio`` at 4 096; the quick run's 1 024).
PEER_RAYS = (1024, 4096, 16384, 65536)


def peer_scene():
    """The peer scene as a :class:`terrain.scene.Scene`: flat ground and one box building. Both materials
    are diffuse (sigma0 = -10 dB) and carry the coherent Fresnel reflection as specular paths."""
    from terrain import generators as g
    from terrain.materials import material
    from terrain.scene import Scene

    s = Scene(seed=0)
    s.add("ground", g.flat_ground(GROUND_SIZE_M), material("medium_dry_ground", near_nadir="specular"))
    s.add("building", g.boxes(np.array([BUILDING_CENTER_XY]), np.array([BUILDING_SIZE_XY]), np.zeros(1),
                              np.array([BUILDING_HEIGHT_M])), material("concrete", near_nadir="specular"))
    return s


def element_positions_m(carrier_hz: float = CARRIER_HZ) -> np.ndarray:
    """Receive element positions in the scene frame (ENU), (8, 3) m: a 4 x 2 half-wavelength grid 60 m up,
    rows along east, columns along north."""
    from radar.array import URA

    rows, cols = ARRAY_SHAPE
    body = URA(cols, rows, 0.5, carrier_hz).positions_m  # body x = north, y = east (level, heading north)
    return np.column_stack([body[:, 1], body[:, 0], np.full(len(body), HEIGHT_M) - body[:, 2]])


# --------------------------------------------------------------------------------------------- ours
def our_solver(n_rays: int):
    """(solve, positions, scene): ``solve()`` runs :func:`radar.propagation.propagate` once on the peer
    scene and returns (paths, stats); positions are the receive elements in the scene frame."""
    from radar import presets
    from radar.frames import NED_TO_ENU
    from radar.propagation import Pose, PropagationSettings, RadarFrontEnd, RadioMaterial, propagate
    from terrain.rays import RayCaster

    scene = peer_scene()
    caster = RayCaster(scene)
    pre = presets.get("landing_paper")
    tx, rx = pre.budget.antenna_patterns()
    pos = element_positions_m()
    centre = np.array([0.0, 0.0, HEIGHT_M])
    body = (pos - centre) @ NED_TO_ENU  # scene -> body frame
    front = RadarFrontEnd(CARRIER_HZ, pre.budget.tx_power_w, tx, rx, rx_positions_m=body,
                          loss_db=pre.budget.feeder_loss_db)
    materials = {int(i): RadioMaterial.from_spec(spec, CARRIER_HZ) for i, spec in scene.material_specs().items()}
    pose = Pose(centre)
    settings = PropagationSettings(n_rays=int(n_rays), max_bounces=MAX_DEPTH)

    def solve():
        return propagate(caster, materials, front, pose, scene.seed, settings, return_stats=True)

    return solve, pos, scene


def our_ground_delays(paths, scene) -> np.ndarray:
    """Per element, the delay of the ground's reflection below the radar (the shortest LOS path), s."""
    ground = scene.object_id("ground")
    out = np.full(paths.n_elements, np.nan)
    sel = paths.is_los & (paths.object_id == ground) & (paths.bounces == 1)
    np.fmin.at(out, paths.element[sel], paths.delay_s[sel])
    return out


# ------------------------------------------------------------------------------------------- Sionna
def _sionna_versions() -> dict:
    import importlib.metadata as md

    out = {}
    for dist in ("sionna-rt", "mitsuba", "drjit"):
        try:
            out[dist] = md.version(dist)
        except md.PackageNotFoundError:
            out[dist] = None
    return out


def _sionna_child(spec: dict) -> dict:
    """The Sionna side (run in the child process): build the scene from the exported meshes, solve
    ``repeats`` times after ``warmup`` solves, and return the median time, the path count, the ground's
    LOS reflection delay per element and the element positions."""
    import mitsuba as mi
    from sionna.rt import (
        ITURadioMaterial,
        PathSolver,
        PlanarArray,
        Receiver,
        SceneObject,
        Transmitter,
        load_scene,
    )
    from sionna.rt.constants import InteractionType

    scene = load_scene()
    scene.frequency = float(spec["carrier_hz"])
    objects = []
    for obj in spec["objects"]:
        mat = ITURadioMaterial(f"{obj['name']}-material", obj["itu_type"], thickness=float(obj["thickness_m"]),
                               scattering_coefficient=float(spec["scattering_coefficient"]))
        objects.append(SceneObject(fname=obj["file"], name=obj["name"], radio_material=mat))
    scene.add(objects)
    rows, cols = spec["array_shape"]
    scene.tx_array = PlanarArray(num_rows=1, num_cols=1, pattern="iso", polarization="V")
    scene.rx_array = PlanarArray(num_rows=int(rows), num_cols=int(cols), vertical_spacing=0.5,
                                 horizontal_spacing=0.5, pattern="iso", polarization="V")
    centre = mi.Point3f(*spec["position_m"])
    facing_down = mi.Point3f(0.0, math.pi / 2, 0.0)  # the array's normal (local x) to -z: its plane horizontal
    scene.add(Transmitter("tx", position=centre, orientation=facing_down))
    rx = Receiver("rx", position=centre, orientation=facing_down)
    scene.add(rx)
    solver = PathSolver()

    def solve():
        paths = solver(scene, max_depth=int(spec["max_depth"]), samples_per_src=int(spec["n_rays"]),
                       synthetic_array=False, los=False, specular_reflection=True, diffuse_reflection=True,
                       refraction=False, seed=1)
        tau = paths.tau.numpy()  # forces the evaluation
        return paths, tau

    for _ in range(int(spec["warmup"])):
        solve()
    times = []
    for _ in range(int(spec["repeats"])):
        t0 = time.perf_counter()
        paths, tau = solve()
        times.append(time.perf_counter() - t0)
    valid = paths.valid.numpy()[0, :, 0, 0]  # (rx elements, paths)
    inter = paths.interactions.numpy()[:, 0, :, 0, 0]  # (depth, rx elements, paths)
    objs = paths.objects.numpy()[:, 0, :, 0, 0]
    ground = int(scene.objects["ground"].object_id)
    single = valid & (inter[0] == InteractionType.SPECULAR) & (objs[0] == ground)
    if inter.shape[0] > 1:
        single &= inter[1] == InteractionType.NONE
    t = np.where(single, tau[0, :, 0, 0], np.inf).min(axis=1)
    rel = np.array(scene.rx_array.rotate(scene.wavelength, rx.orientation)).T  # (elements, 3)
    return {"median_s": statistics.median(times), "times_s": times, "paths": int(valid.sum()),
            "ground_delay_s": [float(v) if math.isfinite(v) else None for v in t],
            "element_positions_m": (np.asarray(spec["position_m"]) + rel).tolist(), "versions": _sionna_versions()}


def _export_meshes(scene, folder: Path) -> list[dict]:
    """The scene's objects as PLY files with their ITU material names and slab thicknesses."""
    thickness = {"ground": 1.0, "building": 0.3}
    out = []
    for o in scene.objects:
        path = folder / f"{o.name}.ply"
        o.mesh.export(path)
        out.append({"name": o.name, "file": str(path), "itu_type": o.material, "thickness_m": thickness[o.name]})
    return out


def run_sionna(n_rays: int, repeats: int, warmup: int = 1) -> dict:
    """Solve the peer scene with Sionna RT in a child process; returns its figures (see :func:`_sionna_child`).
    Raises RuntimeError with the child's last error line when it fails."""
    scene = peer_scene()
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        spec = {"objects": _export_meshes(scene, folder), "carrier_hz": CARRIER_HZ, "array_shape": ARRAY_SHAPE,
                "position_m": [0.0, 0.0, HEIGHT_M], "max_depth": MAX_DEPTH, "n_rays": int(n_rays),
                "scattering_coefficient": SCATTERING_COEFFICIENT, "repeats": int(repeats), "warmup": int(warmup)}
        (folder / "spec.json").write_text(json.dumps(spec))
        root = str(Path(__file__).resolve().parents[1])
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p))
        proc = subprocess.run([sys.executable, "-m", "flightsim.bench.peer", str(folder / "spec.json")],
                              capture_output=True, text=True, cwd=root, env=env, timeout=CHILD_TIMEOUT_S)
    if proc.returncode != 0:
        tail = [line for line in (proc.stderr or proc.stdout).splitlines() if line.strip()]
        raise RuntimeError(f"Sionna child exited {proc.returncode}: {tail[-1] if tail else 'no output'}")
    return json.loads(proc.stdout.splitlines()[-1])


# -------------------------------------------------------------------------------------------- stage
def sionna_version() -> str | None:
    """Sionna RT's version when ``sionna.rt`` can be imported, else None."""
    try:
        import sionna.rt
    except ImportError:
        return None
    return str(getattr(sionna.rt, "__version__", "unknown"))


@frame_settings()  # our solves as a run's frames: freed memory kept, one BLAS thread
def peer_stage(quick: bool) -> dict:
    """The bench's peer stage: ``sionna_ratio`` (Sionna's median solve time / ours), both times, ray and
    path counts, the ground-delay agreement and the peer's versions; ``sionna_ratio: None`` and
    ``sionna: "not installed"`` without Sionna RT."""
    version = sionna_version()
    if version is None:
        return {"sionna_ratio": None, "sionna": "not installed"}  # the goal's line: not measured
    from flightsim.bench.timing import median_time

    n_rays = 1024 if quick else 4096
    repeats = 3 if quick else 9
    # the solves at each ray count of the table (the quick run: its first two), each against its own
    out: dict = {}
    by_rays: dict = {}
    for n in PEER_RAYS:
        if quick and n > 4096:
            out[f"sionna_ratio_{_k(n)}"] = None
            continue
        by_rays[n] = theirs_n = run_sionna(n, repeats)
        ours_n = median_time(our_solver(n)[0], repeats)
        out |= {f"sionna_ratio_{_k(n)}": theirs_n["median_s"] / ours_n, f"peer_ours_{_k(n)}_s": ours_n,
                f"peer_sionna_{_k(n)}_s": theirs_n["median_s"], f"peer_sionna_{_k(n)}_paths": theirs_n["paths"]}
    theirs = by_rays.get(n_rays) or run_sionna(n_rays, repeats)
    solve, ours_pos, scene = our_solver(n_rays)
    ours_s = median_time(solve, repeats)
    paths, stats = solve()
    ours_delay = our_ground_delays(paths, scene)
    their_pos = np.asarray(theirs["element_positions_m"])
    # Sionna's element of each of ours (same grid, its own numbering)
    match = np.argmin(np.linalg.norm(ours_pos[:, None, :] - their_pos[None, :, :], axis=2), axis=1)
    offset = float(np.max(np.linalg.norm(ours_pos - their_pos[match], axis=1)))
    their_delay = np.array([np.nan if v is None else v for v in theirs["ground_delay_s"]])[match]
    return {
        "sionna_ratio": theirs["median_s"] / ours_s,
        "sionna": version,
        "peer_ours_s": ours_s,
        "peer_sionna_s": theirs["median_s"],
        "peer_elements": int(paths.n_elements),
        "peer_beam_rays": n_rays,
        "peer_ours_rays": int(stats["rays"]),
        "peer_sionna_rays": n_rays,  # samples per source, one transmit element
        "peer_ours_paths": int(paths.n_paths),
        "peer_sionna_paths": theirs["paths"],
        "peer_triangles": int(scene.n_triangles),
        "peer_element_offset_m": offset,
        "peer_ground_delay_ours_s": float(ours_delay[0]),
        "peer_ground_delay_sionna_s": float(their_delay[0]),
        "peer_ground_delay_diff_s": float(np.max(np.abs(ours_delay - their_delay))),
        "peer_expected_ground_delay_s": 2.0 * HEIGHT_M / SPEED_OF_LIGHT_M_S,
        "peer_versions": theirs["versions"],
    } | out


def _k(n: int) -> str:
    """A ray count's key: 1024 -> "1k" (a count below 1 024 or not a multiple of it as it is)."""
    return f"{n // 1024}k" if n >= 1024 and n % 1024 == 0 else str(n)


def ray_scaling(quick: bool) -> dict:
    """Our solve's growth with the beam rays on the peer scene (Sionna not needed): the time of one solve at
    65 536 beam rays over that of 16 solves at 4 096, timed alternately so both see the same machine load
    (the median of ``repeats`` pairs), ``ray_scaling_4k_64k``: 1 when the time grows as the rays do. Beside
    it the two medians, the rays and paths of each solve."""

    small, large = 4096, 65536
    times: dict[int, list[float]] = {small: [], large: []}
    solves = {n: our_solver(n)[0] for n in times}
    stats = {n: solve()[1] for n, solve in solves.items()}  # warm-up: the beam rays, the BVH
    for _ in range(2 if quick else 5):
        for n, solve in solves.items():
            t0 = time.perf_counter()
            for _ in range(large // n):
                solve()
            times[n].append(time.perf_counter() - t0)
    ratios = [b / a for a, b in zip(times[small], times[large])]
    return {"ray_scaling_4k_64k": statistics.median(ratios),
            "ray_scaling_4k_s": statistics.median(times[small]) / (large // small),
            "ray_scaling_64k_s": statistics.median(times[large]),
            "ray_scaling_4k_rays": int(stats[small]["rays"]), "ray_scaling_64k_rays": int(stats[large]["rays"]),
            "ray_scaling_4k_paths": int(stats[small]["paths"]), "ray_scaling_64k_paths": int(stats[large]["paths"])}


if __name__ == "__main__":
    print(json.dumps(_sionna_child(json.loads(Path(sys.argv[1]).read_text()))))
