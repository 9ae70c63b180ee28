"""``vrr bench NAME``: speed-against-error benchmarks (not tests).

Each benchmark is a module ``vrr.bench.NAME`` defining ``DESCRIPTION``, ``add_arguments(parser)``
and ``run(args) -> int``. Results are printed as a table and saved (CSV and PNG) under ``--out``.
"""

from __future__ import annotations

import argparse
import importlib

from vrr.cli.options import add_actions, add_command

__all__ = ["BENCHMARKS", "add_parser"]

#: The benchmarks, each the module ``vrr.bench.NAME``.
BENCHMARKS = ("psf", "simulate", "sweep", "border", "viewer", "accuracy", "scatter",
              "noise", "psf_colour")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers, "bench", help="run a speed-against-error benchmark (tables + plots)",
        description="Speed-against-error benchmarks. Each prints a table and saves CSV and PNG.",
        examples=("vrr bench psf --quick", "vrr bench simulate --quick --out out/bench"),
    )
    inner = add_actions(parser, "benchmarks")
    for name in BENCHMARKS:
        module = importlib.import_module(f"vrr.bench.{name}")
        sub = add_command(inner, name, help=module.DESCRIPTION, description=module.DESCRIPTION,
                          func=module.run)
        sub.add_argument(
            "--out", default="out/bench",
            help="folder for the CSV table and PNG plot (default: out/bench)",
        )
        module.add_arguments(sub)
