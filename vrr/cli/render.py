"""``vrr render ...``: render a Mitsuba scene to an EXR of colour + exact depth (+ layers)."""

from __future__ import annotations

import argparse
import sys

from vrr.checks import MAX_FRAME_PX, MAX_LAYERS, integer, parse_focus, pixel_pitch
from vrr.cli import options

#: The samplers of :data:`vrr.render.scene.SAMPLERS` (not imported while the parser is
#: built; tests/render/test_noise.py keeps the two equal): Mitsuba's, and vrr's "sobol".
SAMPLER_NAMES = ("independent", "stratified", "multijitter", "orthogonal", "ldsampler", "sobol")
#: Estimated noise (dB PSNR against converged, as displayed) below which the grain can show:
#: the issue's 45 dB between two seeds is about 48 dB for each render.
VISIBLE_NOISE_DB = 45.0

__all__ = ["add_parser"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = options.add_command(
        subparsers, "render", help="render a scene to an EXR of HDR colour + exact depth",
        description="""
            Render a Mitsuba scene (XML) at the eye's angular resolution to one EXR: linear R, G, B
            and Z (z-depth in metres, inf for sky), plus layer1.* ... for depth peeling. The eye's
            pose is the scene's first sensor; vrr sets the field so a pixel is exactly --pitch
            arcmin at the centre. With --focus the scene is ray-traced through the eye (vrr_eye
            sensor) instead of a pinhole.
        """,
        examples=(
            "vrr render road -o road.exr",
            "vrr render chart -o chart.exr -D distance_m=0.4 -D letter_mm=1.164",
            "vrr render cubes -o cubes2.exr --layers 2 --overscan 32",
            "vrr render road -o seen.exr --eye astigmatic --focus 20/160",
            "vrr render cubes -o cubes.exr --layers 2 --eye lasik-night --pupil 3.8 "
            "--line-of-sight",
            "vrr render road --targets",
            "vrr render my_scene.xml -o mine.exr",
            "vrr render --list",
        ),
        func=_run,
    )
    parser.add_argument("scene", nargs="?", metavar="SCENE",
                        help="Mitsuba scene XML, or a bundled scene's name: "
                             "road, cubes, chart, night-road ('vrr render --list')")
    parser.add_argument("-D", dest="params", action="append", default=[], metavar="NAME=VALUE",
                        help="value for one of the scene's <default> parameters (repeatable; "
                        "as in Mitsuba's own command line)")
    options.add_output(parser, suffixes=(".exr",), required=False, help="EXR file to write")
    parser.add_argument("--width", type=int, default=None, help="frame width, px (default: scene)")
    parser.add_argument("--height", type=int, default=None,
                        help="frame height, px (default: scene)")
    options.add_pitch(parser, default=0.5, default_text="0.5")
    parser.add_argument("--spp", type=int, default=None,
                        help="samples per pixel, exactly (default: what --noise needs; with "
                             "--noise, the first pass's, default 32)")
    parser.add_argument("--noise", type=float, default=None, metavar="DB",
                        help="render until the estimated noise is DB dB PSNR against converged "
                             "(as displayed; 48 is invisible), up to --max-spp (default 49 "
                             "unless --spp is given)")
    parser.add_argument("--max-spp", type=int, default=1024,
                        help="most samples per pixel --noise may take (default 1024)")
    parser.add_argument("--sampler", default="auto", choices=("auto", *SAMPLER_NAMES),
                        help="sampler (default auto: the scene's own if its sensor sets one, "
                             "else ldsampler; through the eye, sobol: vrr's own, pixel x pupil "
                             "jointly)")
    parser.add_argument("--denoise", action="store_true",
                        help="denoise the colour with Intel Open Image Denoise (pip install "
                             "'vrr[denoise]'), for figures: pinhole, one layer; never depth or "
                             "a render through the eye; recorded in the EXR header")
    parser.add_argument("--layers", type=int, default=1,
                        help="depth-peeled layers (2 adds what lies behind the first object)")
    parser.add_argument("--overscan", type=_overscan, default="auto", metavar="PX|auto",
                        help="margin beyond the frame on every side, px, or 'auto' (default): "
                             "what the largest blur the scene can need requires (0 through "
                             "the eye)")
    parser.add_argument("--max-pupil", type=float, default=None, metavar="MM",
                        help="largest pupil --overscan auto sizes the margin for, mm (default 8)")
    parser.add_argument("--variant", default="auto", choices=("auto", "llvm_ad_rgb", "scalar_rgb"),
                        help="Mitsuba variant (default auto: llvm_ad_rgb if it works)")
    parser.add_argument("--seed", type=int, default=0, help="sampler seed")
    eye = parser.add_argument_group("ray-traced eye (vrr_eye sensor)")
    options.add_focus(eye, help="focus distance: metres, a scene target name (e.g. 20/160) or inf")
    options.add_eye(eye, help="eye preset or eye file (default: an aberration-free eye)")
    options.add_pupil(eye, auto=True, help=(
        "pupil diameter, mm, or 'auto': Watson & Yellott's (2012) pupil for the adapting "
        "luminance (--adapting, else the mean of a quick pinhole preview of a scene in cd/m^2, "
        "as night-road) and the eye's age (default: the eye's, or 3)"))
    eye.add_argument("--adapting", type=float, default=None, metavar="CD_M2",
                     help="adapting luminance of --pupil auto, cd/m^2")
    eye.add_argument("--stiles-crawford", type=float, default=None, metavar="RHO",
                     help="Stiles-Crawford rho, mm^-2 (default: the eye's, or 0)")
    eye.add_argument("--no-chromatic", dest="chromatic_mode", action="store_const", const="none",
                     help="ignore the eye's chromatic aberration (the same as --chromatic none)")
    eye.add_argument("--line-of-sight", action="store_true",
                     help="without --focus: a pinhole render whose view is shifted by --eye's "
                          "line of sight at --pupil (its PSF's centroid: coma viewed over a "
                          "smaller pupil than measured moves the image by part of a pixel, "
                          "which a blur kernel cannot do exactly); recorded in the EXR, and vrr "
                          "simulate takes it back out of the PSFs")
    eye.add_argument("--no-scatter", dest="scatter", action="store_false", default=None,
                     help="leave out the eye's intraocular scatter (CIE 146 glare spread; "
                          "sampled for an eye with an age or a straylight log s, as vrr "
                          "simulate applies it)")
    tools = parser.add_argument_group("other actions")
    tools.add_argument("--targets", action="store_true", help="list the scene's named targets")
    tools.add_argument("--list", action="store_true",
                       help="list the bundled scenes (and the meshes folder) and exit")
    tools.add_argument("--make-assets", action="store_true",
                       help="(re)build the letter meshes in vrr/data/meshes/ and exit")
    tools.add_argument("--compare-thinlens", action="store_true",
                       help="benchmark vrr_eye against Mitsuba's thinlens on SCENE")
    tools.add_argument("--bench-out", default="out/bench", metavar="DIR",
                       help="folder for --compare-thinlens CSV/PNG (default out/bench)")


def _overscan(text: str) -> int | str:
    if text == "auto":
        return text
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a number of pixels >= 0 or 'auto', got {text!r}")
    return value


def _scene_params(pairs: list[str]) -> dict[str, str]:
    params = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or not name:
            raise ValueError(f"scene parameter must be NAME=VALUE, got {pair!r}")
        params[name] = value
    return params


def _run(args: argparse.Namespace) -> int:
    if args.make_assets:
        from vrr.render.meshes import make_assets

        for path in make_assets():
            print(path)
        return 0
    if args.list:
        from vrr.resources import meshes_dir, scene_names, scenes_dir

        for name in scene_names():
            print(f"{name}\t{scenes_dir() / (name + '.xml')}")
        print(f"meshes\t{meshes_dir()}")
        return 0
    if args.scene is None:
        raise ValueError("SCENE is required (or use --list or --make-assets)")
    params = _scene_params(args.params)
    from vrr.render.scene import render_scene, targets

    if args.targets:
        for name, distance in targets(args.scene, variant=args.variant, **params).items():
            print(f"{name}\t{distance:.6g} m\t{1.0 / distance:.4g} D")
        return 0
    if args.compare_thinlens:
        return _compare(args)
    if not args.output:
        raise ValueError("-o/--output OUT.exr is required")
    output = options.output_path(args.output, (".exr",))
    focus = None
    if args.focus is not None:
        named = targets(args.scene, variant=args.variant, **params)
        focus = parse_focus(args.focus, named)
        if args.line_of_sight:
            raise ValueError("--line-of-sight is for a pinhole render: through the eye (--focus) "
                             "the image already lies on the eye's line of sight")
    elif args.line_of_sight:
        if args.eye is None:
            raise ValueError("--line-of-sight needs --eye: the eye whose line of sight to render")
        if args.chromatic_mode is not None or args.scatter is not None:
            raise ValueError("--chromatic/--no-scatter are for the ray-traced eye (--focus); "
                             "--line-of-sight takes --eye and --pupil only")
    elif (args.eye is not None or args.pupil is not None or args.chromatic_mode is not None
          or args.scatter is not None):
        raise ValueError("--eye/--pupil/--chromatic/--no-scatter need --focus (metres, a "
                         "target, or inf), or --line-of-sight for a pinhole render")
    if args.adapting is not None and args.pupil != "auto":
        raise ValueError("--adapting sets --pupil auto's adapting luminance; add --pupil auto")
    pupil = _auto_pupil(args, params) if args.pupil == "auto" else args.pupil
    if args.max_pupil is not None and args.overscan != "auto":
        raise ValueError("--max-pupil sizes --overscan auto; drop it or use --overscan auto")
    margin = {} if args.max_pupil is None else {"max_pupil_diameter_mm": args.max_pupil}
    shift = {}
    if args.line_of_sight:
        from vrr.optics.eyefile import load_eye
        from vrr.optics.line_of_sight import line_of_sight_arcmin

        sight = line_of_sight_arcmin(load_eye(args.eye, pupil_diameter_mm=pupil))
        shift = {"view_shift_arcmin": sight}
        print(f"line of sight of {args.eye}: {sight[0]:+.3f}' right, {sight[1]:+.3f}' down "
              f"({sight[0] / args.pitch:+.2f}, {sight[1] / args.pitch:+.2f} px)", file=sys.stderr)
        pupil = None  # the eye's pupil is for the line of sight only: the render is a pinhole
    check_work(args)
    with options.warnings_as_lines():  # a capped automatic margin says so in one line
        result = render_scene(
            args.scene, output, width=args.width, height=args.height, pitch_arcmin=args.pitch,
            spp=args.spp, variant=args.variant, layers=args.layers, overscan_px=args.overscan,
            eye=None if shift else args.eye, pupil_diameter_mm=pupil, focus_distance_m=focus,
            stiles_crawford_rho=args.stiles_crawford, chromatic=args.chromatic_mode, seed=args.seed,
            sampler=args.sampler, noise_db=args.noise, max_spp=args.max_spp,
            scatter=args.scatter, denoise=args.denoise, **shift, **margin, **params,
        )
    height, width = result.rgb.shape[:2]
    how = result.attributes.get("vrr.overscan", f"{result.overscan_px} px")
    print(f"wrote {result.path} ({width}x{height} px incl. overscan {how}, "
          f"{len(result.layers)} layer(s), {result.variant}, "
          f"{result.attributes.get('vrr.sensor', 'pinhole')})", file=sys.stderr)
    noise = result.noise
    if noise is None:
        print("noise: not estimated (1 spp has no two halves)", file=sys.stderr)
    else:
        print(f"{noise.describe()}, {result.attributes['vrr.sampler']} sampler; two renders "
              f"with different seeds agree to about {noise.seeds_psnr_db:.1f} dB"
              + ("" if noise.psnr_db >= VISIBLE_NOISE_DB else
                 f"; below {VISIBLE_NOISE_DB:g} dB grain may show: try --noise 48"),
              file=sys.stderr)
    return 0


#: The preview ``--pupil auto`` takes a scene's mean luminance from: this many times coarser
#: (the same field), with this many samples per pixel (the mean of ~1e4 pixels' estimates).
PREVIEW_COARSER, PREVIEW_SPP = 8, 16


def _auto_pupil(args: argparse.Namespace, params: dict[str, str]) -> float:
    """``--pupil auto`` through the ray-traced eye: the rule of :func:`vrr.optics.pupil_size.
    adapted_pupil` for ``--adapting``, else a pinhole preview's mean (scene in cd/m²)."""
    import math

    from vrr.optics.eye import Eye
    from vrr.optics.eyefile import load_eye
    from vrr.optics.pupil_size import adapted_pupil, adapting_luminance_cd_m2, frame_field_deg2
    from vrr.optics.wavefront import Wavefront
    from vrr.render.scene import render_scene, scene_defaults
    from vrr.resources import scene_path

    defaults = {**scene_defaults(scene_path(args.scene)), **params}
    width = args.width or int(defaults.get("width", 0) or 0)
    height = args.height or int(defaults.get("height", 0) or 0)
    if not (width and height):
        raise ValueError(f"--pupil auto needs the frame's field: scene {args.scene!r} states no "
                         f"width and height; give --width and --height")
    preview = None
    if args.adapting is None and defaults.get("units"):
        coarse = dict(width=math.ceil(width / PREVIEW_COARSER),
                      height=math.ceil(height / PREVIEW_COARSER))
        preview = render_scene(args.scene, None, pitch_arcmin=args.pitch * PREVIEW_COARSER,
                               spp=PREVIEW_SPP, variant=args.variant, overscan_px=0,
                               progress=False, **coarse, **params).rgb
    luminance, source = adapting_luminance_cd_m2(
        preview, units=defaults.get("units"), stated_cd_m2=args.adapting,
        what=f"scene {args.scene!r}")
    # no eye: the aberration-free eye, whose wavefront no measured pupil bounds
    eye = load_eye(args.eye) if args.eye else Eye(Wavefront({}, 10.0))
    chosen = adapted_pupil(eye, luminance, frame_field_deg2(height, width, args.pitch),
                           source=source)
    print(f"vrr render: --pupil auto: {chosen.describe()}"
          + (" (a pinhole preview)" if preview is not None else ""), file=sys.stderr)
    return round(chosen.pupil_diameter_mm, 3)


def check_work(args: argparse.Namespace) -> None:
    """Refuse what no eye needs before any work: a pitch above :data:`MAX_PITCH_ARCMIN`, a frame
    side above :data:`MAX_FRAME_PX`, more than :data:`MAX_LAYERS` peeled layers (each a whole
    render pass)."""
    pixel_pitch(args.pitch, "--pitch")
    for flag, value in (("--width", args.width), ("--height", args.height)):
        if value is not None:
            integer(value, flag, minimum=1, maximum=MAX_FRAME_PX)
    integer(args.layers, "--layers", minimum=1, maximum=MAX_LAYERS)


def _compare(args: argparse.Namespace) -> int:
    from vrr.render.compare import compare_thinlens

    focus = 0.3
    if args.focus:
        from vrr.render.scene import targets

        focus = parse_focus(args.focus, targets(args.scene, variant=args.variant))
    rows = compare_thinlens(
        args.scene, width=args.width or 320, height=args.height or 240,
        pitch_arcmin=args.pitch, spp=args.spp, variant=args.variant,
        pupil_diameter_mm=args.pupil or 3.0,
        focus_distance_m=focus,
        eye=args.eye or "typical-6mm", out=args.bench_out,
    )
    print(f"{'sensor':24s} {'seconds':>8s} {'x thinlens':>10s} {'PSNR dB':>8s}")
    for row in rows:
        print(f"{row['sensor']:24s} {row['seconds']:8.3f} {row['relative_time']:10.2f} "
              f"{row['psnr_vs_thinlens_db']:8.1f}")
    print(f"saved {args.bench_out}/render_eye_vs_thinlens.csv and .png", file=sys.stderr)
    return 0
