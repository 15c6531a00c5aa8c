"""The bench's peer stage: null and "not installed" without Sionna RT; with it, a finite ratio and the same
ground reflection delay from both solvers (the two scenes are one)."""

import math
import sys

import numpy as np
import pytest

from flightsim import bench
from flightsim.bench import peer as bench_peer
from radar.constants import SPEED_OF_LIGHT_M_S


def test_stage_without_sionna_reports_null_and_not_installed(monkeypatch):
    monkeypatch.setitem(sys.modules, "sionna", None)  # `import sionna.rt` now raises ImportError
    monkeypatch.setitem(sys.modules, "sionna.rt", None)
    assert bench_peer.sionna_version() is None
    assert bench_peer.peer_stage(quick=True) == {"sionna_ratio": None, "sionna": "not installed"}
    goal = next(g for g in bench.GOALS if g.key == "sionna_ratio")
    assert goal.check(None) is None  # printed as not measured, not as a failure
    result = {"quick": True, "cores": 1, "versions": {}, "stages": {}, "sionna_ratio": None,
              "sionna": "not installed", "goals": [{"key": "sionna_ratio", "goal": ">= 1", "value": None,
                                                     "pass": None}]}
    assert "not measured" in bench.format_report(result).splitlines()[-1]


def test_ours_finds_the_ground_reflection_at_twice_the_height():
    # the peer scene on our side alone: element 0's LOS ground reflection lies 2 h / c away to well within
    # a nanosecond (the element sits a few centimetres off the transmitter); the building is in the paths
    solve, pos, scene = bench_peer.our_solver(256)
    paths, stats = solve()
    delays = bench_peer.our_ground_delays(paths, scene)
    assert pos.shape == (8, 3) and np.all(np.isfinite(delays))
    assert delays[0] == pytest.approx(2 * bench_peer.HEIGHT_M / SPEED_OF_LIGHT_M_S, abs=1e-11)
    assert np.any(paths.object_id == scene.object_id("building"))
    assert stats["rays"] > 256


@pytest.mark.slow  # a child process compiles and runs Dr.Jit kernels: about 10 s
def test_sionna_ratio_and_same_ground_delay():
    pytest.importorskip("sionna.rt")
    r = bench_peer.peer_stage(quick=True)
    assert r["sionna"] == r["peer_versions"]["sionna-rt"]
    assert math.isfinite(r["sionna_ratio"]) and r["sionna_ratio"] > 0
    assert r["peer_elements"] == 8 and r["peer_element_offset_m"] < 1e-6  # the same 4 x 2 grid
    assert r["peer_ours_paths"] > 0 and r["peer_sionna_paths"] > 0
    # element 0's reflection off the ground below: the same delay from both solvers, within 1 ns
    assert abs(r["peer_ground_delay_ours_s"] - r["peer_ground_delay_sionna_s"]) < 1e-9
    assert r["peer_ground_delay_diff_s"] < 1e-9
