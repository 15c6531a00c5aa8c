"""flightsim.allocator: freed memory kept for reuse (glibc), a no-op elsewhere."""

import sys

import numpy as np
import pytest

from flightsim.allocator import keep_freed_memory


def test_keep_freed_memory_applies_once_and_changes_no_result():
    before = np.fft.rfft(np.arange(300_000, dtype=float) % 7.0)
    applied = keep_freed_memory()
    if sys.platform.startswith("linux"):
        import ctypes

        if hasattr(ctypes.CDLL(None), "mallopt"):
            assert applied is True
    assert keep_freed_memory() is applied  # once per process, the same answer
    np.testing.assert_array_equal(np.fft.rfft(np.arange(300_000, dtype=float) % 7.0), before)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc only")
def test_large_temporaries_come_back_from_the_heap():
    # with the thresholds raised, a freed 1 MB block is handed out again: the same address the next time
    import ctypes

    if not hasattr(ctypes.CDLL(None), "mallopt"):
        pytest.skip("no mallopt in this C library")
    keep_freed_memory()
    addresses = set()
    for _ in range(5):
        a = np.empty(1 << 17)  # 1 MiB, above glibc's initial 128 kB mmap threshold
        addresses.add(a.ctypes.data)
        del a
    assert len(addresses) == 1


def test_frame_settings_limit_blas_to_one_thread_and_restore_it():
    from threadpoolctl import threadpool_info

    from flightsim.allocator import frame_settings

    def blas_threads():
        return [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]

    before = blas_threads()
    with frame_settings():
        assert all(n == 1 for n in blas_threads())

    @frame_settings()
    def inside():
        return blas_threads()

    assert all(n == 1 for n in inside())
    assert blas_threads() == before


def test_every_entry_point_that_runs_frames_applies_the_frame_settings():
    # the runner's frame loop, reprocess and the benchmark's ray, scaling and peer stages
    import inspect

    from flightsim import runner
    from flightsim.bench import peer, scaling, stages
    from flightsim.record import reprocess

    for func in (runner.Simulation.frames, reprocess.reprocess, stages.rays, scaling.scaling_tables, peer.peer_stage):
        src = inspect.getsource(func)
        assert "frame_settings()" in src, func.__qualname__
