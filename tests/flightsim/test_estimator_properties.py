"""Property-based test of the registered estimators: whatever finite IF cube the receiver hands the frame
pipeline (silence, a constant, tones from 1e-30 to 1e30, spikes, noise), every estimate in the telemetry row is
finite, or NaN with its ``_valid`` flag False, never inf and never an exception."""

from __future__ import annotations

import math
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import flightsim.pipeline as pipeline_module
from flightsim.pipeline import FramePipeline
from flightsim.runner import Simulation
from flightsim.scenario import scenario_from_dict
from tests.flightsim.test_runner import hover_data
from tests.radar.test_properties import signals

#: estimate column -> the flag that says it is valid (docs/conventions.md, "Invalid values")
VALID_FLAG = {
    "agl_single_m": "agl_single_valid", "vz_single_mps": "vz_single_valid",
    "agl_array_m": "agl_array_valid", "vz_array_mps": "vz_array_valid",
    "agl_single_track_m": "single_track_valid", "vz_single_track_mps": "single_track_valid",
    "agl_array_track_m": "array_track_valid", "vz_array_track_mps": "array_track_valid",
    "obstacle_range_m": "obstacle_valid", "obstacle_azimuth_deg": "obstacle_valid",
    "obstacle_elevation_deg": "obstacle_valid", "obstacle_height_m": "obstacle_valid",
}
#: columns NaN alone marks invalid (no flag of their own)
NAN_ALONE = {"agl_slant_corrected_m", "ground_slope_deg", "snr_db", "vz_single_triangles_mps"}


@pytest.fixture(scope="module")
def frame_call():
    """One frame's FramePipeline and the arguments it was called with, every estimator on (obstacles,
    inclination, the trackers, the SNR reference)."""
    data = hover_data(duration_s=0.05)
    data["processing"].update(obstacles=True, inclination=True, snr_reference=True)
    sim = Simulation(scenario_from_dict(data), pipeline=False)
    calls = []
    real = FramePipeline.frame

    def spy(self, *args):
        frame = real(self, *args)
        calls.append((self, args, frame.beat))
        return frame

    with mock.patch.object(FramePipeline, "frame", spy):
        frames = list(sim.frames(0.0))
    assert len(frames) == 1 and {"obstacles", "inclination", "snr_reference"} <= {
        e.name for e in calls[0][0].estimators}
    return calls[0]


@settings(max_examples=15, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_any_finite_if_cube_gives_finite_estimates_or_invalid_flags(frame_call, data):
    pipe, args, beat = frame_call
    x = data.draw(signals(beat.shape, complex_=np.iscomplexobj(beat)))
    with mock.patch.object(pipeline_module, "receive", lambda *a, **kw: x):
        row = pipe.frame(*args).estimates
    for name, value in row.items():
        if isinstance(value, bool | np.bool_) or value is None:
            continue
        values = np.atleast_1d(np.asarray(value, dtype=float))
        assert not np.any(np.isinf(values)), (name, value)
        if name in VALID_FLAG:
            assert bool(row[VALID_FLAG[name]]) == bool(np.all(np.isfinite(values))) or (
                not row[VALID_FLAG[name]] and np.all(np.isnan(values))), (name, value, row[VALID_FLAG[name]])
            if row[VALID_FLAG[name]]:
                assert np.all(np.isfinite(values)), (name, value)
        elif name not in NAN_ALONE and not name.endswith("_true_m") and name != "ground_slope_true_deg":
            assert np.all(np.isfinite(values)), (name, value)
    assert math.isfinite(row["sim_time_s"]) and row["frame"] == args[0]
