"""``vrr demo``: the main job — every figure at the small size, and where to look.

An alias of ``vrr figure all --size small -o out/demo`` (``--quick``: the tiny size), which
``make demo`` runs: the bundled scenes through the preset eyes as labelled contact sheets, the
eyes' PSFs and MTFs, the occlusion check against the ray-traced eye and the benchmarks' speed
against error. A second run reuses the renders and PSFs kept in ``out/demo/.cache``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from vrr.cli.options import add_command

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers, "demo",
        help="the main job: every figure at the small size (alias of 'vrr figure all')",
        description="""
            Make every figure ('vrr figure --list') at the small size into the output folder
            and say which file shows what. Same as 'vrr figure all --size small -o DIR';
            --quick makes them at the tiny size (a preview in about a minute).
        """,
        examples=("vrr demo", "vrr demo --quick -o out/preview"),
        func=run,
    )
    parser.add_argument("-o", "--out", default="out/demo", metavar="DIR",
                        help="output folder (default out/demo)")
    parser.add_argument("--quick", action="store_true", help="the tiny size: a quick preview")


def run(args: argparse.Namespace) -> int:
    from vrr.cli.figure import make_and_report

    out = Path(args.out)
    return make_and_report("all", out, size="tiny" if args.quick else "small")
