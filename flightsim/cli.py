"""The ``flightsim`` command line: sub-commands live in :mod:`flightsim.commands`, one module each."""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys
import warnings

import flightsim.commands
from flightsim.errors import Terminated, UserError


def _command_modules():
    for info in sorted(pkgutil.iter_modules(flightsim.commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        yield importlib.import_module(f"flightsim.commands.{info.name}")


def build_parser() -> argparse.ArgumentParser:
    from flightsim import __version__

    parser = argparse.ArgumentParser(
        prog="flightsim",
        description="Flight scenarios for FM-CW radar altimeters with antenna arrays, on Earth and Mars.",
    )
    parser.add_argument("--version", action="version", version=f"flightsim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in _command_modules():
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def _user_error_types() -> tuple[type[BaseException], ...]:
    from radar.errors import ConfigError
    from terrain.errors import TerrainError

    types: list[type[BaseException]] = [UserError, ConfigError, TerrainError]
    try:
        from pydantic import ValidationError

        types.append(ValidationError)
    except ImportError:  # pragma: no cover - pydantic is a dependency
        pass
    return tuple(types)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():  # a warning is one line too, restored on return
            warnings.showwarning = lambda message, *rest, **kw: print(
                f"flightsim {args.command}: warning: {message}", file=sys.stderr)
            rc = int(args._run(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's last flush
        return rc
    except BrokenPipeError:
        # the reader went away (``flightsim schema | head``): stop quietly, and point stdout at nothing so that
        # the interpreter's own flush at exit does not report it again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, as a command killed by the signal
    except _user_error_types() as err:
        message = " ".join(str(err).split())
        print(f"flightsim {args.command}: error: {message}", file=sys.stderr)
        return 2
    except OSError as err:  # the machine's refusal (a full disk, a removed directory): the file and the reason
        where = f"{err.filename}: " if err.filename else ""
        print(f"flightsim {args.command}: error: {where}{err.strerror or err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"flightsim {args.command}: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print(f"flightsim {args.command}: terminated (SIGTERM)", file=sys.stderr)
        return 143


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
