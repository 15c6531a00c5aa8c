"""The radar kernels' benchmarks: the propagation stage on a reference frame, and the IF synthesis.

``benchmark_frame`` builds one reference propagation frame for :func:`flightsim.bench.rays.ray_stage_benchmark`
(ray_efficiency: the stage's rays per second against raw Embree's, in one run); ``stage_rays_per_second`` is the
stage's throughput on a caller's scene; ``benchmark_synthesis`` times the fast (NUFFT) and exact synthesis and
an FFT of the same output.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping

import numpy as np

from radar.constants import SPEED_OF_LIGHT_M_S
from radar.paths import PathSet
from radar.propagation import Pose, PropagationSettings, RadarFrontEnd, RadioMaterial, propagate
from radar.synthesis import beat_signal
from radar.waveform import FMCWParams


def stage_rays_per_second(scene, materials: Mapping[int, RadioMaterial], front: RadarFrontEnd, pose: Pose,
                          seed: int, settings: PropagationSettings | None = None, repeats: int = 3) -> dict:
    """Throughput of :func:`propagate`: rays it hands to the scene (beam, checks, occlusion, multipath) per
    second of the whole stage, best of ``repeats`` (benchmark helper, not a test). The benchmark's
    ray_efficiency pairs a frame with raw Embree in one run: ``flightsim.bench.rays.ray_stage_benchmark`` with
    :func:`benchmark_frame`."""
    propagate(scene, materials, front, pose, seed, settings)  # warm caches (beam rays)
    best, stats = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        _, stats = propagate(scene, materials, front, pose, seed, settings, return_stats=True)
        best = min(best, time.perf_counter() - t0)
    return {"rays_per_s": stats["rays"] / best, "seconds": best, **stats}


def benchmark_frame(caster, material_specs: Mapping[int, Mapping], seed: int, n_elements: int = 8,
                    preset: str = "landing_paper", position_m=(7.0, -3.0, 60.0),
                    settings: PropagationSettings | None = None):
    """One reference propagation frame for the ray-stage benchmark (:func:`flightsim.bench.rays.ray_stage_benchmark`).

    Parameters
    ----------
    caster : object with ``cast`` and ``occluded`` (:mod:`radar.geometry`)
    material_specs : mapping int -> dict
        The scene's materials as plain data (``Scene.material_specs()``), see :meth:`RadioMaterial.from_spec`.
    seed : int
        The scene's seed.
    n_elements : int
        Receive elements of a uniform linear array at half a wavelength along body y.
    preset : str
        Radar preset (:mod:`radar.presets`) giving carrier, power, patterns and loss.
    position_m : (3,) float, metres
        Aircraft position (level, heading north, at rest).

    Returns
    -------
    (frame, n_elements): ``frame()`` runs :func:`propagate` once and returns the rays it handed to the scene
    (beam, checks, multipath and occlusion rays).
    """
    from radar import presets

    pre = presets.get(preset)
    tx, rx = pre.budget.antenna_patterns()
    lam = SPEED_OF_LIGHT_M_S / pre.fmcw.carrier_hz
    pos = np.zeros((int(n_elements), 3))
    pos[:, 1] = (np.arange(n_elements) - 0.5 * (n_elements - 1)) * 0.5 * lam
    front = RadarFrontEnd(pre.fmcw.carrier_hz, pre.budget.tx_power_w, tx, rx, rx_positions_m=pos,
                          loss_db=pre.budget.feeder_loss_db)
    materials = {int(i): RadioMaterial.from_spec(spec, pre.fmcw.carrier_hz) for i, spec in material_specs.items()}
    pose = Pose(np.asarray(position_m, dtype=float))
    settings = settings or PropagationSettings()

    def frame() -> int:
        _, stats = propagate(caster, materials, front, pose, int(seed), settings, return_stats=True)
        return stats["rays"]

    return frame, front.n_elements


def benchmark_synthesis(n_paths: int = 10000, n_elements: int = 8, n_samples: int = 1024,
                        repeats: int = 3, *, seed: int = 0) -> dict:
    """Wall-clock times of the fast and exact synthesis and of one FFT of the same output.

    The case: landing-paper sweep (4.3 GHz, B 200 MHz, f_m 300 Hz, f_s 1 MS/s, I/Q), ``n_paths`` paths per
    element at ranges 50-150 m closing at up to 3 m/s, one ramp of ``n_samples`` samples.

    Returns
    -------
    dict
        ``fast_s``, ``exact_s``, ``fft_s`` (median of ``repeats`` after one warm-up run, s),
        ``synthesis_speedup`` (exact/fast),
        ``synthesis_vs_fft`` (fast/fft), ``max_rel_diff`` (fast vs exact, RMS-relative), and the case sizes.
    """
    rng = np.random.default_rng(seed)
    params = FMCWParams(carrier_hz=4.3e9, sweep_bandwidth_hz=200e6, modulation_hz=300.0,
                        sample_rate_hz=1e6, sampling="iq", samples_per_ramp=n_samples)
    k = n_paths * n_elements
    c = 299_792_458.0
    paths = PathSet(
        n_elements=n_elements,
        element=np.repeat(np.arange(n_elements), n_paths),
        delay_s=2.0 * rng.uniform(50.0, 150.0, k) / c,
        delay_rate=-2.0 * rng.uniform(0.0, 3.0, k) / c,
        amplitude=(rng.standard_normal(k) + 1j * rng.standard_normal(k)) * 1e-6,
    )

    def timed(fn):
        result = fn()  # warm-up: FFT plans, NUFFT set-up, caches
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            result = fn()
            times.append(time.perf_counter() - t)
        return float(np.median(times)), result

    fast_s, fast = timed(lambda: beat_signal(params, paths, method="fast"))
    exact_s, exact = timed(lambda: beat_signal(params, paths, method="exact"))
    fft_s, _ = timed(lambda: np.fft.fft(fast, axis=-1))
    rel = float(np.sqrt(np.mean(np.abs(fast - exact) ** 2) / np.mean(np.abs(exact) ** 2)))
    return {
        "n_paths": n_paths, "n_elements": n_elements, "n_samples": n_samples, "repeats": repeats,
        "fast_s": fast_s, "exact_s": exact_s, "fft_s": fft_s,
        "synthesis_speedup": exact_s / fast_s, "synthesis_vs_fft": fast_s / fft_s,
        "max_rel_diff": rel,
    }
