"""The benchmark's stages, each ``(quick: bool) -> dict`` of figures under their JSON keys: the ray stage against
raw Embree, the synthesis, telemetry and Rerun writing, MUSIC, the detection chain, the FDM, the sweep engine's
scaling and, when installed, the peer (Sionna RT)."""

from __future__ import annotations

import itertools
import math
import tempfile
from pathlib import Path

import numpy as np

from flightsim.allocator import frame_settings
from flightsim.bench.timing import median_time


@frame_settings()  # as a run's frames: freed memory kept, one BLAS thread
def rays(quick: bool) -> dict:
    """Raw Embree first-hit rays/s and the propagation stage's rays/s (beam, occlusion and multipath rays)
    on the same reference city scene, in one run: ``ray_efficiency`` = stage / raw."""
    from flightsim.bench.kernels import benchmark_frame
    from flightsim.bench.rays import ray_stage_benchmark

    return ray_stage_benchmark(lambda s, c: benchmark_frame(c, s.material_specs(), s.seed), quick=quick)


def synthesis(quick: bool) -> dict:
    from flightsim.bench.kernels import benchmark_synthesis

    # the goal's case: 10 000 paths over 8 elements, 1024 samples (the quick run: 2 000)
    n_total = 2_000 if quick else 10_000
    r = benchmark_synthesis(n_paths=n_total // 8, n_elements=8, n_samples=1024, repeats=3 if quick else 5)
    return {
        "synthesis_paths": n_total,
        "synthesis_fast_s": r["fast_s"],
        "synthesis_exact_s": r["exact_s"],
        "synthesis_fft_s": r["fft_s"],
        "synthesis_speedup": r["exact_s"] / r["fast_s"],
        "synthesis_vs_fft": r["fast_s"] / r["fft_s"],
    }


def telemetry(quick: bool) -> dict:
    from flightsim.pipeline import contract_columns
    from flightsim.record.telemetry import TelemetryWriter

    block, repeats = 100, (3 if quick else 20)
    columns = contract_columns()
    row = {c.name: 1.0 for c in columns if c.type.__str__() == "double"}
    frames = itertools.count()

    with tempfile.TemporaryDirectory() as d:
        w = TelemetryWriter(Path(d), columns)

        def write_block():
            for _ in range(block):
                row["sim_time_s"] = float(next(frames))
                w.write(row)

        # blocks of frames (each frame one flushed batch), the median block over its frames
        per_frame = median_time(write_block, repeats) / block
        w.close()
    return {"telemetry_per_frame_s": per_frame}


def rerun(quick: bool) -> dict:
    from flightsim.record.rerun_log import FrameLog, RerunRecorder

    repeats = 1 if quick else 5
    rng = np.random.default_rng(0)
    rays = rng.normal(size=(256, 2, 3))  # the default decimation logs a few hundred rays a family
    frame = dict(
        position_m=np.zeros(3),
        rotation_body_to_scene=np.eye(3),
        scalars={"agl_true_m": 1.0},
        rays_los=rays,
        rays_nlos=rays,
        hits=rays[:, 1],
        beat_spectrum_db=rng.normal(size=512),
        range_time_row=rng.normal(size=512),
    )
    frames = itertools.count()
    with tempfile.TemporaryDirectory() as d:
        rec = RerunRecorder(Path(d) / "b.rrd", recording_id="bench")
        # a block of frames holds whole periods of the recorder's periodic work (the scalars go out every 64
        # frames, the trail and the range-time image every 10), so its mean per frame is the cost of a frame
        block = math.lcm(rec._scalar_batch, rec._slow_every)

        def log_block():
            for _ in range(block):
                i = next(frames)
                rec.log_frame(FrameLog(frame=i, sim_time_s=0.05 * i, **frame))

        per_frame = median_time(log_block, repeats) / block  # after a warm-up block
        logged = next(frames)
        rec.close()
        size = (Path(d) / "b.rrd").stat().st_size
    return {"rerun_per_frame_s": per_frame, "rerun_bytes_per_frame": size / logged}


def doa(quick: bool) -> dict:
    from flightsim.bench.doa import benchmark_music

    r = benchmark_music(n_elements=8, n_snapshots=1024, repeats=30 if quick else 200)
    return {"music_s": r["music_s"], "root_music_s": r["root_music_s"], "esprit_s": r["esprit_s"]}


def detection(quick: bool) -> dict:
    """Per frame: the FFT beat detection of one ramp (1024 real samples, ML refinement), the range FFT of
    an urban-landing frame (10 elements x 2 ramps x 1600 samples, Chebyshev, 4x zero padding), and the
    beam sweep and terrain mapping of a 3 x 3 URA over flat ground (97 beams within 30 deg of nadir, 6 deg apart,
    20 m up)."""
    from radar import imaging as im
    from radar.antenna import CosinePowerPattern
    from radar.array import URA
    from radar.detection import estimate_beat
    from radar.waveform import FMCWParams

    rng = np.random.default_rng(7)
    repeats = 5 if quick else 30
    fs, n = 1.0e6, 1024
    t = np.arange(n) / fs
    tone = np.sqrt(2.0) * np.cos(2 * np.pi * 123_456.7 * t + 0.3) + rng.standard_normal(n) * 0.1
    fft_s = median_time(lambda: estimate_beat(tone, fs, window="hann"), repeats)

    urban = FMCWParams(4.3e9, 200e6, 300.0, 1.0e6, shape="triangle", sampling="real", samples_per_ramp=1600)
    x = rng.standard_normal((10, 2, urban.n_samples))
    cube_s = median_time(lambda: im.range_cube(x, urban, "chebyshev", 80.0, 4), repeats)

    far = FMCWParams(4.3e9, 200e6, 300.0, 400e3, shape="triangle", sampling="iq", max_range_m=200.0)
    pat = CosinePowerPattern(4.0)
    ura = URA(3, 3, element_pattern=pat)
    rot = im.body_to_scene()
    paths = im.plane_scatterer_paths(ura, rot, 20.0, 6000 if quick else 30000, rng,
                                     max_off_nadir_rad=np.radians(45), element_pattern=pat)
    sig = np.sum(np.abs(paths.amplitude[paths.element == 0]) ** 2)
    cube = im.range_cube(im.reference_beat_signal(far, paths, 2, 1e-3 * sig, rng), far)
    dirs = im.look_directions(np.radians(30), np.radians(6))
    sweep_s = median_time(lambda: im.beam_sweep(cube, ura, dirs, rot, position_m=(0.0, 0.0, 20.0)),
                          max(3, repeats // 5))
    points = im.beam_sweep(cube, ura, dirs, rot, position_m=(0.0, 0.0, 20.0)).point_scene
    map_s = median_time(lambda: im.height_map(points, 2.0), repeats)
    return {"fft_detection_s": fft_s, "range_cube_s": cube_s, "range_cube_samples": int(urban.n_samples),
            "beam_sweep_s": sweep_s, "beam_sweep_beams": int(len(dirs)), "mapping_s": map_s}


def fdm(quick: bool) -> dict:
    """JSBSim steps with the state read-out: the median of timed blocks of 2 400 steps after a warm-up."""
    from flightsim.bench.fdm import benchmark_fdm

    r = benchmark_fdm(seconds=0.5 if quick else 3.0)
    return {"fdm_steps_per_s": r["fdm_steps_per_s"], "fdm_realtime_factor": r["realtime_factor"]}


def sweep(quick: bool) -> dict:
    from flightsim.bench.sweep import benchmark_sweep_scaling

    r = benchmark_sweep_scaling(n_runs=8 if quick else 24, workers=(1, 2), rounds=1 if quick else 3)
    return {
        "sweep_scaling": r["sweep_scaling"],
        "sweep_runs_per_s_1": r["runs_per_s"][1],
        "sweep_runs_per_s_2": r["runs_per_s"][2],
        "sweep_cores_obtained_2": r["cores_obtained"][2],
    }


def peer(quick: bool) -> dict:
    """Sionna RT side by side, when the optional extra is installed (:mod:`flightsim.bench.peer`)."""
    from flightsim.bench.peer import peer_stage

    return peer_stage(quick)


@frame_settings()  # as a run's frames: freed memory kept, one BLAS thread
def ray_scaling(quick: bool) -> dict:
    """Our solve at 64 k against 4 k beam rays on the peer scene (:func:`flightsim.bench.peer.ray_scaling`)."""
    from flightsim.bench.peer import ray_scaling as scaling

    return scaling(quick)


def landing(quick: bool) -> dict:
    """Urban landings per hour through ``flightsim sweep`` (:mod:`flightsim.bench.landing`)."""
    from flightsim.bench.landing import landing_throughput

    return landing_throughput(quick)
