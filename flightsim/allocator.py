"""Keep freed memory for reuse: the frame loop's numpy temporaries without the page faults.

A radar frame allocates and frees hundreds of numpy temporaries of a few hundred kB (arrays over the
frame's ~50 000 paths). glibc's malloc hands blocks above its mmap threshold (128 kB to start with) to
the kernel and trims the top of its heap once more than twice that lies free there, so the next
frame's temporaries arrive as fresh pages, each faulted in on first touch: on the development machine
an array operation on fresh memory took 5-15 times as long as the same operation on reused memory.
:func:`keep_freed_memory` raises both thresholds (mmap for blocks above 32 MB only, trimming above
1 GB), so freed blocks stay in the heap and are reused; the process keeps its peak heap instead of
returning it between frames. It changes no result, only where memory comes from.

:func:`frame_settings` is what every entry point that runs frames applies (the runner's frame loop,
``flightsim reprocess``, the benchmark's ray, scaling and peer stages): freed memory kept, and one BLAS
thread while the frames run (restored after). The frames' matrices are small; an idle OpenBLAS thread
spins on the core another stage needs, and a product above OpenBLAS's size threshold that starts its
threads on a loaded machine made the ray stage grow faster than its rays (docs/performance.md).
"""

from __future__ import annotations

import contextlib
import ctypes
import sys
from collections.abc import Iterator

_M_TRIM_THRESHOLD = -1
_M_TOP_PAD = -2
_M_MMAP_THRESHOLD = -3
_SETTINGS = ((_M_MMAP_THRESHOLD, 32 << 20), (_M_TRIM_THRESHOLD, 1 << 30), (_M_TOP_PAD, 16 << 20))
_applied: bool | None = None


def keep_freed_memory() -> bool:
    """Tune glibc's malloc as the module docstring says (once per process); True when it applied, False
    where the C library has no ``mallopt`` (not glibc, not Linux)."""
    global _applied
    if _applied is None:
        _applied = False
        if sys.platform.startswith("linux"):
            try:
                mallopt = ctypes.CDLL(None).mallopt
            except (OSError, AttributeError):
                return False
            mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
            _applied = all(mallopt(param, value) == 1 for param, value in _SETTINGS)
    return _applied


@contextlib.contextmanager
def frame_settings() -> Iterator[None]:
    """Freed memory kept (:func:`keep_freed_memory`) and numpy's BLAS at one thread inside the block, its
    earlier limit restored after (the module docstring). Changes no result."""
    import numpy  # noqa: F401 - threadpoolctl limits only the libraries already loaded
    from threadpoolctl import threadpool_limits

    keep_freed_memory()
    blas = threadpool_limits(limits=1, user_api="blas")
    try:
        yield
    finally:
        blas.restore_original_limits()
