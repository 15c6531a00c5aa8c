"""``flightsim bench --quick --json`` runs every stage and reports finite figures (no speed is asserted).

A minute of work: with the slow runs. CI runs the installed command's ``bench --quick --json`` from outside the
checkout (tests/test_installed.py, a step of its own in .ci/run) through :func:`check_quick_bench`."""

import json
import math
import os

import pytest

from flightsim.cli import main


@pytest.mark.slow
def test_bench_quick_json_keys_are_finite(capsys):
    assert main(["bench", "--quick", "--json"]) == 0
    check_quick_bench(json.loads(capsys.readouterr().out))


def check_quick_bench(result: dict) -> None:
    """Every stage of a quick bench ran and every figure it reports is finite and consistent."""
    assert result["cores"] >= 1 and result["versions"]["numpy"]
    failed = {k: v for k, v in result["stages"].items() if v["status"] != "ok"}
    assert not failed, failed
    for key in ("synthesis_speedup", "synthesis_vs_fft", "telemetry_per_frame_s", "rerun_per_frame_s",
                "fdm_steps_per_s", "music_s", "esprit_s", "sweep_scaling",
                "ray_efficiency", "raw_embree_rays_per_s", "propagation_rays_per_s", "heightfield_city_load_s",
                "frame_s", "frame_ray_s", "frame_truth_ray_s", "frame_over_rays", "realtime_factor",
                "frame_ray_stage_s", "frame_over_ray_stage", "frame_cpu_s", "frame_cores_used", "frame_cpu_over_rays",
                "frame_transforms_s", "frame_transforms_over_rays",
                "fft_detection_s", "range_cube_s", "beam_sweep_s", "mapping_s", "ray_scaling_4k_64k",
                "landing_throughput"):
        assert math.isfinite(result[key]) and result[key] > 0, key
    # the frame's ray casting holds the truth rays (nearest_in_beam_m's 1 089 and more) beside propagation's
    assert result["frame_truth_ray_s"] < result["frame_ray_s"] < result["frame_s"]
    # the ray stage (propagation) holds propagation's rays; pipelined, it runs beside the rest of the frame,
    # so it may take longer than the frame's wall time
    assert result["frame_ray_s"] - result["frame_truth_ray_s"] < result["frame_ray_stage_s"]
    # the synthesis's transforms are part of the frame's CPU
    assert result["frame_transforms_s"] < result["frame_cpu_s"]
    # CPU on all threads over the wall time: never more cores than the machine has
    assert result["frame_cores_used"] <= len(os.sched_getaffinity(0)) + 0.05
    assert result["frame_count"] == 5 and result["frame_pipelined"] == (len(os.sched_getaffinity(0)) >= 2)
    assert result["frame_beam_rays"] == 4096 and result["frame_elements"] == 10
    assert {g["key"] for g in result["goals"]} >= {"ray_efficiency", "synthesis_speedup", "realtime_factor"}
