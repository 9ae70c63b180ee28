"""``chart``: a letter chart through −4…−1 and +1…+4 D of defocus and an astigmatic prescription.

After Krueger et al.'s validation of low-order aberrations. The bundled chart is placed at
25 cm (4 D, letters scaled so its rows stay 20/40 … 20/20 at the full size's 0.5′ pixels, where
a 20/20 letter is 10 px; at coarser pixels the letters grow with the pitch so the smallest row
stays 10 px and legible when sharp: 20/80 … 20/40 at the small size's 1′, :func:`row_labels`;
at the tiny size's 2′ as far as the chart fits its field, 8 px)
and an aberration-free 3 mm eye
focuses at ``f = 1 / (4 − Δ)`` m, so every defocus ``Δ = 1/d − 1/f`` from −4 D (focused at
12.5 cm, nearer than the chart: myopic blur) to +4 D (focused at infinity, beyond the chart:
hyperopic blur without accommodation) is a real focus distance. Each panel's PSNR and SSIM
against the sharp chart (as displayed, :func:`vrr.quality.display_scores`) are in its title,
printed and written to ``chart/scores.csv``.
"""

from __future__ import annotations

import math
from pathlib import Path

from vrr.figures.context import FigureContext, view_label
from vrr.figures.sheet import Panel, write_panel
from vrr.io.atomic import write_csv_rows

__all__ = ["TITLE", "DEFOCUS_DPT", "CHART_DISTANCE_M", "make", "panel_name", "letter_scale",
           "row_labels", "SMALLEST_LETTER_PX"]

TITLE = "a letter chart through ±1…4 D of defocus and astigmatism, with PSNR and SSIM"
#: The defocus values shown, D (negative: myopic blur).
DEFOCUS_DPT = (-4.0, -3.0, -2.0, -1.0, 1.0, 2.0, 3.0, 4.0)
#: Chart distance, m, and its letter height there (the chart's default 2.909 mm at 1 m, scaled).
CHART_DISTANCE_M = 0.25
_LETTER_MM = 2.909 * CHART_DISTANCE_M
_PUPIL_MM = 3.0
#: The smallest row's letter height, px: a 20/20 E (5′) at 0.5′ pixels; a 5-stroke E needs about
#: 2 px a stroke to stay readable on a pixel grid.
SMALLEST_LETTER_PX = 10
#: The chart's rows at 0.5′ pixels, Snellen denominators (0.1 logMAR steps, 20/40 to 20/20).
_ROWS_20 = (40, 32, 25, 20)
_SMALLEST_ARCMIN = 5.0


#: The chart's field (its native 640 px at 0.5′, the same at every size) and its widest row, in
#: top-row letter widths (five letters, four one-letter gaps), with a tenth of the field spare.
_FIELD_ARCMIN = 640 * 0.5
_ROW_LETTERS = 9
_TOP_ARCMIN = 10.0


def letter_scale(pitch_arcmin: float) -> float:
    """How much the chart's letters are enlarged at ``pitch_arcmin``: 1 at 0.5′ and finer, else
    enough for :data:`SMALLEST_LETTER_PX`, as far as the widest row still fits the field (2 at
    the small size's 1′; 3.2 at the tiny size's 2′, whose smallest row is then 8 px)."""
    wanted = SMALLEST_LETTER_PX * pitch_arcmin / _SMALLEST_ARCMIN
    fits = 0.9 * _FIELD_ARCMIN / (_ROW_LETTERS * _TOP_ARCMIN)
    return max(1.0, min(wanted, fits))


def row_labels(pitch_arcmin: float) -> str:
    """The rows the chart shows at ``pitch_arcmin``, e.g. ``"20/80 … 20/40"``."""
    k = letter_scale(pitch_arcmin)
    return f"20/{_ROWS_20[0] * k:.3g} … 20/{_ROWS_20[-1] * k:.3g}"


def panel_name(defocus_dpt: float) -> str:
    """The file name of the panel at ``defocus_dpt``."""
    return f"defocus_{defocus_dpt:+g}D.png"


def make(context: FigureContext) -> list[Path]:
    import vrr
    from vrr.quality import display_scores

    scale = letter_scale(context.size.pitch_arcmin)
    render = context.render("chart", layers=1, distance_m=CHART_DISTANCE_M,
                            letter_mm=_LETTER_MM * scale)
    folder = context.folder()
    panels = [Panel(f"sharp chart at {CHART_DISTANCE_M:g} m\nno eye, pinhole",
                    write_panel(folder / "sharp.png", render.rgb))]
    rows = []
    eye = vrr.load_eye("emmetrope", pupil_diameter_mm=_PUPIL_MM)
    views = [(eye, d) for d in DEFOCUS_DPT] + [(vrr.load_eye("astigmatic"), 0.0)]
    for viewer, delta in views:
        proximity = 1.0 / CHART_DISTANCE_M - delta
        focus = "inf" if proximity <= 0.0 else repr(1.0 / proximity)
        seen = context.see(render, viewer, focus)
        psnr, ssim = display_scores(seen, render.rgb)
        name = panel_name(delta) if viewer is eye else "astigmatic.png"
        what = f"Δ={delta:+g} D" if viewer is eye else "plano/−2.00×180, least confusion"
        where = "inf" if math.isinf(float(focus)) else f"{float(focus):.3g} m"
        panels.append(Panel(
            view_label(viewer, f"{where} ({what})", "vrr", focus_distance_m=float(focus))
            + f"\nPSNR {psnr:.1f} dB, SSIM {ssim:.3f}",
            write_panel(folder / name, seen)))
        rows.append({"panel": name, "eye": viewer.name, "pupil_mm": viewer.pupil_diameter_mm,
                     "defocus_dpt": delta, "focus_m": float(focus), "psnr_db": round(psnr, 4),
                     "ssim": round(ssim, 6)})
    table = folder / "scores.csv"
    write_csv_rows(table, rows)
    context.say("panel              defocus D   PSNR dB    SSIM")
    for row in rows:
        context.say(f"{row['panel']:<18s} {row['defocus_dpt']:+9g} {row['psnr_db']:9.2f} "
                    f"{row['ssim']:7.3f}")
    smallest = _SMALLEST_ARCMIN * scale / render.pitch_arcmin
    sheet = context.sheet(
        panels, render, title=TITLE, columns=5,
        detail=f"; rows {row_labels(render.pitch_arcmin)} (the smallest {smallest:.3g} px "
               "tall). Scores against the sharp chart as displayed (sRGB)")
    return [sheet, table, *(p.path for p in panels)]
