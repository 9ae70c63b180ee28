"""``road``: the road to Point RAYS with its letter-E posts (20/20 … 20/640; RAYS figs. C5-C14).

Panels: the pinhole render; an aberration-free 3 mm eye focused on the 20/640 post, on the
20/160 post and at infinity (where the blur on every object is the pupil's size); the astigmatic
eye at infinity; the LASIK eye with a 7 mm pupil focused on the 20/640 post (sharp but washed
out); the 60-year-old presbyope trying to focus on the 20/640 post, 11 cm away.
"""

from __future__ import annotations

from pathlib import Path

from vrr.figures.context import FigureContext, view_label
from vrr.figures.sheet import Panel, write_panel

__all__ = ["TITLE", "VIEWS", "make", "panel_name"]

TITLE = ("the road to Point RAYS: an ideal 3 mm eye at three focus distances, astigmatism, "
         "LASIK, presbyopia")
#: (eye preset, pupil mm or None for the eye's, focus) after the pinhole panel.
VIEWS = (
    ("emmetrope", 3.0, "20/640"),
    ("emmetrope", 3.0, "20/160"),
    ("emmetrope", 3.0, "inf"),
    ("astigmatic", None, "inf"),
    ("lasik-night", 7.0, "20/640"),
    ("presbyope-60", None, "20/640"),
)


def panel_name(eye: str, pupil_mm: float, focus: str) -> str:
    """The file name of a road panel."""
    return f"{eye}_{pupil_mm:g}mm_{focus.replace('/', '-')}.png"


def make(context: FigureContext) -> list[Path]:
    import math

    import vrr

    render, folder, panels = context.scene_sheet("road")
    for name, pupil, focus in VIEWS:
        eye = vrr.load_eye(name, pupil_diameter_mm=pupil)
        seen = context.see(render, eye, focus)
        distance = render.targets.get(focus, math.inf)
        where = "infinity" if math.isinf(distance) else f"{focus} post ({distance:.2g} m)"
        path = write_panel(folder / panel_name(name, eye.pupil_diameter_mm, focus), seen)
        panels.append(Panel(view_label(eye, where, "vrr occlusion", focus_distance_m=distance),
                            path))
    sheet = context.sheet(panels, render, title=TITLE,
                          detail=f"; {context.viewing(render)} (RAYS: 6.7)")
    return [sheet, *(p.path for p in panels)]
