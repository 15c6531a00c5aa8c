"""The benchmarks' clocks: the median of timed runs after a warm-up, and wrappers that time a caster's rays or a
NUFFT plan's transforms while they are switched on."""

from __future__ import annotations

import statistics
import threading
import time
from collections.abc import Callable


def median_time(func: Callable[[], object], repeats: int, warmup: int = 1) -> float:
    """Median wall time of ``func()`` over ``repeats`` runs after ``warmup`` runs, s."""
    for _ in range(warmup):
        func()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


class Clock:
    """Seconds spent in the calls timed through it while ``active``, in all threads (under a lock: the
    pipelined loop and the synthesis's transforms run on several) and in the calling thread alone."""

    def __init__(self, active: bool = False):
        self.seconds = 0.0
        self.active = active
        self._local = threading.local()  # this thread's share of ``seconds``
        self._lock = threading.Lock()

    @property
    def thread_seconds(self) -> float:
        """The seconds timed in the calling thread."""
        return getattr(self._local, "seconds", 0.0)

    def timed(self, func, *args, **kwargs):
        if not self.active:
            return func(*args, **kwargs)
        t0 = time.perf_counter()
        try:
            return func(*args, **kwargs)
        finally:
            dt = time.perf_counter() - t0
            with self._lock:
                self.seconds += dt
            self._local.seconds = self.thread_seconds + dt


class TimedCaster(Clock):
    """The ray protocol (cast, occluded) of a caster, timing every call while ``active``; anything else is
    the caster's own."""

    def __init__(self, caster, active: bool = True):
        super().__init__(active)
        self._caster = caster

    def __getattr__(self, name):
        return getattr(self._caster, name)

    def cast(self, origins, directions, *args, **kwargs):
        return self.timed(self._caster.cast, origins, directions, *args, **kwargs)

    def occluded(self, origins, targets):
        return self.timed(self._caster.occluded, origins, targets)


class TimedPlan:
    """A NUFFT plan of the synthesis (``setpts``, ``execute``), adding the wall time of both to ``clock``
    while it is active."""

    def __init__(self, plan, clock: Clock):
        self._plan, self._clock = plan, clock

    def setpts(self, *args, **kwargs):
        return self._clock.timed(self._plan.setpts, *args, **kwargs)

    def execute(self, *args, **kwargs):
        return self._clock.timed(self._plan.execute, *args, **kwargs)
