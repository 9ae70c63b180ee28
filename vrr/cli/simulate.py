"""``vrr simulate IN.exr --eye NAME|FILE --focus DIST|TARGET|inf -o OUT.png|OUT.exr``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vrr.checks import non_negative, parse_focus, pixel_pitch, positive
from vrr.cli import options
from vrr.io.exr import UNCOVERED_MODES
from vrr.io.exr_channels import DEPTH_KINDS

__all__ = ["add_parser", "run", "check_work"]

_OUTPUT_SUFFIXES = (".png", ".exr")




def _subapertures(text: str) -> int | str:
    if text == "auto":
        return text
    if text.isdigit() and int(text) >= 1:
        return int(text)
    raise argparse.ArgumentTypeError(f"must be 'auto' or an integer >= 1 (cells per pupil "
                                     f"side), got {text!r}")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = options.add_command(
        subparsers, "simulate",
        help="what a person sees of a colour + depth EXR (layered, occlusion-aware)",
        description="""
            Blur a rendered colour + depth EXR as the given eye sees it while focusing at --focus:
            the image is cut into dioptric planes (RAYS: 0-10 D in 0.25 D steps), each blurred with
            its PSF and composited. Uses every depth-peeled layer and the overscan margin the EXR
            holds. PNG output is sRGB-encoded from linear; EXR output stays linear HDR.
        """,
        examples=(
            "vrr simulate road.exr --eye typical-6mm --focus 20/160 -o road_160.png",
            "vrr simulate cubes.exr --eye myope-2d --focus inf --pupil 3 -o cubes_myope.exr",
            "vrr simulate blender.exr --fov 39.6 --eye astigmatic --focus 2 -o seen.png",
            "vrr simulate two_layers.exr --layer ViewLayer --pitch 1 --eye myope-2d --focus 1 "
            "-o seen.png",
        ),
        func=run,
    )
    parser.add_argument("input", help="EXR with colour and depth: vrr render's, Blender's "
                                      "multilayer (ViewLayer.Combined + Depth.Z), or others'")
    options.add_eye(parser, required=True)
    options.add_focus(parser, required=True)
    options.add_pupil(parser, auto=True, help=(
        "viewing pupil diameter, mm, or 'auto': Watson & Yellott's (2012) pupil for the "
        "adapting luminance (--adapting, else the frame's mean of an EXR in cd/m^2, as "
        "night-road's) and the eye's age (default: the eye's; at most its measured pupil)"))
    parser.add_argument("--step", type=options.number_or_auto("a number of dioptres"),
                        default="auto", metavar="D",
                        help="dioptric plane spacing, D (uniform), or 'auto': the pupil's "
                             "just-noticeable step next to the focus, 0.25 D from 1 D out "
                             "(default auto)")
    parser.add_argument("--max-dpt", type=float, default=None, metavar="D",
                        help="nearest vergence represented, D; nearer pixels are clamped "
                             "(default: the nearest depth in the input, nothing clamped)")
    parser.add_argument("--compositing", choices=("occlusion", "sum"), default="occlusion",
                        help="occlusion-aware 'over' (default) or the RAYS sum")
    parser.add_argument("--method", choices=("auto", "wave", "geometric"), default="auto",
                        help="PSF method (default auto)")
    parser.add_argument("--subapertures", type=_subapertures, default="auto", metavar="auto|K",
                        help="'auto' (default): split the pupil into 3 x 3 cells where a "
                             "surface partly hidden by a blurred one is seen differently "
                             "through each part of the pupil, their change computed only "
                             "around those edges, at half resolution; K: K x K cells over the "
                             "whole frame (1: one aperture, the fastest)")
    parser.add_argument("--no-layers", action="store_true",
                        help="ignore depth-peeled layers (fill hidden background by pull-push)")
    parser.add_argument("--tolerance", type=float, default=None, metavar="TOL",
                        help="PSF accuracy: energy error allowed per PSF (default the PSF "
                             "engine's, 0.01)")
    parser.add_argument("--stiles-crawford", type=float, default=None, metavar="RHO",
                        help="Stiles-Crawford rho, mm^-2 (default: the eye's)")
    parser.add_argument("--no-scatter", dest="scatter", action="store_false", default=None,
                        help="leave out the eye's intraocular scatter (CIE 146 glare spread; "
                             "on for an eye with an age or a straylight log s)")
    source = parser.add_argument_group(
        "input EXR (vrr's own, Blender/Cycles multilayer, multipart, other renderers')")
    field = source.add_mutually_exclusive_group()
    options.add_pitch(field, default=None, default_text="the EXR's vrr.pitch_arcmin; required "
                                                       "for files without it, or --fov")
    field.add_argument("--fov", type=float, default=None, metavar="DEG",
                       help="the camera's horizontal field of view over the frame, degrees "
                            "(Blender: the camera's Field of View with sensor fit Horizontal, "
                            "or Auto on a landscape frame)")
    source.add_argument("--layer", default=None, metavar="NAME",
                        help="layer to read, e.g. a Blender view layer (needed only when "
                             "several have colour and depth)")
    source.add_argument("--depth-channel", default=None, metavar="NAME",
                        help="depth channel, full name or after the layer's prefix "
                             "(default: Z, Depth.Z, depth, ...)")
    source.add_argument("--depth-kind", choices=DEPTH_KINDS, default=None,
                        help="z: along the optical axis; radial: along each ray, converted "
                             "with the field (default by channel name: distance.Y and dd.y.T "
                             "are radial)")
    source.add_argument("--depth-scale", type=float, default=None, metavar="M",
                        help="metres per stored depth unit (default 1; required for integer "
                             "channels, e.g. 0.001 for millimetres)")
    source.add_argument("--uncovered", choices=UNCOVERED_MODES, default="refuse",
                        help="frame pixels outside the data window: refuse the file "
                             "(default) or fill them with black at infinite depth")
    png = parser.add_argument_group("PNG output")
    png.add_argument("--exposure", type=float, default=None, metavar="EV",
                     help="exposure in stops applied before encoding (default 0)")
    png.add_argument("--tone", choices=("clip", "reinhard", "photographic"), default=None,
                     help="highlights above white are clipped (with a warning), compressed "
                          "by x/(1+x), or mapped by Reinhard's global operator on luminance "
                          "with --adapting (default clip; photographic for an EXR in cd/m^2)")
    png.add_argument("--adapting", type=float, default=None, metavar="CD_M2",
                     help="adapting luminance, cd/m^2: --tone photographic's (default: 1 for "
                          "an EXR in cd/m^2, else the input's log-average luminance; printed) "
                          "and --pupil auto's (default: the frame's mean in cd/m^2)")
    png.add_argument("--bits", type=int, choices=(8, 16), default=None,
                     help="bits per channel (default 8)")
    options.add_output(parser, suffixes=_OUTPUT_SUFFIXES)


def run(args: argparse.Namespace) -> int:
    """Run ``vrr simulate`` (warnings become one ``vrr: warning:`` line each)."""
    with options.warnings_as_lines(getattr(args, "command_parser", None)):
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    import dataclasses

    from vrr.io.exr import (
        VIEW_SHIFT_ATTRIBUTE,
        file_view_shift_arcmin,
        read_exr_plan,
        read_layers,
        write_exr,
    )
    from vrr.io.png import write_png
    from vrr.layered.exr_frame import simulate_frame

    source = Path(args.input)
    if not source.is_file():
        raise FileNotFoundError(f"input {args.input!r} does not exist")
    output = options.output_path(args.output, _OUTPUT_SUFFIXES, inputs=(args.input,))
    png = output.suffix.lower() == ".png"
    if not png:
        adapting = None if args.pupil == "auto" else args.adapting  # also --pupil auto's
        given = [flag for flag, value in (("--exposure", args.exposure), ("--tone", args.tone),
                                          ("--bits", args.bits), ("--adapting", adapting))
                 if value is not None]
        if given:
            many = len(given) > 1
            raise ValueError(f"{', '.join(given)} {'apply' if many else 'applies'} to PNG output "
                             f"only; EXR output stays linear HDR (drop {'them' if many else 'it'} "
                             f"or write .png)")
    # everything that can be refused is refused before any pixel is read
    plan = read_exr_plan(source, args.depth_channel, layer=args.layer,
                         depth_kind=args.depth_kind, uncovered=args.uncovered,
                         peeled=not args.no_layers)
    pitch = _pitch(args, plan)
    focus = parse_focus(args.focus, read_exr_targets_of(plan))
    eye = options.load_eye_arg(args)
    if args.stiles_crawford is not None:
        eye = dataclasses.replace(eye, stiles_crawford_rho=non_negative(
            args.stiles_crawford, "--stiles-crawford"))
    step = check_work(plan, eye, args)
    kernels = None if args.tolerance is None else _kernels(
        eye, pitch, args.method, positive(args.tolerance, "--tolerance"))
    print(f"vrr simulate: {source}: {plan.describe()}, pitch {pitch:g} arcmin", file=sys.stderr)
    shift = file_view_shift_arcmin(plan.attributes)
    if shift is not None:
        print(f"vrr simulate: the input's view is shifted {shift[0]:+.3f}' right, "
              f"{shift[1]:+.3f}' down ({VIEW_SHIFT_ATTRIBUTE}, vrr render --line-of-sight): the "
              f"PSFs are moved back by it", file=sys.stderr)

    layers, window = read_layers(
        source, args.depth_channel, layer=args.layer, depth_kind=args.depth_kind,
        depth_scale=args.depth_scale, pitch_arcmin=pitch, uncovered=args.uncovered,
        with_window=True)
    rgb, depth = layers[0]
    eye = _night_pupil(args, plan, eye, window.crop(rgb), pitch)
    frame = simulate_frame(
        layers[:1] if args.no_layers else layers, window, eye,
        focus_distance_m=focus, pitch_arcmin=pitch, step_dpt=step,
        max_dpt="auto" if args.max_dpt is None else args.max_dpt, compositing=args.compositing,
        method=args.method, kernels=kernels, progress=None,
        scatter=args.scatter, subapertures=args.subapertures, view_shift_arcmin=shift,
    )
    if png:
        tone, adapting = _tone(args, plan, window.crop(rgb))
        write_png(output, frame, exposure_ev=args.exposure or 0.0, tone=tone,
                  bits=args.bits or 8, adapting_cd_m2=adapting)
    else:
        # Z is the input's first-surface depth, so the file reads back with vrr.read_exr and
        # can be simulated again; the simulated colour itself has no single depth
        write_exr(output, frame, window.crop(depth), attributes={
            "vrr.source": str(source), "vrr.eye": str(args.eye), "vrr.focus_m": repr(focus),
            "vrr.pitch_arcmin": repr(pitch), "vrr.compositing": args.compositing,
            "vrr.depth": "input first-surface z-depth (m)",
        })
    print(f"wrote {output} ({frame.shape[1]}x{frame.shape[0]}, eye {args.eye}, "
          f"focus {'infinity' if focus == float('inf') else f'{focus:g} m'}, "
          f"{args.compositing})", file=sys.stderr)
    return 0


def _in_cd_m2(plan) -> bool:
    from vrr.optics.pupil_size import UNITS_CD_M2

    return plan.attributes.get("vrr.units", "") == UNITS_CD_M2


def _night_pupil(args: argparse.Namespace, plan, eye, frame, pitch: float):
    """The eye with ``--pupil auto``'s Watson & Yellott pupil (or as it is)."""
    if args.pupil != "auto":
        return eye
    import dataclasses

    from vrr.optics.pupil_size import adapted_pupil, adapting_luminance_cd_m2, frame_field_deg2

    luminance, source = adapting_luminance_cd_m2(
        frame, units=plan.attributes.get("vrr.units"), stated_cd_m2=args.adapting,
        what=repr(str(plan.file)))
    chosen = adapted_pupil(eye, luminance, frame_field_deg2(*frame.shape[:2], pitch),
                           source=source)
    print(f"vrr simulate: --pupil auto: {chosen.describe()}", file=sys.stderr)
    return dataclasses.replace(eye, pupil_diameter_mm=chosen.pupil_diameter_mm)


