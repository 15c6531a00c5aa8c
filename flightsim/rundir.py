"""A run directory: checked before anything is built, taken with a lock for the run, and cleared of a
previous run's files only when the new run starts writing, so a run that fails to start leaves the old one
whole and two runs can never write into one directory at once."""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from flightsim.errors import UserError

LOCK_NAME = ".flightsim.lock"
#: the locks this process holds: resolved directory -> (open lock file, holders)
_HELD: dict[Path, list] = {}


def check_out_dir(out_dir, overwrite: bool) -> Path:
    """``out_dir`` as a Path when a run may write into it: absent, empty, or with ``overwrite`` (nothing is
    deleted here). A path that is a file, under a file, or a non-empty directory without ``overwrite`` is a
    one-line error naming ``--out``."""
    out = Path(out_dir)
    for parent in [out, *out.parents]:
        if parent.exists() and not parent.is_dir():
            raise UserError(f"--out {out}: {parent} exists and is not a directory")
        if parent.exists():
            break
    if out.exists() and any(p.name != LOCK_NAME for p in out.iterdir()) and not overwrite:
        raise UserError(f"--out {out}: directory is not empty (use --overwrite)")
    return out


class RunDirLock:
    """The lock of a run directory (``fcntl.flock`` on its ``.flightsim.lock``), held while a run writes. It is
    re-entrant within one process (the command line takes it before building, the run again); another
    process that tries gets a one-line error naming the holder's pid. The kernel drops it when the holder
    dies, however it dies."""

    def __init__(self, out_dir: Path):
        self.out = Path(out_dir)
        self.key = self.out.resolve()

    def acquire(self) -> RunDirLock:
        held = _HELD.get(self.key)
        if held is not None:
            held[1] += 1
            return self
        self.out.mkdir(parents=True, exist_ok=True)
        f = open(self.out / LOCK_NAME, "a+")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            pid = f.read().strip() or "another process"
            f.close()
            raise UserError(f"--out {self.out}: another run is writing into it (pid {pid})") from None
        f.seek(0)
        f.truncate()
        f.write(str(os.getpid()))
        f.flush()
        _HELD[self.key] = [f, 1]
        return self

    def release(self) -> None:
        held = _HELD.get(self.key)
        if held is None:
            return
        held[1] -= 1
        if held[1] == 0:
            del _HELD[self.key]
            (self.out / LOCK_NAME).unlink(missing_ok=True)
            held[0].close()

    def __enter__(self) -> RunDirLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


def prepare_out_dir(out_dir, overwrite: bool) -> Path:
    """``out_dir`` checked (:func:`check_out_dir`), made, and cleared of a previous run's files (those the
    registered sinks write, flightsim.sinks.run_files; nothing else) with ``overwrite``: call it with the
    directory's lock held, when the run starts writing."""
    import shutil

    from flightsim.sinks import run_files

    out = check_out_dir(out_dir, overwrite)
    if out.exists() and overwrite:
        for name in run_files():
            if (out / name).is_dir() and not (out / name).is_symlink():  # a store (if.zarr) is a directory
                shutil.rmtree(out / name)
            else:
                (out / name).unlink(missing_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    return out
