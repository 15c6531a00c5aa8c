"""The pipelined frame loop's ray-stage worker (flightsim.raystage): a forked child's failures reach the
parent as clear errors, and no child outlives the frame loop. (That its paths are the serial loop's bit
for bit is tests/flightsim/test_runner.py::test_pipelined_frame_loop_gives_the_serial_telemetry_bit_for_bit.)
"""

from __future__ import annotations

import multiprocessing
import os

import numpy as np
import pytest

from flightsim import raystage
from flightsim.pipeline import Probes
from flightsim.runner import Simulation
from flightsim.scenario import scenario_from_dict
from radar.errors import ConfigError
from tests.flightsim.test_runner import hover_data

pytestmark = pytest.mark.skipif(not raystage.process_available(), reason="no fork here: the loop uses a thread")


@pytest.fixture
def process_worker():
    before = raystage.set_worker_kind("process")
    yield
    raystage.set_worker_kind(before)


def _sim(wrap=None):
    """The hover, pipelined; ``wrap(stage, state)`` runs in place of the ray stage ``stage`` (in the worker)."""
    probes = Probes(ray_stage=None if wrap is None else lambda stage: lambda state: wrap(stage, state))
    return Simulation(scenario_from_dict(hover_data(duration_s=2.0)), pipeline=True, probes=probes)


def test_an_error_in_the_worker_process_is_raised_where_the_frame_is_taken(process_worker):
    calls = []

    def failing(stage, state):
        calls.append(state.time_s)
        if state.time_s > 0.25:
            raise ConfigError("materials: no RadioMaterial for material id 7 hit by the beam")
        return stage(state)

    sim = _sim(failing)
    frames = []
    with pytest.raises(ConfigError, match=r"^materials: no RadioMaterial for material id 7"):
        for f in sim.frames():
            frames.append(f)
    assert sim.ray_stage_worker == "process"
    assert len(frames) >= 2  # the frames before the failing one were processed
    assert calls == []  # the stage ran in the child, not here
    assert not multiprocessing.active_children()


def test_a_worker_process_that_dies_is_a_clear_error_not_a_hang(process_worker):
    def dying(stage, state):
        os._exit(3)

    sim = _sim(dying)
    with pytest.raises(RuntimeError, match=r"ray stage: its worker process .*exit code 3"):
        for _ in sim.frames():
            pass
    assert not multiprocessing.active_children()


def test_the_worker_process_ends_with_the_loop_and_an_abandoned_loop(process_worker):
    sim = _sim()
    n = sum(1 for _ in sim.frames())
    assert n >= 5 and sim.ray_stage_worker == "process"
    assert not multiprocessing.active_children()
    frames = sim.frames()
    next(frames)
    assert len(multiprocessing.active_children()) == 1
    frames.close()  # a caller that stops early
    assert not multiprocessing.active_children()


def test_worker_kinds():
    before = raystage.set_worker_kind("thread")
    try:
        assert raystage.worker_kind() == "thread"
        sim = _sim()
        assert sum(1 for _ in sim.frames()) >= 5 and sim.ray_stage_worker == "thread"
    finally:
        raystage.set_worker_kind(before)
    with pytest.raises(ValueError, match="^kind: must be one of auto, process, thread"):
        raystage.set_worker_kind("fibre")


def test_memory_files_are_reused_only_once_no_array_of_theirs_is_left(process_worker, monkeypatch):
    """The child writes each frame's arrays into a memory file that comes back for reuse once the loop holds
    none of that frame's arrays. Every third frame is kept here and the rest dropped: the kept frames'
    paths must stay the serial loop's bit for bit while the dropped frames' files are written again."""
    stages = []
    real_start = raystage.start

    def start(stage, kind=None):
        stages.append(real_start(stage, kind))
        return stages[-1]

    monkeypatch.setattr(raystage, "start", start)
    kept = []
    n = 0
    for f in _sim().frames():
        if n % 3 == 0:
            kept.append(f)
        n += 1
    assert n >= 15 and stages[0].kind == "process"
    # files came back: far fewer than one a frame (those the kept frames hold, and a few in rotation)
    assert stages[0].files_created <= len(kept) + 4 < n
    serial = list(Simulation(scenario_from_dict(hover_data(duration_s=2.0)), pipeline=False).frames())
    assert len(serial) == n
    for f in kept:
        s = serial[f.index].paths
        for name in ("element", "delay_s", "delay_rate", "amplitude", "point", "direction", "object_id"):
            assert np.array_equal(getattr(f.paths, name), getattr(s, name)), (f.index, name)