def _tone(args: argparse.Namespace, plan, frame) -> tuple[str, float | None]:
    """``--tone`` (photographic by default for an EXR in cd/m^2) and its adapting luminance."""
    tone = args.tone or ("photographic" if _in_cd_m2(plan) else "clip")
    if args.adapting is not None and tone != "photographic" and args.pupil != "auto":
        raise ValueError("--adapting applies to --tone photographic and --pupil auto only")
    if tone != "photographic":
        return tone, None
    from vrr.io.tonemap import NIGHT_ADAPTING_CD_M2, log_average_cd_m2

    if args.adapting is not None:
        adapting = positive(args.adapting, "--adapting")
    else:
        adapting = NIGHT_ADAPTING_CD_M2 if _in_cd_m2(plan) else log_average_cd_m2(frame)
    print(f"vrr simulate: PNG tone photographic (Reinhard 2002, global), adapting luminance "
          f"{adapting:.3g} cd/m^2", file=sys.stderr)
    return tone, adapting


def read_exr_targets_of(plan) -> dict[str, float]:
    """The named focus targets the file stores (none for other renderers' files)."""
    from vrr.io.exr import parse_targets

    return parse_targets(plan.attributes.get("vrr.targets", ""))


def _pitch(args: argparse.Namespace, plan) -> float:
    """``--pitch``, else from ``--fov`` over the frame width, else the file's; else an error."""
    from vrr.io.exr import file_pitch_arcmin
    from vrr.render.camera import pitch_arcmin_for_fov_x

    if args.pitch is not None:
        return pixel_pitch(args.pitch, "--pitch")
    if args.fov is not None:
        fov = positive(args.fov, "--fov")
        if fov >= 180.0:
            raise ValueError(f"--fov must be < 180 degrees, got {args.fov!r}")
        return pixel_pitch(pitch_arcmin_for_fov_x(plan.window.width, fov),
                           f"the pitch of --fov {args.fov:g} over {plan.window.width} px")
    pitch = file_pitch_arcmin(plan.attributes, plan.file)
    if pitch is None:
        raise ValueError(
            f"{plan.file!r} does not say its pixel pitch (no vrr.pitch_arcmin attribute, as "
            f"files from other renderers); give --pitch ARCMIN or the camera's horizontal "
            f"field --fov DEG"
        )
    return pitch


