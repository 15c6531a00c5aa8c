"""summary.json's ``invalid_fraction``: each scored estimate's share of frames without a value."""

import math

import pyarrow as pa
import pytest

from flightsim.estimators.base import Output
from flightsim.expect import invalid_fraction


def test_share_of_frames_without_a_value_per_scored_column():
    table = pa.table({
        "agl_single_m": [10.0, None, float("nan"), 9.0],
        "vz_single_triangles_mps": pa.array([[1.0, None], [None, None], None, [2.0, 3.0]], pa.list_(pa.float64())),
        "snr_db": [None, None, None, None],
        "agl_true_m": [10.0, 10.0, 10.0, 10.0],
    })
    outputs = [Output("agl_single_m", "m", truth="agl_true_m"),
               Output("vz_single_triangles_mps", "m/s", truth="vz_true_mps"),
               Output("snr_db", "dB")]  # not scored: no truth, no entry
    got = invalid_fraction(table, outputs)
    assert got == {"agl_single_m": pytest.approx(0.5, rel=0, abs=1e-12),
                   "vz_single_triangles_mps": pytest.approx(0.5, rel=0, abs=1e-12)}
    empty = invalid_fraction(table.slice(0, 0), outputs)
    assert empty == {"agl_single_m": None, "vz_single_triangles_mps": None}
    assert not any(isinstance(v, float) and math.isnan(v) for v in got.values())
