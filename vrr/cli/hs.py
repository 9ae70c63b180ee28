"""``vrr hs ...``: Hartmann-Shack spot images or slope files to an eye file, and back."""

from __future__ import annotations

import argparse
from pathlib import Path

from vrr.cli.options import add_actions, add_command, add_eye, add_output, add_pupil, output_path

__all__ = ["add_parser"]

_FIT_EXAMPLES = (
    "vrr hs fit spots.png --reference ref.png --pitch 0.4 --focal 24 --pixel 9 --pupil 6 "
    "-o eye.toml",
    "vrr hs fit slopes.csv --pitch 0.4 --pupil 6 -o eye.toml",
)
_SYNTH_EXAMPLE = (
    "vrr hs synth typical-6mm -o spots.png --reference-out ref.png --pitch 0.4 --focal 24 --pixel 9"
)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers, "hs",
        help="Hartmann-Shack aberrometry: fit spot images or slopes to an eye file",
        description="""
            Hartmann-Shack aberrometry input: centroid spot images against a reference, fit OSA/ANSI
            Zernike coefficients by modal least squares with lenslet-averaged slopes, and write an
            eye TOML file.
        """,
        examples=(_FIT_EXAMPLES[0], _SYNTH_EXAMPLE),
    )
    inner = add_actions(parser, "hs commands")
    _add_fit(inner)
    _add_synth(inner)


def _add_fit(inner: argparse._SubParsersAction) -> None:
    fit = add_command(
        inner, "fit", help="fit a spot image (PNG) or a slope CSV and write an eye file",
        description="""
            Fit Zernike coefficients to a Hartmann-Shack measurement and write an eye TOML file;
            prints the fit report (lenslets, missing spots, condition number, residual).

            Spot images: 8/16-bit grayscale; columns are OSA +x, rows run downward (OSA -y); a spot
            moves f*dW/dx toward +x. Use --flip-x/--flip-y for mirrored sensors.

            Slope CSV (INPUT ending in .csv): columns x_mm,y_mm,slope_x,slope_y[,weight], lenslet
            centres relative to the pupil centre (mm, OSA axes), slopes in radians.
        """,
        examples=_FIT_EXAMPLES,
        func=_fit,
    )
    fit.add_argument("input", metavar="SPOTS.png|SLOPES.csv", help="spot image or slope CSV")
    fit.add_argument("--reference", metavar="REF.png",
                     help="reference spot image of a flat wavefront (required for images)")
    fit.add_argument("--pitch", type=float, metavar="MM",
                     help="lenslet pitch, mm (required for images; for CSV it turns on the "
                          "lenslet-averaged model)")
    fit.add_argument("--focal", type=float, metavar="MM", help="lenslet focal length, mm")
    fit.add_argument("--pixel", type=float, metavar="UM", help="sensor pixel pitch, µm")
    add_pupil(fit, required=True, help="pupil diameter to fit over, mm")
    fit.add_argument("--max-order", type=int, default=6, metavar="N",
                     help="highest Zernike radial order (default 6)")
    fit.add_argument("--center", type=float, nargs=2, metavar=("ROW", "COL"),
                     help="pupil centre in the image, px (default the image centre)")
    fit.add_argument("--flip-x", action="store_true",
                     help="the sensor image is mirrored left-right")
    fit.add_argument("--flip-y", action="store_true",
                     help="the sensor image is mirrored top-bottom")
    fit.add_argument("--window", type=float, metavar="PX",
                     help="centroid half-window, px (default 4 x the reference spot sigma)")
    fit.add_argument("--wavelength", type=float, default=555.0, metavar="NM",
                     help="measurement wavelength written to the eye file, nm (default 555)")
    fit.add_argument("--name", help="eye name in the file (default the output file's stem)")
    add_output(fit, suffixes=(".toml",), help="eye file to write (.toml)")


def _add_synth(inner: argparse._SubParsersAction) -> None:
    synth = add_command(
        inner, "synth",
        help="render the spot image (and reference) of an eye, for demos and tests",
        description="""
            Render a synthetic Hartmann-Shack spot image of an eye (preset or eye file) with
            lenslet-averaged slopes, and optionally its reference image and slope CSV.
        """,
        examples=(_SYNTH_EXAMPLE,),
        func=_synth,
    )
    add_eye(synth, positional=True)
    add_output(synth, suffixes=(".png",), help="spot image to write (16-bit grayscale PNG)")
    synth.add_argument("--reference-out", metavar="REF.png",
                       help="also write the reference (flat wavefront) image")
    synth.add_argument("--slopes-out", metavar="SLOPES.csv",
                       help="also write the exact lenslet-averaged slopes as CSV")
    synth.add_argument("--pitch", type=float, default=0.4, metavar="MM",
                       help="lenslet pitch, mm (default 0.4)")
    synth.add_argument("--focal", type=float, default=24.0, metavar="MM",
                       help="lenslet focal length, mm (default 24)")
    synth.add_argument("--pixel", type=float, default=9.0, metavar="UM",
                       help="pixel pitch, µm (default 9)")
    synth.add_argument("--size", type=int, nargs=2, default=None, metavar=("H", "W"),
                       help="image size, px (default: the pupil plus one lenslet each side)")
    add_pupil(synth, help="pupil diameter, mm (default the eye's viewing pupil)")
    synth.add_argument("--spot", choices=("gaussian", "diffraction"), default="gaussian",
                       help="spot shape (default gaussian)")
    synth.add_argument("--sigma", type=float, default=1.5, metavar="PX",
                       help="Gaussian spot sigma, px (default 1.5)")
    synth.add_argument("--background", type=float, default=0.02,
                       help="background level, relative to a spot peak of 1 (default 0.02)")
    synth.add_argument("--noise", type=float, default=0.01,
                       help="Gaussian noise sigma, relative to a spot peak (default 0.01)")
    synth.add_argument("--drop", type=float, default=0.0, metavar="FRACTION",
                       help="fraction of spots left out at random (default 0)")
    synth.add_argument("--seed", type=int, default=0, help="random seed (default 0)")


