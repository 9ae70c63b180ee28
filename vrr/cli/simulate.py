"""``vrr simulate IN.exr --eye NAME|FILE --focus DIST|TARGET|inf -o OUT.png|OUT.exr``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vrr.checks import parse_focus
from vrr.cli import options

__all__ = ["add_parser", "run"]

_OUTPUT_SUFFIXES = (".png", ".exr")


def _step(text: str) -> float | str:
    if text == "auto":
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of dioptres or 'auto', got {text!r}")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = options.add_command(
        subparsers, "simulate",
        help="what a person sees of a colour + depth EXR (layered, occlusion-aware)",
        description=(
            "Blur a rendered colour + depth EXR as the given eye sees it while focusing at "
            "--focus: the image is cut into dioptric planes (RAYS: 0-10 D in 0.25 D steps), "
            "each blurred with its PSF and composited. Uses every depth-peeled layer and the "
            "overscan margin the EXR holds. PNG output is sRGB-encoded from linear; EXR output "
            "stays linear HDR."
        ),
        examples=(
            "vrr simulate road.exr --eye typical-6mm --focus 20/160 -o road_160.png",
            "vrr simulate cubes.exr --eye myope-2d --focus inf --pupil 3 -o cubes_myope.exr",
        ),
        func=run,
    )
    parser.add_argument("input", help="EXR with R, G, B and depth (as written by 'vrr render')")
    options.add_eye(parser, required=True)
    options.add_focus(parser, required=True)
    options.add_pupil(parser)
    parser.add_argument("--step", type=_step, default=0.25, metavar="D",
                        help="dioptric plane spacing, D, or 'auto' for the pupil (default 0.25)")
    parser.add_argument("--max-dpt", type=float, default=None, metavar="D",
                        help="nearest vergence represented, D; nearer pixels are clamped "
                             "(default: the nearest depth in the input, nothing clamped)")
    parser.add_argument("--compositing", choices=("occlusion", "sum"), default="occlusion",
                        help="occlusion-aware 'over' (default) or the RAYS sum")
    parser.add_argument("--method", choices=("auto", "wave", "geometric"), default="auto",
                        help="PSF method (default auto)")
    parser.add_argument("--pitch", type=float, default=None, metavar="ARCMIN",
                        help="pixel pitch, arcmin (default: the EXR's vrr.pitch_arcmin, else 0.5)")
    parser.add_argument("--no-layers", action="store_true",
                        help="ignore depth-peeled layers (fill hidden background by pull-push)")
    parser.add_argument("--exposure", type=float, default=0.0, metavar="EV",
                        help="PNG only: exposure in stops applied before encoding (default 0)")
    parser.add_argument("--tone", choices=("clip", "reinhard"), default="clip",
                        help="PNG only: highlights above white are clipped (with a warning) "
                             "or compressed by x/(1+x) (default clip)")
    parser.add_argument("--bits", type=int, choices=(8, 16), default=8,
                        help="PNG only: bits per channel (default 8)")
    options.add_output(parser, suffixes=_OUTPUT_SUFFIXES)


def run(args: argparse.Namespace) -> int:
    """Run ``vrr simulate`` (warnings become one ``vrr: warning:`` line each)."""
    with options.warnings_as_lines():
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    import vrr
    from vrr.io.exr import read_exr_attributes, read_exr_targets, read_layers, write_exr
    from vrr.io.png import write_png

    output = options.output_path(args.output, _OUTPUT_SUFFIXES)
    source = Path(args.input)
    if not source.is_file():
        raise FileNotFoundError(f"input {args.input!r} does not exist")

    layers, window = read_layers(source, with_window=True)
    attributes = read_exr_attributes(source)
    focus = parse_focus(args.focus, read_exr_targets(source))
    pitch = args.pitch
    if pitch is None:
        pitch = float(attributes.get("vrr.pitch_arcmin", 0.5))
    eye = vrr.load_eye(args.eye, pupil_diameter_mm=args.pupil)
    rgb, depth = layers[0]
    behind = [] if args.no_layers else layers[1:]
    result = vrr.simulate(
        rgb, depth, eye,
        focus_distance_m=focus, pitch_arcmin=pitch, step_dpt=args.step,
        max_dpt="auto" if args.max_dpt is None else args.max_dpt, compositing=args.compositing, method=args.method,
        behind=behind, progress=None,
    )
    frame = window.crop(result)
    if output.suffix.lower() == ".png":
        write_png(output, frame, exposure_ev=args.exposure, tone=args.tone, bits=args.bits)
    else:
        # Z is the input's first-surface depth, so the file reads back with vrr.read_exr and
        # can be simulated again; the simulated colour itself has no single depth
        write_exr(output, frame, window.crop(depth), attributes={
            "vrr.source": str(source), "vrr.eye": str(args.eye), "vrr.focus_m": repr(focus),
            "vrr.pitch_arcmin": repr(pitch), "vrr.compositing": args.compositing,
            "vrr.depth": "input first-surface z-depth (m)",
        })
    print(f"wrote {output} ({frame.shape[1]}x{frame.shape[0]}, eye {args.eye}, "
          f"focus {focus:g} m, {args.compositing})", file=sys.stderr)
    return 0
