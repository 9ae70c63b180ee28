"""``cubes``: RAYS's four cubes at 10, 20, 30 and 40 cm through several eyes (RAYS figs. C1-C4).

Panels: the pinhole render (everything sharp); an aberration-free 3 mm eye (RAYS's) focused on
each cube in turn; the astigmatic eye (+2 D in the vertical meridian) with its vertical
meridian focused on the green cube, as in RAYS (ideal focusing puts the circle of least
confusion at the focus distance, so it focuses 1 D farther, at ``1 / (1/d − 1)``): the green
cube's horizontal edges are sharp and its vertical edges 2 D out; the LASIK eye at its 7 mm
night pupil focused on the red cube (the halo of the untreated periphery).
"""

from __future__ import annotations

from pathlib import Path

from vrr.figures.context import FigureContext, view_label
from vrr.figures.sheet import Panel, write_panel

__all__ = ["TITLE", "CUBES", "VIEWS", "make"]

TITLE = "RAYS's four cubes: pinhole, an ideal 3 mm eye focused on each, astigmatism, LASIK at night"
#: The cubes' target names, near to far.
CUBES = ("white", "red", "green", "blue")
#: (eye preset, pupil mm or None for the eye's, focus target) after the pinhole panel;
#: "green, vertical meridian" focuses the astigmat's vertical meridian on the green cube.
VIEWS = (
    *(("emmetrope", 3.0, cube) for cube in CUBES),
    ("astigmatic", None, "green, vertical meridian"),
    ("lasik-night", 7.0, "red"),
)


def make(context: FigureContext) -> list[Path]:
    import vrr

    render, folder, panels = context.scene_sheet("cubes")
    for name, pupil, target in VIEWS:
        eye = vrr.load_eye(name, pupil_diameter_mm=pupil)
        cube, _, meridian = target.partition(", ")
        distance = render.targets[cube]
        if meridian:  # the +2 D meridian sharp at the cube: least confusion 1 D farther
            distance = 1.0 / (1.0 / distance - 1.0)
        seen = context.see(render, eye, cube if not meridian else repr(distance))
        path = write_panel(folder / f"{name}_{eye.pupil_diameter_mm:g}mm_{cube}.png", seen)
        where = f"{target} cube" if not meridian else f"{cube} cube's {meridian}"
        panels.append(Panel(view_label(eye, f"{where} ({distance:.2g} m)", "vrr occlusion",
                                       focus_distance_m=distance), path))
    sheet = context.sheet(panels, render, title=TITLE, detail=f"; {context.viewing(render)}")
    return [sheet, *(p.path for p in panels)]
