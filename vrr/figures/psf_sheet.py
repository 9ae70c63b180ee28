"""``psf``: every preset eye's wavefront, PSFs of objects at infinity, 1 m and 33 cm, radial MTF.

One row per preset (``vrr eye list``): the wavefront map (patient's view), the PSF of an object
at each of :data:`OBJECT_DPT` (log scale, arcmin) while the eye focuses at infinity, and the
radial MTF with the diffraction limit, all at the size's pitch. Each eye's defocus is its own
(:meth:`vrr.Eye.defocus_dpt`): an ideal eye's is the object's vergence, 0, 1 and 3 D, but the
uncorrected myope is blurred at infinity (about −2 D) and sharp near its far point, so every
row shows its eye's condition rather than the same in-focus PSF. Each row is also its own PNG
(``psf/NAME.png``) and its numbers a CSV (``psf/NAME.csv``, as ``vrr psf NAME -o NAME.csv``
writes them, without the through-focus curve).
"""

from __future__ import annotations

from pathlib import Path

from vrr.figures.context import FigureContext
from vrr.figures.eye_numbers import EyeNumbers, eye_numbers, write_numbers_csv
from vrr.figures.eye_panels import draw_psf, draw_radial_mtf, draw_wavefront
from vrr.figures.sheet import pyplot, save_figure

__all__ = ["TITLE", "OBJECT_DPT", "make", "row_defocus_dpt"]

TITLE = ("every preset eye focused at infinity: wavefront, PSFs of objects at infinity, 1 m and "
         "33 cm, radial MTF")
#: Vergences of the objects whose PSFs are shown, D (infinity, 1 m, 33 cm).
OBJECT_DPT = (0.0, 1.0, 3.0)


def row_defocus_dpt(eye) -> list[float]:
    """The effective defocus of each object of :data:`OBJECT_DPT` for ``eye`` focused at
    infinity, D."""
    import math

    return [round(eye.defocus_dpt(math.inf if v == 0.0 else 1.0 / v, math.inf), 9)
            for v in OBJECT_DPT]


def _draw_row(axes, numbers: EyeNumbers) -> None:
    eye = numbers.eye
    label = (f"{eye.name}, {eye.pupil_diameter_mm:g} mm pupil, {eye.focusing} focusing, "
             f"focused at infinity")
    draw_wavefront(axes[0], numbers)
    axes[0].set_title(f"{label}\n{axes[0].get_title()}", fontsize=7)
    for k in range(len(numbers.psfs)):
        draw_psf(axes[k + 1], numbers, k)
        where = "infinity" if OBJECT_DPT[k] == 0.0 else f"{1.0 / OBJECT_DPT[k]:.2g} m"
        axes[k + 1].set_title(f"{eye.name}, {eye.pupil_diameter_mm:g} mm, object at {where}\n"
                              f"{axes[k + 1].get_title()}", fontsize=7)
    draw_radial_mtf(axes[-1], numbers)
    axes[-1].set_title(f"{eye.name}, {eye.pupil_diameter_mm:g} mm: radial MTF", fontsize=7)


def make(context: FigureContext) -> list[Path]:
    import time

    import vrr
    from vrr.resources import preset_names

    plt = pyplot()
    folder = context.folder()
    pitch = context.size.pitch_arcmin
    names = list(preset_names())
    columns = len(OBJECT_DPT) + 2
    sheet_figure, sheet_axes = plt.subplots(len(names), columns,
                                            figsize=(3.0 * columns, 2.9 * len(names)))
    files = []
    for row, name in enumerate(names):
        started = time.perf_counter()
        eye = vrr.load_eye(name)
        numbers = eye_numbers(eye, row_defocus_dpt(eye), pitch_arcmin=pitch,
                              through_focus=False)
        seconds = time.perf_counter() - started
        context.timings.psf_s += seconds
        context.say(f"{name}: PSFs at {', '.join(f'{d:+.3g}' for d in numbers.defocus_dpt)} D, "
                    f"{pitch:g}′ pixels: {seconds:.1f} s")
        _draw_row(sheet_axes[row], numbers)
        own, axes = plt.subplots(1, columns, figsize=(3.0 * columns, 3.0))
        _draw_row(axes, numbers)
        own.tight_layout()
        files.append(save_figure(own, folder / f"{name}.png"))
        files.append(write_numbers_csv(numbers, folder / f"{name}.csv"))
    sheet_figure.suptitle(f"psf: {TITLE} ({pitch:g}′ pixels; patient's view: OSA +x on the "
                          "left, +y up)", fontsize=11)
    sheet_figure.tight_layout(rect=(0, 0, 1, 0.985))
    sheet = save_figure(sheet_figure, context.out / "psf.png", dpi=80)
    return [sheet, *files]
