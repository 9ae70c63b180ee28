"""``before-after``: a patient's view of the road before and after correction.

The uncorrected −2 D myope (``myope-2d``: far point about 0.5 m) trying to read the 20/40 post
at 1.8 m; the same eye with its glasses (its own prescription, −2.00 DS at 12 mm, whose lens
wavefront cancels the eye's second-order terms: :meth:`vrr.Wavefront.from_prescription`); and
after LASIK (``lasik-night``) by day (3 mm pupil: the treated zone only) and by night (7 mm:
the untreated periphery adds a halo).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from vrr.figures.context import FigureContext, view_label
from vrr.figures.sheet import Panel, write_panel

__all__ = ["TITLE", "FOCUS", "VERTEX_MM", "make", "with_glasses"]

TITLE = "a myope before and after: uncorrected, with glasses, after LASIK by day and by night"
#: The post the patient tries to read, and the spectacle vertex distance, mm.
FOCUS = "20/40"
VERTEX_MM = 12.0


def with_glasses(eye, vertex_distance_mm: float = VERTEX_MM):
    """``eye`` wearing its own spectacle prescription (second-order terms cancelled)."""
    from vrr.optics.wavefront import Wavefront

    measured = eye.wavefront
    sphere, cylinder, axis = measured.to_prescription(vertex_distance_mm)
    lens = Wavefront.from_prescription(
        sphere, cylinder, axis, pupil_diameter_mm=measured.pupil_diameter_mm,
        vertex_distance_mm=vertex_distance_mm, wavelength_nm=measured.wavelength_nm)
    n = max(measured.coefficients_um.size, lens.coefficients_um.size)
    corrected = {j: float((measured.coefficients_um[j] if j < measured.coefficients_um.size else 0)
                          - (lens.coefficients_um[j] if j < lens.coefficients_um.size else 0))
                 for j in range(n)}
    rx = (f"{sphere:+.2f} DS" if abs(cylinder) < 1e-9
          else f"{sphere:+.2f}/{cylinder:+.2f}×{axis:.0f}")
    return dataclasses.replace(eye, wavefront=measured.replace(corrected),
                               name=f"{eye.name} + glasses {rx}")


def make(context: FigureContext) -> list[Path]:
    import vrr

    render, folder, panels = context.scene_sheet("road")
    myope = vrr.load_eye("myope-2d")
    views = [
        ("uncorrected.png", myope, "uncorrected"),
        ("glasses.png", with_glasses(myope), "with glasses"),
        ("lasik_day.png", vrr.load_eye("lasik-night", pupil_diameter_mm=3.0), "after LASIK, day"),
        ("lasik_night.png", vrr.load_eye("lasik-night"), "after LASIK, night"),
    ]
    where = f"{FOCUS} post ({render.targets[FOCUS]:.2g} m)"
    for name, eye, what in views:
        seen = context.see(render, eye, FOCUS)
        panels.append(Panel(view_label(eye, where, f"{what}, vrr occlusion",
                                       focus_distance_m=render.targets[FOCUS]),
                            write_panel(folder / name, seen)))
    sheet = context.sheet(panels, render, title=TITLE, columns=5,
                          detail=f"; {context.viewing(render)}")
    return [sheet, *(p.path for p in panels)]