def check_work(plan, eye, args: argparse.Namespace) -> float | str:
    """The plane step (a number, or "auto"), once the planes and the frame are known to fit
    (before any pixel is read).

    Raises
    ------
    ValueError
        If ``--step`` and ``--max-dpt`` make more than :data:`vrr.layered.planes.MAX_PLANES`
        planes, or the simulation's memory (:func:`vrr.layered.estimate_memory_bytes` for the
        smallest PSF) exceeds the budget.
    """
    from vrr.layered.compositing import estimate_memory_bytes
    from vrr.layered.pipeline import plane_steps_dpt
    from vrr.layered.planes import plane_vergences
    from vrr.memory import require

    # with --max-dpt auto the nearest depth is not known before the pixels are read: the plane
    # count is checked here for the usual 10 D, and exactly by the simulation itself
    max_dpt = 10.0 if args.max_dpt is None else positive(args.max_dpt, "--max-dpt")
    step, finest = plane_steps_dpt(args.step, eye.pupil_diameter_mm, name="--step")
    # refuses more than MAX_PLANES
    planes = plane_vergences(0.0, step, max_dpt, finest_dpt=finest).size
    height, width = plan.arrays.height, plan.arrays.width
    require(
        plan.bytes_needed + estimate_memory_bytes((height, width), 1, args.compositing),
        f"simulating {plan.file!r} ({width}x{height} px, {planes} planes)",
        "use a smaller image (or crop it), or --compositing sum",
    )
    # "auto" stays for the simulation: its lattice is the viewing pupil's (after --pupil auto)
    return args.step if isinstance(args.step, str) else step


def _kernels(eye, pitch: float, method: str, tolerance: float):
    """PSFs of the planes at ``--tolerance`` (the pipeline's own use the engine's default)."""
    import numpy as np

    from vrr.pointspread import psf_rgb

    def kernels(defocus_dpt: float):
        return np.asarray(psf_rgb(eye, defocus_dpt=defocus_dpt, pitch_arcmin=pitch,
                                  method=method, tolerance=tolerance), dtype=np.float64)

    return kernels
