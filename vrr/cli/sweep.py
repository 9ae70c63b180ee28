"""``vrr sweep SPEC.toml -o DIR [--workers N] [--scheduler ADDRESS] [--dry-run]``."""

from __future__ import annotations

import argparse
import sys

from vrr.cli import options

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = options.add_command(
        subparsers, "sweep",
        help="many frames on Dask: inputs x eyes x pupils x focus distances",
        description="""
            Simulate every input EXR of a TOML spec for every eye (presets, eye files, folders of
            eye files), pupil and focus distance, on Dask: an embedded local cluster of worker
            processes (one per core by default), or an existing cluster started with 'dask
            scheduler' and 'dask worker' (--scheduler). Frames go to
            DIR/frames/<input>/<eye>/<pupil>mm/<focus>.<png|exr> and one row per frame to
            DIR/metrics.csv (seconds, PSNR and SSIM against the sharp input, the eye's Strehl ratio
            and higher-order RMS, status).

            A rerun skips every frame already made from the same contents (input bytes, eye, focus,
            format), so an interrupted sweep resumes. Workers need the same vrr, but not the inputs
            or DIR: the client sends each input to each worker once and writes what they return. The
            exit status is 1 when a frame failed (its row says why).
        """,
        examples=(
            "vrr sweep study.toml -o out/study",
            "vrr sweep study.toml -o out/study --workers 4",
            "vrr sweep study.toml -o out/study --scheduler tcp://10.0.0.5:8786",
            "vrr sweep study.toml -o out/study --dry-run",
        ),
        func=run,
    )
    parser.add_argument("spec", metavar="SPEC.toml", help="the sweep spec (docs/guide/sweeps.md)")
    parser.add_argument("-o", "--output", required=True, metavar="DIR",
                        help="output folder (created if missing; reruns resume in it)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="N",
                       help="worker processes of the embedded cluster (default: one per core)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="use the existing Dask cluster at this scheduler (tcp://HOST:PORT)")
    parser.add_argument("--dry-run", action="store_true",
                        help="list the frames and which are done; compute and write nothing")


def run(args: argparse.Namespace) -> int:
    """Run ``vrr sweep`` (warnings become one ``vrr: warning:`` line each)."""
    with options.warnings_as_lines():
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    from vrr.sweeps import sweep

    result = sweep(args.spec, args.output, args.scheduler, workers=args.workers,
                   dry_run=args.dry_run)
    if args.dry_run:
        for row in result.rows:
            print(f"{row['status']:8s} {row['output']}")
        pending = sum(row["status"] == "pending" for row in result.rows)
        copies = sum(row["status"] == "copy" for row in result.rows)
        print(f"{result.planned} frames: {pending} to make, {copies} to copy (same content "
              f"made under another name), {result.skipped} done", file=sys.stderr)
        return 0
    print(f"{result.planned} frames: {result.computed} made, {result.skipped} skipped (done "
          f"before), {result.copied} copied, {result.failed} failed; wrote {result.metrics}",
          file=sys.stderr)
    for row in result.rows:
        if row["status"].startswith("failed"):
            print(f"vrr: error: {row['output']}: {row['status']}", file=sys.stderr)
    return 0 if result.failed == 0 else 1
