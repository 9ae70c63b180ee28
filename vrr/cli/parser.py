"""The ``vrr`` parser and :func:`main`: one module per command, this one only dispatches.

Each command module of :mod:`vrr.cli` defines ``add_parser(subparsers)``, which registers the
command and sets ``func`` on it; heavy imports (Mitsuba, the PSF engine) happen inside the
commands, so ``vrr --help`` stays fast and never imports Mitsuba. A command module that fails
to import is an error, never a command silently missing from ``vrr --help``.

Errors a user can fix (``ValueError``, ``FileNotFoundError``, ...) become one line on stderr and
exit status 2, reworded in flags (:func:`vrr.cli.options.in_flags`); no traceback. A closed
pipe on stdout (``vrr eye show ... | head``) ends the command quietly.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import sys
from collections.abc import Sequence

from vrr.cli.options import in_flags

SIGPIPE = 13  # signal.SIGPIPE, which Windows lacks

__all__ = ["COMMANDS", "build_parser", "main"]

#: The commands, in the order ``vrr --help`` lists them; each is the module ``vrr.cli.NAME``.
COMMANDS = ("eye", "render", "simulate", "sweep", "psf", "figure", "hs", "bench", "demo",
            "cache", "view")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="vrr",
        description=(
            "Vision-realistic rendering: show what one particular person sees, from their "
            "eye's wavefront (aberrometer, Hartmann-Shack spots or prescription) and a "
            "rendered colour + depth scene."
        ),
        epilog="Run 'vrr COMMAND --help' for the options of each command.",
    )
    from vrr import __version__

    parser.add_argument("--version", action="version", version=f"vrr {__version__}")
    subparsers = parser.add_subparsers(title="commands", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"vrr.cli.{name}").add_parser(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help()
        return 0
    try:
        result = func(args)
    except (ValueError, FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        message = in_flags(str(exc), getattr(args, "command_parser", None))
        print(f"vrr: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("vrr: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return _pipe_closed()
    try:
        sys.stdout.flush()  # a reader that went away (`| head`) shows here at the latest
    except BrokenPipeError:
        return _pipe_closed()
    return int(result or 0)


def _pipe_closed() -> int:
    """The reader of stdout went away (``vrr eye show ... | head``): stop quietly.

    Python would report the unflushed rest at exit; stdout goes to /dev/null first. The
    status is a SIGPIPE death's, as for any Unix tool in a pipe.
    """
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    return 128 + SIGPIPE
