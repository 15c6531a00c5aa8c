"""The pipelined frame loop's ray-stage worker: the next frame's paths, computed beside this frame's processing.

:meth:`flightsim.runner.Simulation.frames` hands each frame's state to a worker running its ray stage
(:class:`flightsim.pipeline.RayStage`) as the frame falls due and takes the paths back when it processes the
frame. Two workers share one interface (``submit(state)``
returns a handle whose ``result()`` is ``(paths, report)``; ``close()``):

- ``"process"``: a child forked from the simulation once its scene is built. It owns a copy of
  everything the ray stage reads (scene, materials, antennas) and sends the paths back: the pickle's
  structure through a pipe, the arrays' bytes (a few MB a frame) in a memory file whose descriptor it
  hands over, which the parent maps. The files are recycled: once none of a frame's arrays is alive in
  the parent, its file goes back to the child for a later frame (a frame kept by the caller keeps its
  file), so neither side pays for fresh pages every frame. Two threads of one Python process overlap
  poorly on a machine with few cores: both stages are hundreds of short numpy calls, and side by side in
  one process each took 1.7-2 times its time alone on the development machine (more CPU, not only
  waiting), while in two processes each kept its own. Linux only (a forked child of a process with a
  built Embree scene), and not inside a daemonic process (a Dask worker may not have children).
- ``"thread"``: a worker thread; everywhere else.

``report`` is what the ray stage's probe (a benchmark's hook, normally None) returned in the worker right
after the frame's ray stage, so a timing taken inside a child reaches the parent.
"""

from __future__ import annotations

import collections
import mmap
import multiprocessing
import os
import pickle
import signal
import sys
import warnings
import weakref
from concurrent.futures import ThreadPoolExecutor
from multiprocessing.reduction import recv_handle, send_handle

import numpy as np

_KINDS = ("auto", "process", "thread")
_default_kind = "auto"


def set_worker_kind(kind: str) -> str:
    """Choose the ray-stage worker of pipelined frame loops started from now on: ``"process"``,
    ``"thread"`` or ``"auto"`` (a process where :func:`process_available`, else a thread). Returns the
    previous choice."""
    global _default_kind
    if kind not in _KINDS:
        raise ValueError(f"kind: must be one of {', '.join(_KINDS)}, got {kind!r}")
    previous, _default_kind = _default_kind, kind
    return previous


def process_available() -> bool:
    """Whether this process can fork a ray-stage child: Linux with the fork start method and memory files,
    and not itself a daemonic process (which may not have children)."""
    return (sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods()
            and hasattr(os, "memfd_create") and not multiprocessing.current_process().daemon)


def worker_kind() -> str:
    """The kind of worker :func:`start` gives now."""
    if _default_kind == "auto":
        return "process" if process_available() else "thread"
    if _default_kind == "process" and not process_available():
        return "thread"
    return _default_kind


class _ThreadStage:
    kind = "thread"

    def __init__(self, stage):
        self._stage = stage
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="ray-stage")

    def submit(self, state):
        return self._pool.submit(self._stage, state)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class _Handle:
    def __init__(self, stage: _ProcessStage, seq: int):
        self._stage, self._seq = stage, seq

    def result(self):
        return self._stage._result(self._seq)


def _child(conn, parent_end, stage) -> None:
    """The forked child: one ray stage per state received, in order, until None or the pipe closes.

    The fork gave it a copy of the parent's end of the pipe too: closed first, so that the pipe reaches its
    end when the parent's own copy goes (a parent killed or crashed), and the child ends with it instead of
    waiting for a state forever. It ignores SIGINT and SIGTERM: the frame loop ends it."""
    parent_end.close()
    # Ctrl-C and SIGTERM reach the whole process group: the run ends in the parent, which then tells the child
    # (or dies, and the pipe closes); the child ignores both instead of dying with a traceback mid-frame
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    buffers = _ChildBuffers()
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        seq, state, freed = msg
        buffers.release(freed)
        try:
            paths, report = stage(state)
            reply = (seq, True, paths, report)
        except Exception as err:  # handed to the parent, which raises it where it takes the frame
            try:
                pickle.dumps(err)
            except Exception:
                err = RuntimeError(f"{type(err).__name__}: {err}")
            reply = (seq, False, err, None)
        try:
            _send_reply(conn, reply, buffers)
        except (BrokenPipeError, OSError):
            return


_ALIGN = 64
_PAGE = mmap.PAGESIZE
_SPARE = 3  # free memory files the child keeps for reuse; any beyond are closed


