"""``vrr bench psf``: time per PSF and error against a converged reference, per method.

Cases: defocus 0-3 D at 3 and 7 mm pupils, 555 nm, 0.5′ pitch, on a wavefront with a little
spherical aberration (0.1 µm ``c(4,0)`` over 7 mm, rescaled exactly to 3 mm) so that focus is
not a special case. The reference is independent of the engine: the quadrature of the pupil
integral (:func:`vrr.pointspread.reference_psf`, no FFT) on the field a tolerance of 0.002
plans, normalised there (beyond 3 D at 7 mm its cost grows past a minute per case, so the
table stops at 3 D). The error is the L1 distance ``Σ |p − p_ref|`` (0 = identical, 2 = disjoint)
over the reference's field, the method's PSF placed at its centre (light it leaves outside its
own field counts as error). Each method is timed with the cache off; the time is the best of
``--repeat`` runs.

More tables:

* **Reference** (:mod:`vrr.bench.psf_reference`): issue 21's cases (clear, defocused and
  aberrated pupils), every method and the wave sampling before issue 21 against the quadrature
  reference on each method's own field, timed interleaved in the same process.
* **Colour** (:mod:`vrr.bench.psf_colour`): the luminance PSF before and after issue 21
  against the 5-nm ``V(λ)`` sum, L1 and peak.

* **Airy**: the default wave PSF of a clear 2, 3 and 6 mm pupil against the exact
  pixel-integrated Airy pattern (16² Gauss-Legendre nodes per pixel), L1 and the light outside
  the field against the truth.
* **Full sets** (:mod:`vrr.bench.full_sets`): the 41 planes of a simulation for four presets,
  cold in process, cold in a fresh process writing a fresh disk cache, and warm in a second
  fresh process reading it.
* **Sets** (``psf_rgb``, what a simulation asks for): a preset eye per chromatic mode
  (``luminance``, ``retinal``) and method (``auto``, ``hybrid``), against a converged
  polychromatic reference: the wave method over :data:`REFERENCE_NODES` wavelengths per channel
  (V(λ) nodes for luminance, the channel's clipped colour-matching function for retinal). The
  error is the mean over channels of the L1 distance; it includes the spectral quadrature of
  the method's own wavelength nodes, which is what the modes and node counts trade.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
from scipy.special import j1

from vrr.bench import full_sets, psf_colour, psf_reference
from vrr.bench.repeat import add_repeat, repeat_count
from vrr.bench.table import Column, print_rows
from vrr.optics.eyefile import load_eye
from vrr.optics.wavefront import Wavefront
from vrr.pointspread import PSFRequest, compute_psf, psf, psf_rgb, reference_psf, spectral
from vrr.pointspread.engine import planned_field_px
from vrr.pointspread.node_fields import fit
from vrr.units import ARCMIN_RAD

DESCRIPTION = "PSF engine: time per PSF and error vs a converged reference, per method"

#: (label, psf() keyword arguments); "auto" is what vrr uses by default.
METHODS = (
    ("auto", {"method": "auto"}),
    ("wave", {"method": "wave"}),
    ("wave-tol1e-3", {"method": "wave", "tolerance": 1e-3}),
    ("hybrid", {"method": "hybrid"}),
    ("geometric-1e5", {"method": "geometric", "n_rays": 100_000}),
    ("geometric", {"method": "geometric"}),
    ("geometric-4e6", {"method": "geometric", "n_rays": 4_000_000}),
)
DEFOCUS_DPT = (0.0, 0.25, 0.5, 1.0, 2.0, 3.0)
QUICK_DEFOCUS_DPT = (0.0, 1.0, 3.0)
PUPILS_MM = (3.0, 7.0)
PITCH_ARCMIN = 0.5
WAVELENGTH_NM = 555.0
REFERENCE_TOLERANCE = 2e-3
#: Airy table: pupils, mm.
AIRY_PUPILS_MM = (2.0, 3.0, 6.0)
#: Sets table: eyes, defocus values (D) and (label, mode, method).
SET_EYES = ("emmetrope", "keratoconus")
SET_DEFOCUS_DPT = (0.0, 1.0, 3.0, 6.0)
QUICK_SET_DEFOCUS_DPT = (0.0, 3.0)
SET_VARIANTS = (
    ("luminance auto", "luminance", "auto"),
    ("luminance hybrid", "luminance", "hybrid"),
    ("retinal auto", "retinal", "auto"),
    ("retinal hybrid", "retinal", "hybrid"),
)
#: Wavelength nodes per channel of the polychromatic reference.
REFERENCE_NODES = 24


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--quick", action="store_true",
        help="fewer cases (defocus 0, 1, 3 D), one repeat, the emmetrope's full set only",
    )
    add_repeat(parser)
    parser.add_argument("--reference-only", action="store_true",
                        help="only the tables against independent references (issue 21's "
                             "cases against the quadrature, luminance against the 5-nm sum)")


def _wavefront(pupil_mm: float) -> Wavefront:
    return Wavefront({12: 0.1}, 7.0, WAVELENGTH_NM).rescaled(pupil_mm)


def _reference(wf: Wavefront, defocus: float) -> np.ndarray:
    """The quadrature reference on the field the wave method plans at the reference tolerance."""
    request = PSFRequest.from_optics(
        wf, defocus_dpt=defocus, wavelength_nm=WAVELENGTH_NM, method="wave",
        pitch_arcmin=PITCH_ARCMIN, tolerance=REFERENCE_TOLERANCE,
    )
    return reference_psf(request.wavefront, pitch_arcmin=PITCH_ARCMIN,
                         size_px=planned_field_px(request))


def _time(
    wf: Wavefront, defocus: float, kwargs: dict, repeat: int
) -> tuple[np.ndarray, object, float]:
    best = math.inf
    for _ in range(repeat):
        start = time.perf_counter()
        image, info = psf(
            wf, defocus_dpt=defocus, pitch_arcmin=PITCH_ARCMIN, cache=False, return_info=True,
            **kwargs,
        )
        best = min(best, time.perf_counter() - start)
    return image, info, best


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    defocus_values = QUICK_DEFOCUS_DPT if args.quick else DEFOCUS_DPT
    repeat = repeat_count(args)
    cases = [(p, d) for p in PUPILS_MM for d in defocus_values]
    reference = psf_reference.reference_rows(quick=args.quick, repeat=repeat)
    psf_reference.print_reference(reference)
    _write(reference, out / "psf_reference.csv")
    colour = psf_colour.colour_rows(quick=args.quick)
    psf_colour.print_colour(colour)
    _write(colour, out / "psf_colour.csv")
    if getattr(args, "reference_only", False):
        print(f"wrote {out / 'psf_reference.csv'} and {out / 'psf_colour.csv'}")
        return 0
    rows = []
    for pupil, defocus in tqdm(cases, desc="psf bench", disable=None):
        wf = _wavefront(pupil)
        reference = _reference(wf, defocus)
        n_ref = reference.shape[0]
        for label, kwargs in METHODS:
            image, info, seconds = _time(wf, defocus, kwargs, repeat)
            n = max(n_ref, image.shape[0])
            error = float(np.abs(fit(image, n) - fit(reference, n)).sum())
            rows.append(
                {
                    "pupil_mm": pupil,
                    "defocus_dpt": defocus,
                    "method": label,
                    "chosen": info.method,
                    "engine": info.engine,
                    "size_px": info.size_px,
                    "seconds": seconds,
                    "l1_error": error,
                    "energy_outside": info.energy_outside,
                }
            )
    _print(rows)
    _write(rows, out / "psf.csv")
    _plot(rows, out / "psf.png")
    airy = _airy_rows()
    _print_airy(airy)
    _write(airy, out / "psf_airy.csv")
    sets = _set_rows(QUICK_SET_DEFOCUS_DPT if args.quick else SET_DEFOCUS_DPT, repeat)
    _print_sets(sets)
    _write(sets, out / "psf_sets.csv")
    full = full_sets.full_set_rows(quick=args.quick)
    full_sets.print_full_sets(full)
    _write(full, out / "psf_full_sets.csv")
    print(f"wrote {out / 'psf_reference.csv'}, {out / 'psf.csv'}, {out / 'psf.png'}, "
          f"{out / 'psf_airy.csv'}, "
          f"{out / 'psf_sets.csv'} and {out / 'psf_full_sets.csv'}")
    return 0


def _write(rows: list[dict], path: Path) -> None:
    from vrr.io.atomic import write_csv_rows

    write_csv_rows(path, rows)


def _airy_pixels(n: int, diameter_mm: float) -> np.ndarray:
    """The Airy pattern integrated over each pixel (16² Gauss-Legendre nodes)."""
    nodes, weights = np.polynomial.legendre.leggauss(16)
    pitch = PITCH_ARCMIN * ARCMIN_RAD
    axis = ((np.arange(n) - n // 2)[:, None] * pitch + 0.5 * pitch * nodes[None, :]).ravel()
    v = math.pi * diameter_mm / (WAVELENGTH_NM * 1e-6) * np.hypot(axis[:, None], axis[None, :])
    safe = np.where(v > 0.0, v, 1.0)
    intensity = np.where(v > 0.0, (2.0 * j1(safe) / safe) ** 2, 1.0).reshape(n, 16, n, 16)
    return np.einsum("ijnm,j,m->in", intensity, 0.5 * weights, 0.5 * weights)


def _airy_rows() -> list[dict]:
    rows = []
    pitch = PITCH_ARCMIN * ARCMIN_RAD
    for diameter in AIRY_PUPILS_MM:
        start = time.perf_counter()
        image, info = psf(Wavefront({}, diameter, WAVELENGTH_NM), pitch_arcmin=PITCH_ARCMIN,
                          method="wave", cache=False, return_info=True)
        seconds = time.perf_counter() - start
        truth = _airy_pixels(image.shape[0], diameter)
        plane = 4.0 / math.pi * (WAVELENGTH_NM * 1e-6 / diameter) ** 2 / pitch**2
        rows.append({
            "pupil_mm": diameter, "size_px": info.size_px, "seconds": seconds,
            "l1_error": float(np.abs(image - truth / truth.sum()).sum()),
            "energy_outside": info.energy_outside,
            "true_outside": 1.0 - float(truth.sum()) / plane,
            "peak_rel_error": float(image[image.shape[0] // 2, image.shape[0] // 2]
                                    / (truth / truth.sum())[truth.shape[0] // 2,
                                                            truth.shape[0] // 2] - 1.0),
        })
    return rows


_D = Column("defocus_dpt", "D", "5.2f")
_PX = Column("size_px", "px", "5d")
_L1 = Column("l1_error", "L1 err", "8.4f")


def _ms(width: int) -> Column:
    return Column("seconds", "ms", f"{width}.1f", 1e3)


def _print_airy(rows: list[dict]) -> None:
    print_rows(
        rows, (Column("pupil_mm", "pupil", "5.1f"), Column("size_px", "px", "4d"), _ms(7),
               Column("l1_error", "L1 err", "9.2e"), Column("energy_outside", "outside", "8.4%"),
               Column("true_outside", "truth", "8.4%"), Column("peak_rel_error", "peak", "+9.1e")),
        title="Airy: default wave PSF of a clear pupil vs the exact pixel-integrated Airy",
    )


def _reference_set(eye, mode: str, defocus: float) -> np.ndarray:
    """The converged polychromatic reference, ``(channels, n, n)``."""
    if mode == "luminance":
        nodes, weights = spectral.luminance_wavelengths(REFERENCE_NODES)
        nodes, weights = nodes[None, :], weights[None, :]
    else:
        nodes, weights = spectral.channel_wavelengths(REFERENCE_NODES)
    channels = []
    for lams, ws in zip(nodes, weights, strict=True):
        images = [
            compute_psf(PSFRequest.from_optics(eye, defocus_dpt=defocus, wavelength_nm=float(lam),
                                               method="wave", pitch_arcmin=PITCH_ARCMIN),
                        cache=False)[0]
            for lam in lams
        ]
        n = max(image.shape[0] for image in images)
        channels.append(sum(w * fit(image, n) for w, image in zip(ws, images, strict=True)))
    n = max(channel.shape[0] for channel in channels)
    return np.stack([fit(channel, n) for channel in channels])


def _set_rows(defocus_values: tuple[float, ...], repeat: int) -> list[dict]:
    from tqdm import tqdm

    rows = []
    cases = [(name, d) for name in SET_EYES for d in defocus_values]
    for name, defocus in tqdm(cases, desc="psf set bench", disable=None):
        references = {}
        for label, mode, method in SET_VARIANTS:
            eye = load_eye(name, chromatic=mode)
            if mode not in references:
                references[mode] = _reference_set(eye, mode, defocus)
            reference = references[mode]
            best = math.inf
            for _ in range(repeat):
                start = time.perf_counter()
                kernels = psf_rgb(eye, defocus_dpt=defocus, method=method,
                                  pitch_arcmin=PITCH_ARCMIN, cache=False)
                best = min(best, time.perf_counter() - start)
            n = max(kernels.shape[1], reference.shape[1])
            channels = range(reference.shape[0])
            error = float(np.mean([
                np.abs(fit(kernels[c], n) - fit(reference[c], n)).sum() for c in channels
            ]))
            rows.append({"eye": name, "defocus_dpt": defocus, "variant": label,
                         "size_px": kernels.shape[1], "seconds": best, "l1_error": error})
    return rows


def _print_sets(rows: list[dict]) -> None:
    print_rows(
        rows, (Column("eye", "eye", "<12"), _D, Column("variant", "variant", "<17"), _PX, _ms(9),
               _L1),
        title=f"Sets: psf_rgb against {REFERENCE_NODES} wave wavelengths per channel (mean L1 "
              "over channels)",
    )


def _print(rows: list[dict]) -> None:
    print_rows(rows, (Column("pupil_mm", "pupil", "5.1f"), _D, Column("method", "method", "<14"),
                      Column("chosen", "chosen", "<9"), Column("engine", "eng", "<4"), _PX, _ms(9),
                      _L1, Column("energy_outside", "outside", "8.4f")))
    print()
    print(f"{'method':<14} {'median ms':>10} {'max ms':>9} {'median L1':>10} {'max L1':>8}")
    for label, _ in METHODS:
        sel = [r for r in rows if r["method"] == label]
        t = np.array([r["seconds"] for r in sel]) * 1e3
        e = np.array([r["l1_error"] for r in sel])
        print(f"{label:<14} {np.median(t):10.1f} {t.max():9.1f} {np.median(e):10.4f} "
              f"{e.max():8.4f}")


def _plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vrr.figures.sheet import save_figure

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    markers = {"auto": "*", "wave": "o", "wave-tol1e-3": "s", "hybrid": "P", "geometric-1e5": "v",
               "geometric": "^", "geometric-4e6": "D"}
    for ax, pupil in zip(axes, PUPILS_MM, strict=True):
        for label, _ in METHODS:
            sel = [r for r in rows if r["method"] == label and r["pupil_mm"] == pupil]
            ax.scatter(
                [1e3 * r["seconds"] for r in sel],
                [max(r["l1_error"], 1e-5) for r in sel],
                marker=markers.get(label, "o"),
                s=120 if label == "auto" else 36,
                label=label,
                alpha=0.8,
                zorder=3 if label == "auto" else 2,
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("time per PSF, ms (2-core CPU)")
        ax.set_title(f"{pupil:g} mm pupil, defocus 0-3 D, 0.5' pitch")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("L1 error vs the quadrature reference")
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
