"""``vrr figure NAME|all -o DIR [--size tiny|small|full] [--list]``: vision-realistic figures."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vrr.cli import options

__all__ = ["add_parser", "run", "make_and_report"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    from vrr.figures import FIGURES, SIZES

    parser = options.add_command(
        subparsers, "figure",
        help="make labelled vision-realistic figures (contact sheets + panels)",
        description=(
            "Make one figure or all of them from the bundled scenes and eyes: each a labelled "
            "contact sheet DIR/NAME.png (eye, pupil, focus and mode in every panel title) and "
            "its panels in DIR/NAME/. Figures: " + ", ".join(FIGURES) + " ('--list' says what "
            "each shows).\n\n"
            "Sizes show the scene's whole field: full = the scene's frame at 0.5 arcmin per "
            "pixel (RAYS), small = half the frame at 1 arcmin, tiny = a quarter at 2 arcmin "
            "(seconds; for tests). Renders and PSFs are kept in DIR/.cache (or --cache), so a "
            "second run renders nothing and computes no PSF again."
        ),
        examples=("vrr figure all -o out/figures", "vrr figure road --size full -o out/figures",
                  "vrr figure --list"),
        func=run,
    )
    parser.add_argument("name", nargs="?", metavar="NAME|all",
                        help="figure to make, or 'all'")
    parser.add_argument("-o", "--out", default="out/figures", metavar="DIR",
                        help="output folder (default out/figures)")
    parser.add_argument("--size", choices=tuple(SIZES), default="small",
                        help="image size (default small)")
    parser.add_argument("--cache", default=None, metavar="DIR",
                        help="cache folder for renders and PSFs (default DIR/.cache)")
    parser.add_argument("--no-cache", action="store_true",
                        help="render and compute everything afresh; keep nothing")
    parser.add_argument("--seed", type=int, default=0, help="render sampler seed (default 0)")
    parser.add_argument("--list", action="store_true", help="list the figures and exit")


def run(args: argparse.Namespace) -> int:
    from vrr.figures import FIGURES, figure_title

    if args.list:
        for name in FIGURES:
            print(f"{name:<13s} {figure_title(name)}")
        return 0
    if args.name is None:
        raise ValueError("name a figure (" + ", ".join(FIGURES) + ") or 'all'; "
                         "'vrr figure --list' says what each shows")
    if args.name != "all" and args.name not in FIGURES:
        raise ValueError(f"NAME must be one of {', '.join(FIGURES)} or 'all'; got {args.name!r}")
    return make_and_report(args.name, Path(args.out), size=args.size, cache_dir=args.cache,
                           use_cache=not args.no_cache, seed=args.seed)


def make_and_report(name: str, out: Path, *, size: str, **options) -> int:
    """Make figure ``name`` (or ``"all"``) and say where each sheet is and what it shows."""
    from vrr.figures import figure_title, make_figures

    if out.exists() and not out.is_dir():
        raise ValueError(f"-o must be a folder, got the file {str(out)!r}")
    result = make_figures("all" if name == "all" else [name], out, size=size, **options)
    print(f"vrr figure: {result.total.line()}", file=sys.stderr)
    print(f"\nLook at the contact sheets in {out}/ "
          "(each figure's panels are in a folder beside it):")
    for figure, files in result.files.items():
        print(f"  {str(files[0]):<40s} {figure_title(figure)}")
    print("The images show the eye's optics, not neural processing; view a panel from the "
          "picture-width distance in its sheet's footer so each pixel subtends its pitch.")
    return 0
