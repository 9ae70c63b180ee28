"""``vrr demo``: the main job — render the road scene and show it through several eyes.

Renders the bundled ``road`` scene ("Road to Point RAYS") to colour + exact depth with a depth-peeled
second layer, then simulates what each of a few preset eyes sees, and writes one PNG per eye
plus a labelled contact sheet (``demo.png``) to the output folder.
"""

from __future__ import annotations

import argparse
import math
import time
import warnings
from pathlib import Path

from vrr.checks import parse_focus
from vrr.cli.options import add_command
from vrr.io.atomic import atomic_path
from vrr.resources import scenes_dir

__all__ = ["add_parser", "run_demo", "DEFAULT_VIEWS"]

#: (eye preset, focus) pairs shown by default: focus is a road target name or metres/"inf".
DEFAULT_VIEWS = (
    ("emmetrope", "20/80"),
    ("typical-6mm", "20/80"),
    ("myope-2d", "inf"),
    ("astigmatic", "20/80"),
    ("presbyope-60", "20/320"),
    ("keratoconus", "20/80"),
    ("lasik-night", "inf"),
)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers, "demo",
        help="render the road scene and show it through several eyes (the main job)",
        description=(
            "Render the bundled road scene with exact depth and a second depth-peeled layer, "
            "simulate what several preset eyes see (each focusing on one of the road's letter-E "
            "targets), and write one PNG per eye plus a labelled contact sheet demo.png."
        ),
        examples=("vrr demo --quick -o out/demo", "vrr demo --view lasik-night@inf --view myope-2d@0.5"),
        func=_run,
    )
    parser.add_argument("-o", "--out", default="out/demo", help="output folder (default out/demo)")
    parser.add_argument("--width", type=int, default=1024, help="frame width, px (default 1024)")
    parser.add_argument("--height", type=int, default=768, help="frame height, px (default 768)")
    parser.add_argument("--spp", type=int, default=32, help="samples per pixel (default 32)")
    parser.add_argument(
        "--quick", action="store_true",
        help="a 384x288 frame at 16 spp and three eyes: a minute or so on two cores",
    )
    parser.add_argument(
        "--view", action="append", metavar="EYE@FOCUS", default=None,
        help="an eye and where it focuses, e.g. 'lasik-night@inf' or 'myope-2d@0.5' "
             "(repeatable; default: seven preset eyes)",
    )


def _parse_view(text: str) -> tuple[str, str]:
    eye, sep, focus = text.partition("@")
    if not sep or not eye or not focus:
        raise ValueError(f"--view must look like EYE@FOCUS (e.g. typical-6mm@20/80), got {text!r}")
    return eye, focus


def _run(args: argparse.Namespace) -> int:
    views = [_parse_view(v) for v in args.view] if args.view else list(DEFAULT_VIEWS)
    width, height, spp = args.width, args.height, args.spp
    if args.quick:
        width, height, spp = 384, 288, 16
        if not args.view:
            views = [views[1], views[2], views[6]]
    for name, value in (("--width", width), ("--height", height), ("--spp", spp)):
        if value < 1:
            raise ValueError(f"{name} must be >= 1, got {value}")
    run_demo(Path(args.out), views, width=width, height=height, spp=spp)
    return 0


def run_demo(
    out: Path, views: list[tuple[str, str]], *, width: int, height: int, spp: int
) -> list[Path]:
    """Render the road, simulate each ``(eye, focus)`` view, write PNGs and ``demo.png``."""
    import vrr
    from vrr.io.exr import read_exr_targets
    from vrr.io.png import write_png as _write_png

    def write_png(path: Path, rgb) -> None:
        # the road's sky and lit signs sit just above white in places; the demo is about
        # blur, so clip those few pixels quietly (vrr simulate warns about them)
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*brighter than white.*")
            _write_png(path, rgb)

    eyes = {name: vrr.load_eye(name) for name, _ in views}  # fail early on a bad name
    out.mkdir(parents=True, exist_ok=True)
    exr = out / "road.exr"
    start = time.perf_counter()
    road = scenes_dir() / "road.xml"  # the bundled scene, whatever the current folder holds
    vrr.render_scene(road, exr, width=width, height=height, spp=spp, layers=2)
    print(f"rendered {exr} ({width}x{height}, {spp} spp) in {time.perf_counter() - start:.1f} s")
    targets = read_exr_targets(exr)
    layers = vrr.read_layers(exr)
    rgb, depth = layers[0]
    sharp = out / "road_sharp.png"
    write_png(sharp, rgb)
    panels = [("rendered (pinhole, sharp)", sharp)]
    for name, focus in views:
        focus_m = parse_focus(focus, targets, name=f"focus of view {name}@{focus}")
        start = time.perf_counter()
        seen = vrr.simulate(rgb, depth, eyes[name], focus_distance_m=focus_m, behind=layers[1:])
        safe_focus = focus.replace("/", "-")
        path = out / f"road_{name}_{safe_focus}.png"
        write_png(path, seen)
        print(f"{name:>13s} focusing at {focus:>6s} ({focus_m:.3g} m): {path} "
              f"in {time.perf_counter() - start:.1f} s")
        panels.append((f"{name}, focus {focus}", path))
    sheet = out / "demo.png"
    _contact_sheet(panels, sheet)
    print(f"wrote {sheet}")
    return [path for _, path in panels] + [sheet]


def _contact_sheet(panels: list[tuple[str, Path]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image

    columns = min(4, len(panels))
    rows = math.ceil(len(panels) / columns)
    figure, axes = plt.subplots(rows, columns, figsize=(4 * columns, 3.3 * rows), squeeze=False)
    for axis in axes.ravel():
        axis.axis("off")
    for axis, (title, image_path) in zip(axes.ravel(), panels):
        with Image.open(image_path) as image:
            axis.imshow(image)
        axis.set_title(title, fontsize=10)
    figure.suptitle("vrr: the road to Point RAYS as different eyes see it", fontsize=12)
    figure.tight_layout()
    with atomic_path(path) as temp:
        figure.savefig(temp, dpi=100)
    plt.close(figure)