def _fit(args: argparse.Namespace) -> int:
    from vrr.optics.eyefile import write_eye_file
    from vrr.shack_hartmann.fit import fit_slopes
    from vrr.shack_hartmann.images import fit_images, read_spot_image
    from vrr.shack_hartmann.slope_files import read_slopes_csv

    source = Path(args.input)
    output = output_path(args.output, (".toml",))
    if source.suffix.lower() == ".csv":
        x, y, sx, sy, weights = read_slopes_csv(source)
        wavefront, report = fit_slopes(
            x, y, sx, sy, pupil_diameter_mm=args.pupil, max_order=args.max_order,
            lenslet_pitch_mm=args.pitch, weights=weights, wavelength_nm=args.wavelength,
            return_report=True,
        )
    else:
        missing = [flag for flag, value in (("--reference", args.reference),
                   ("--pitch", args.pitch), ("--focal", args.focal), ("--pixel", args.pixel))
                   if value is None]
        if missing:
            raise ValueError(f"a spot image needs {', '.join(missing)}")
        wavefront, report = fit_images(
            read_spot_image(source), read_spot_image(args.reference),
            pixel_pitch_um=args.pixel, focal_length_mm=args.focal, lenslet_pitch_mm=args.pitch,
            pupil_diameter_mm=args.pupil, max_order=args.max_order,
            pupil_center_px=tuple(args.center) if args.center else None,
            flip_x=args.flip_x, flip_y=args.flip_y, window_px=args.window,
            wavelength_nm=args.wavelength, return_report=True,
        )
    description = (
        f"Hartmann-Shack fit of {source.name}: {report.n_lenslets} lenslets, "
        f"{report.n_missing} missing, order {report.max_order}, "
        f"condition {report.condition_number:.3g}, residual {report.residual_rms_rad:.3g} rad"
    )
    write_eye_file(wavefront, output, name=args.name or output.stem, description=description)
    print(report)
    print(f"total RMS          {wavefront.rms_um:.4f} µm over {wavefront.pupil_diameter_mm:g} mm"
          f" (higher order {wavefront.higher_order_rms_um:.4f} µm)")
    sphere, cylinder, axis = wavefront.to_prescription()
    print(f"refraction         {sphere:+.2f} / {cylinder:+.2f} x {axis:.0f} (corneal plane)")
    print(f"wrote {output}")
    return 0


def _synth(args: argparse.Namespace) -> int:
    import math

    from vrr.optics.eyefile import load_eye
    from vrr.optics.wavefront import Wavefront
    from vrr.shack_hartmann.images import write_spot_image
    from vrr.shack_hartmann.slope_files import write_slopes_csv
    from vrr.shack_hartmann.synth import lenslet_grid, lenslet_slopes, synthesize_spots

    output = output_path(args.output, (".png",))
    reference = output_path(args.reference_out, (".png",), option="--reference-out") \
        if args.reference_out else None
    slopes = output_path(args.slopes_out, (".csv",), option="--slopes-out") \
        if args.slopes_out else None
    eye = load_eye(args.eye)
    wavefront = eye.wavefront
    pupil = args.pupil if args.pupil is not None else eye.pupil_diameter_mm
    if pupil != wavefront.pupil_diameter_mm:
        wavefront = wavefront.rescaled(pupil)
    if args.size is None:
        side = math.ceil((pupil + 2 * args.pitch) * 1e3 / args.pixel) | 1
        size = (side, side)
    else:
        size = tuple(args.size)
    common = dict(
        shape_px=size, pixel_pitch_um=args.pixel, focal_length_mm=args.focal,
        lenslet_pitch_mm=args.pitch, spot=args.spot, spot_sigma_px=args.sigma,
        background=args.background, noise_sigma=args.noise,
    )
    image = synthesize_spots(wavefront, drop_fraction=args.drop, rng=args.seed, **common)
    write_spot_image(output, image)
    print(f"wrote {output} ({size[0]} x {size[1]} px)")
    if reference is not None:
        flat = Wavefront([0.0], pupil, wavefront.wavelength_nm)
        write_spot_image(reference, synthesize_spots(flat, rng=args.seed + 1, **common))
        print(f"wrote {reference}")
    if slopes is not None:
        x, y = lenslet_grid(pupil, args.pitch)
        sx, sy = lenslet_slopes(wavefront, x, y, lenslet_pitch_mm=args.pitch)
        write_slopes_csv(slopes, x, y, sx, sy)
        print(f"wrote {slopes} ({x.size} lenslets)")
    return 0
