"""The benchmarks' ``--repeat R``: how many timed runs of each path, the fastest kept."""

from __future__ import annotations

import argparse

from vrr.checks import integer

__all__ = ["add_repeat", "repeat_count"]


def add_repeat(parser: argparse.ArgumentParser, *, default: int = 2, quick: int = 1) -> None:
    """``--repeat R`` (timed runs of each path, the fastest kept; ``quick`` with ``--quick``)."""
    parser.add_argument("--repeat", type=int, default=default, metavar="R",
                        help=f"timed runs of each path, the fastest kept (default {default}; "
                             f"{quick} with --quick)")


def repeat_count(args: argparse.Namespace, *, quick: int = 1) -> int:
    """``--repeat`` checked (at least 1), or ``quick`` when ``--quick`` is given."""
    return quick if args.quick else integer(args.repeat, "--repeat", minimum=1)
