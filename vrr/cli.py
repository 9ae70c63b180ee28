"""The ``vrr`` command line.

Each subcommand lives next to the code it drives, in a module that defines
``add_parser(subparsers)`` (which registers the subcommand and sets ``func`` on it). This
module only dispatches, so that ``vrr --help`` stays fast and never imports Mitsuba.

Errors a user can fix (``ValueError``, ``FileNotFoundError``) become one line on stderr and
exit status 2; no traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

# Subcommand modules, in the order `vrr --help` lists them. A module that is not present
# (a feature not yet built) is skipped rather than breaking the whole CLI.
COMMAND_MODULES = (
    "vrr.optics.cli",  # vrr eye ...
    "vrr.render.cli",  # vrr render ...
    "vrr.simulate.cli",  # vrr simulate ...
    "vrr.shack_hartmann.cli",  # vrr hs ...
    "vrr.bench.cli",  # vrr bench ...
    "vrr.demo",  # vrr demo (the main job)
)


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
    for module_name in COMMAND_MODULES:
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name is not None and module_name.startswith(exc.name):
                continue
            raise
        module.add_parser(subparsers)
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
        print(f"vrr: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("vrr: interrupted", file=sys.stderr)
        return 130
    return int(result or 0)
