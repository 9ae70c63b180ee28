"""``vrr psf EYE [--defocus D ...] [--focus M --distance M] [--pupil MM] [--wavelength NM] -o OUT``.

One labelled figure of an eye's optics (PNG), or its numbers (``.npy``: the PSF stack
``(k, n, n)`` at the requested defocus values, in order; ``.csv``: EE(1′), radial MTF with the
diffraction limit and Strehl through focus, one tidy table).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from vrr.cli import options

__all__ = ["add_parser", "run", "DEFAULT_DEFOCUS_DPT"]

_OUTPUT_SUFFIXES = (".png", ".npy", ".csv")
#: Largest defocus shown, D: the extremes of human refraction (about -30 D of high myopia).
MAX_DEFOCUS_DPT = 30.0
#: Defocus values shown when none are given, D (as the ``psf`` figure shows every preset).
DEFAULT_DEFOCUS_DPT = (0.0, 1.0, 3.0)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = options.add_command(
        subparsers, "psf",
        help="an eye's wavefront, PSFs, MTF and through-focus curve (figure or numbers)",
        description="""
            Draw one eye's optics: the wavefront map (µm, pupil axes marked, patient's view), the
            PSF at each requested defocus (log scale, arcmin), the radial and 2-D MTF in
            cycles/degree with the diffraction limit, and the Strehl ratio through focus with the
            encircled energy within 1 arcmin at each requested defocus.

            Defocus is the effective vergence error Δ = 1/d − 1/f (D; positive: the object is nearer
            than the plane in focus). --focus F --distance D adds the Δ of an object at D metres
            while the eye focuses at F (its focusing mode applies). .npy writes the PSFs as one (k,
            n, n) float64 array; .csv writes every number of the figure.
        """,
        examples=(
            "vrr psf typical-6mm -o typical.png",
            "vrr psf keratoconus --defocus 0 0.5 1 --pupil 4 -o kc.png",
            "vrr psf presbyope-60 --focus inf --distance 0.4 -o near.csv",
        ),
        func=run,
    )
    options.add_eye(parser, positional=True)
    parser.add_argument("--defocus", type=float, nargs="+", default=None, metavar="D",
                        help="effective defocus values, D (default 0 1 3; none with --focus)")
    parser.add_argument("--focus", default=None, metavar="M|inf",
                        help="distance the eye focuses at, m or 'inf' (with --distance)")
    parser.add_argument("--distance", default=None, metavar="M|inf",
                        help="object distance, m or 'inf' (with --focus)")
    options.add_pupil(parser)
    parser.add_argument("--wavelength", type=float, default=None, metavar="NM",
                        help="wavelength, nm (default: the eye's reference wavelength)")
    options.add_pitch(parser, default=0.5, default_text="0.5", of="of the PSF image")
    options.add_output(parser, suffixes=_OUTPUT_SUFFIXES)


def _defocus_values(args: argparse.Namespace, eye) -> list[float]:
    from vrr.checks import parse_focus

    values = [_shown(value, "--defocus") for value in args.defocus or ()]
    if (args.focus is None) != (args.distance is None):
        raise ValueError("--focus and --distance go together (the eye focuses at --focus; "
                         "the object is at --distance)")
    if args.focus is not None:
        focus = parse_focus(args.focus, {}, name="--focus")
        distance = parse_focus(args.distance, {}, name="--distance", focus=False)
        values.append(_shown(eye.defocus_dpt(distance, focus),
                             f"--focus {args.focus} --distance {args.distance}"))
    return values or list(DEFAULT_DEFOCUS_DPT)


def _shown(defocus_dpt: float, given: str) -> float:
    """A defocus within :data:`MAX_DEFOCUS_DPT`, checked before any PSF is computed."""
    if not abs(defocus_dpt) <= MAX_DEFOCUS_DPT:
        raise ValueError(f"{given}: a defocus of {defocus_dpt:+g} D is beyond "
                         f"±{MAX_DEFOCUS_DPT:g} D (the range of human refraction)")
    return defocus_dpt


def run(args: argparse.Namespace) -> int:
    """Run ``vrr psf`` (warnings become one ``vrr: warning:`` line each)."""
    with options.warnings_as_lines():
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    from vrr.checks import pixel_pitch
    from vrr.figures.eye_numbers import eye_numbers, psf_stack, write_numbers_csv
    from vrr.io.atomic import atomic_path

    output = options.output_path(args.output, _OUTPUT_SUFFIXES)
    pixel_pitch(args.pitch, "--pitch")
    eye = options.load_eye_arg(args)
    values = _defocus_values(args, eye)
    suffix = output.suffix.lower()
    numbers = eye_numbers(eye, values, wavelength_nm=args.wavelength, pitch_arcmin=args.pitch,
                          through_focus=suffix != ".npy")
    if suffix == ".png":
        from vrr.figures.eye_panels import eye_figure

        eye_figure(numbers, output)
    elif suffix == ".npy":
        with atomic_path(output) as temp, open(temp, "wb") as handle:
            np.save(handle, psf_stack(numbers))
    else:
        write_numbers_csv(numbers, output)
    shown = ", ".join(f"{d:+g}" for d in values)
    print(f"wrote {output} (eye {args.eye}, {eye.pupil_diameter_mm:g} mm, "
          f"{numbers.wavelength_nm:g} nm, defocus {shown} D)", file=sys.stderr)
    return 0
