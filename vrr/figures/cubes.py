"""``cubes``: RAYS's four cubes at 10, 20, 30 and 40 cm through several eyes (RAYS figs. C1-C4).

Panels: the pinhole render (everything sharp); an aberration-free 3 mm eye (RAYS's) focused on
each cube in turn; the astigmatic eye (+2 D in the vertical meridian) focused on the green
cube, whose horizontal edges are then sharp and vertical edges 2 D out; the LASIK eye at its
7 mm night pupil focused on the red cube (the halo of the untreated periphery).
"""

from __future__ import annotations

from pathlib import Path

from vrr.figures.context import FigureContext, view_label
from vrr.figures.sheet import Panel, contact_sheet, write_panel

__all__ = ["TITLE", "CUBES", "VIEWS", "make"]

TITLE = "RAYS's four cubes: pinhole, an ideal 3 mm eye focused on each, astigmatism, LASIK at night"
#: The cubes' target names, near to far.
CUBES = ("white", "red", "green", "blue")
#: (eye preset, pupil mm or None for the eye's, focus target) after the pinhole panel.
VIEWS = (
    *(("emmetrope", 3.0, cube) for cube in CUBES),
    ("astigmatic", None, "green"),
    ("lasik-night", 7.0, "red"),
)


def make(context: FigureContext) -> list[Path]:
    import vrr

    render = context.render("cubes")
    folder = context.folder()
    panels = [Panel("pinhole render (all sharp)\nno eye, focus: all, pinhole",
                    write_panel(folder / "pinhole.png", render.rgb))]
    for name, pupil, focus in VIEWS:
        eye = vrr.load_eye(name, pupil_diameter_mm=pupil)
        seen = context.see(render, eye, focus)
        path = write_panel(folder / f"{name}_{eye.pupil_diameter_mm:g}mm_{focus}.png", seen)
        panels.append(Panel(view_label(eye, f"{focus} cube ({render.targets[focus]:.2g} m)",
                                       "vrr occlusion"), path))
    sheet = contact_sheet(
        panels, context.out / "cubes.png", title=f"cubes: {TITLE}",
        footer=f"{context.size.name} size, {render.pitch_arcmin:g}′ pixels; view the panels from "
               f"{context.size.picture_widths(render.rgb.shape[1]):.1f} picture widths. "
               "Optics only, not neural processing.")
    return [sheet, *(p.path for p in panels)]
