"""The estimator and sink registries: a new estimator or output format is one class and one register line.

A toy estimator registered here gets its column in telemetry.parquet with its unit, an RMSE in summary.json
against the truth it declares and a plot in the recording; a toy sink is handed every frame and closed at the
end, after a normal end and after Ctrl-C (SIGINT) alike. Nothing else is edited for either.
"""

from __future__ import annotations

import json
import math
import os
import signal

import numpy as np
import pytest

from flightsim import estimators, sinks
from flightsim.estimators import Estimator, Output
from flightsim.record.rerun_log import read_rrd
from flightsim.record.telemetry import read_telemetry, units
from flightsim.runner import Simulation
from flightsim.scenario import scenario_from_dict
from tests.flightsim.test_runner import hover_data

#: the toy reads the true AGL 0.25 m long: its RMSE against agl_true_m is 0.25 m, to the last digits
TOY_OFFSET_M = 0.25


class ToyAltimeter(Estimator):
    name = "toy"
    outputs = (Output("agl_toy_m", "m", "the true AGL read 0.25 m long", truth="agl_true_m", quantity="agl",
                      plot="plots/toy/agl"),)

    def measure(self, inputs):
        # it sees the earlier estimators' measurements: the array's validity, here only checked for its type
        assert isinstance(inputs.earlier["array"].row["agl_array_valid"], bool)
        return {"agl_toy_m": inputs.truth.agl_true_m + TOY_OFFSET_M}


@pytest.fixture
def toy_estimator():
    estimators.register(ToyAltimeter)
    yield ToyAltimeter
    estimators.unregister(ToyAltimeter.name)


def test_a_registered_estimator_is_written_scored_and_plotted(toy_estimator, tmp_path):
    table, summary = Simulation(scenario_from_dict(hover_data(duration_s=0.3))).run(tmp_path)
    on_disk = read_telemetry(tmp_path)
    assert on_disk.column_names[-1] == "agl_toy_m"  # after every column of the contract
    assert units(on_disk)["agl_toy_m"] == "m"
    toy = np.array(on_disk.column("agl_toy_m").to_pylist())
    truth = np.array(on_disk.column("agl_true_m").to_pylist())
    np.testing.assert_allclose(toy - truth, TOY_OFFSET_M, rtol=1e-12)
    written = json.loads((tmp_path / "summary.json").read_text())
    assert written["rmse"]["agl_toy_m"] == {"truth": "agl_true_m", "rmse": pytest.approx(TOY_OFFSET_M, rel=1e-9, abs=0),
                                            "mean_abs_error": pytest.approx(TOY_OFFSET_M, rel=1e-9, abs=0),
                                            "frames": table.num_rows}
    # an AGL estimate: the constant-altitude baseline replaces it like the built-in ones
    rrd = read_rrd(tmp_path / "recording.rrd")
    assert rrd.rows["plots/toy/agl"] == table.num_rows == summary["frames"] == 4


def test_the_registry_refuses_a_second_estimator_of_a_name_or_a_column(toy_estimator):
    with pytest.raises(ValueError, match="registered already"):
        estimators.register(ToyAltimeter)

    class Clash(Estimator):
        name = "clash"
        outputs = (Output("agl_array_m", "m"),)

    with pytest.raises(ValueError, match=r"columns \['agl_array_m'\] are declared by another estimator"):
        estimators.register(Clash)
    with pytest.raises(ValueError, match="plot: an entity path under plots/"):
        Output("x_m", "m", plot="world/x")


class ToySink(sinks.Sink):
    """Remembers the frames it is handed and how it was closed; with ``interrupt_at``, raises SIGINT in this
    process when it is handed that frame (Ctrl-C in the middle of a run)."""

    name = "toy_sink"
    seen: list = []
    closed: list = []
    interrupt_at: int | None = None

    def write(self, frame) -> None:
        type(self).seen.append(frame.index)
        if frame.index == type(self).interrupt_at:
            os.kill(os.getpid(), signal.SIGINT)

    def close(self, end):
        type(self).closed.append((end.state.end_reason, end.frames, "telemetry" in end.results))
        return len(type(self).seen)


@pytest.fixture
def toy_sink():
    ToySink.seen, ToySink.closed, ToySink.interrupt_at = [], [], None
    sinks.register(ToySink)
    yield ToySink
    sinks.unregister(ToySink.name)


def test_a_registered_sink_is_handed_every_frame_and_closed(toy_sink, tmp_path):
    assert list(sinks.SINKS)[-2:] == ["toy_sink", "summary"]  # the summary stays last
    table, _ = Simulation(scenario_from_dict(hover_data(duration_s=0.5))).run(tmp_path)
    assert toy_sink.seen == list(range(6)) == table.column("frame").to_pylist()
    assert toy_sink.closed == [("duration", 6, True)]  # after the telemetry, before the summary


def test_a_registered_sink_is_closed_after_ctrl_c_and_the_frames_before_stay_on_disk(toy_sink, tmp_path):
    toy_sink.interrupt_at = 2
    with pytest.raises(KeyboardInterrupt):
        Simulation(scenario_from_dict(hover_data(duration_s=0.5))).run(tmp_path)
    assert toy_sink.seen == [0, 1, 2]
    assert toy_sink.closed == [("interrupted", 3, True)]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["end_reason"] == "interrupted" and summary["frames"] == 3
    assert read_telemetry(tmp_path).num_rows == 3
    assert math.isfinite(summary["rmse"]["agl_array_m"]["rmse"])
