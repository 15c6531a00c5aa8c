"""A real .rrd written by the recorder and read back with rerun.chunk.RrdReader."""

import numpy as np

from flightsim.record.rerun_log import ENTITY_PATHS, FrameLog, RerunRecorder, read_rrd

SCALAR_SERIES = {"plots/agl/true": "agl_true_m", "plots/vz/true": "vz_true_mps", "plots/snr_db": "snr_db"}


def test_recording_reads_back_with_contract_paths_and_frame_count(tmp_path):
    rrd = tmp_path / "recording.rrd"
    n = 70  # more than one scalar batch
    with RerunRecorder(rrd, recording_id="test", series=SCALAR_SERIES, scalar_batch=32) as rec:
        v = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0]], float)
        rec.log_mesh("terrain", v, np.array([[0, 1, 2]]))
        rec.log_mesh("buildings", v + [0, 0, 5], np.array([[0, 1, 2]]))
        rec.log_array(np.zeros((4, 3)))
        for i in range(n):
            rec.log_frame(
                FrameLog(
                    frame=i,
                    sim_time_s=0.05 * i,
                    position_m=np.array([0.0, 0.0, 100.0 - i]),
                    rotation_body_to_scene=np.diag([1.0, -1.0, -1.0]),
                    scalars={"agl_true_m": 100.0 - i, "snr_db": 20.0},
                    rays_los=np.zeros((3, 2, 3)),
                    rays_nlos=np.zeros((2, 3, 3)),
                    hits=np.zeros((3, 3)),
                    beat_spectrum_db=np.linspace(-60, 0, 64),
                    range_time_row=np.zeros(64),
                    events=[("INFO", "touchdown")] if i == n - 1 else (),
                )
            )
    s = read_rrd(rrd)
    assert s.frames == n
    assert set(s.timelines) >= {"frame", "sim_time"}
    for key in ("terrain", "buildings", "aircraft", "rx_array", "trail", "rays_los", "rays_nlos", "hits",
                "beat_spectrum", "range_time", "events"):
        assert ENTITY_PATHS[key] in s.entity_paths, key
    for path in SCALAR_SERIES:
        assert s.rows[path] == n, path
    assert s.rows["world/aircraft"] == n
    assert s.rows["world/terrain"] == 1
