"""A run directory: made ready for a run before anything is built, so a bad ``--out`` fails at once."""

from __future__ import annotations

from pathlib import Path

from flightsim.errors import UserError


def prepare_out_dir(out_dir, overwrite: bool) -> Path:
    """``out_dir`` made (with its parents) or, when it holds files, cleared of a previous run's with
    ``overwrite``: the files the registered sinks write (flightsim.sinks.run_files), nothing else. A path that is a
    file, or a non-empty directory without ``overwrite``, is a one-line error naming ``--out``."""
    from flightsim.sinks import run_files

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a directory")
    if out.exists() and any(out.iterdir()):
        if not overwrite:
            raise UserError(f"--out {out}: directory is not empty (use --overwrite)")
        for name in run_files():
            (out / name).unlink(missing_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    return out