class _ChildBuffers:
    """The child's memory files. A new file's pages cost the kernel several times the writing itself (a frame
    near the ground holds tens of MB of paths), so a file comes back for reuse once the parent has dropped every
    array of the reply it held; the parent keeps its own mapping of each file, so reading a reused one faults no
    pages either."""

    def __init__(self):
        self._files: dict[int, tuple[int, mmap.mmap]] = {}  # id -> (descriptor, mapping); busy or free
        self._free: list[int] = []
        self._next = 0
        self.dropped: list[int] = []  # files closed here, to be dropped by the parent with the next reply

    def release(self, ids) -> None:
        self._free.extend(i for i in ids if i in self._files)

    def take(self, size: int) -> tuple[int, mmap.mmap, int | None]:
        """A file of at least ``size`` bytes: (id, mapping, descriptor if new else None)."""
        fits = [i for i in self._free if len(self._files[i][1]) >= size]
        i = min(fits, key=lambda j: len(self._files[j][1])) if fits else None
        if i is not None:
            self._free.remove(i)
        while len(self._free) > (_SPARE if i is not None else _SPARE - 1):
            self._close(self._free.pop(0))  # the oldest spare (often outgrown as the paths grow)
        if i is not None:
            return i, self._files[i][1], None
        # an eighth to spare: the paths grow from frame to frame (a landing's by ~0.3% a frame), and a file
        # that a kept frame holds keeps its spare room too
        n = max(size + size // 8, 1 << 16)
        n = -(-n // _PAGE) * _PAGE
        fd = os.memfd_create("flightsim-paths", os.MFD_CLOEXEC)
        os.ftruncate(fd, n)
        i, self._next = self._next, self._next + 1
        self._files[i] = (fd, mmap.mmap(fd, n))
        return i, self._files[i][1], fd

    def _close(self, i: int) -> None:
        fd, mm = self._files.pop(i)
        mm.close()
        os.close(fd)
        self.dropped.append(i)


def _send_reply(conn, reply, buffers: _ChildBuffers) -> None:
    """Send ``reply`` with its arrays' bytes in a memory file (written once, here; its descriptor handed
    over the first time) rather than through the pipe (copied through the kernel and again out of the
    pickle, on the parent's time: a large share of a frame near the ground, flightsim bench's frame stage)."""
    pickled: list = []
    meta = pickle.dumps(reply, protocol=5, buffer_callback=pickled.append)
    raws = [b.raw() for b in pickled]
    layout, offset = [], 0
    for raw in raws:
        layout.append((offset, raw.nbytes))
        offset += -(-raw.nbytes // _ALIGN) * _ALIGN
    i = fd = None
    if raws:
        i, mm, fd = buffers.take(offset)
        for (start, n), raw in zip(layout, raws, strict=True):
            mm[start:start + n] = raw
    dropped, buffers.dropped = buffers.dropped, []
    conn.send((meta, layout, i, fd is not None, dropped))
    if fd is not None:
        send_handle(conn, fd, 0)


class _ProcessStage:
    kind = "process"
    #: how long a result may take before the child is checked for life, s (a frame takes well under this)
    poll_s = 1.0

    def __init__(self, stage):
        ctx = multiprocessing.get_context("fork")
        self._conn, child_end = ctx.Pipe(duplex=True)
        self._proc = ctx.Process(target=_child, args=(child_end, self._conn, stage), name="flightsim-ray-stage",
                                 daemon=True)
        with warnings.catch_warnings():
            # Python 3.12+ warns at any fork of a process with threads (BLAS's, Rerun's): the child runs the
            # ray stage alone (numpy, Embree) and touches nothing those threads hold
            warnings.filterwarnings("ignore", message=r".*use of fork\(\) may lead to deadlocks",
                                    category=DeprecationWarning)
            self._proc.start()
        child_end.close()
        self._next = 0
        self._done: dict[int, tuple] = {}
        self._maps: dict[int, mmap.mmap] = {}  # the child's memory files, mapped here once each
        # files none of whose arrays are alive here any more, for the child (a deque: the finalizers that fill
        # it run in whichever thread drops a frame's last array, and none of them may be lost)
        self._freed: collections.deque[int] = collections.deque()
        #: memory files the child created (the rest of its replies reused one)
        self.files_created = 0

    def submit(self, state):
        seq, self._next = self._next, self._next + 1
        freed = [self._freed.popleft() for _ in range(len(self._freed))]
        try:
            self._conn.send((seq, state, freed))
        except OSError:  # a broken or reset pipe: the child is gone
            raise self._gone(seq) from None
        return _Handle(self, seq)

    def _gone(self, seq: int) -> RuntimeError:
        self._proc.join(timeout=1.0)
        return RuntimeError(f"ray stage: its worker process ended (exit code {self._proc.exitcode}) before "
                            f"sending frame {seq}'s paths")

    def _result(self, seq: int):
        while seq not in self._done:
            try:
                while not self._conn.poll(self.poll_s):
                    if not self._proc.is_alive():
                        raise self._gone(seq)
                got, ok, payload, report = self._recv_reply()
            except (EOFError, OSError):  # closed or reset by a child that ended
                raise self._gone(seq) from None
            self._done[got] = (ok, payload, report)
        ok, payload, report = self._done.pop(seq)
        if not ok:
            raise payload
        return payload, report

    def _recv_reply(self):
        """The reply of :func:`_send_reply`: its arrays are views of the memory file's mapping here. Once
        the last of them is gone, the file goes back to the child with the next state it is sent."""
        meta, layout, i, new, dropped = self._conn.recv()
        for j in dropped:
            self._maps.pop(j, None)  # no array of it is left (it was freed before the child closed it)
        if i is None:
            return pickle.loads(meta, buffers=[])
        if new:
            fd = recv_handle(self._conn)
            try:
                self._maps[i] = mmap.mmap(fd, os.fstat(fd).st_size)
            finally:
                os.close(fd)
            self.files_created += 1
        whole = np.frombuffer(self._maps[i], dtype=np.uint8)  # the base of every array of this reply
        weakref.finalize(whole, self._freed.append, i)
        return pickle.loads(meta, buffers=[whole[start:start + n] for start, n in layout])

    def close(self) -> None:
        try:
            self._conn.send(None)
        except (BrokenPipeError, OSError):
            pass
        self._proc.join(timeout=5.0)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(timeout=5.0)
        self._conn.close()
        self._maps.clear()  # a mapping whose arrays are still held lives on with them


def start(stage, kind: str | None = None):
    """A worker running ``stage`` (a callable state -> (paths, report), the simulation's RayStage) for each
    state submitted (:func:`worker_kind` unless ``kind`` is given)."""
    kind = worker_kind() if kind is None else kind
    return _ProcessStage(stage) if kind == "process" else _ThreadStage(stage)
