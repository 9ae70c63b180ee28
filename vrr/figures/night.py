"""``night``: the night road through five eyes, and the glare panel against CIE 146.

The bundled ``night-road`` (cd/m², :mod:`vrr.data.scenes`) seen focusing at infinity by a young
emmetrope (25), a 70-year-old with a clear lens (typical-6mm's aberrations), early and advanced
cataract (the ``cataract-early`` / ``cataract-advanced`` presets, log s 1.4 and 1.8), and
post-LASIK at a 7 mm pupil (``lasik-night``). Each eye's intraocular scatter is on (CIE 146
glare spread, :mod:`vrr.layered.scatter`), applied to the frame (after the eye's optics) inside
a second pinhole render of the road :data:`SURROUND_MARGIN_DEG` beyond it at
:data:`SURROUND_PITCH_ARCMIN` (:func:`surround_canvas`), so the street lamps outside the frame
veil it too. The pupils other than LASIK's are Watson & Yellott's for the frame's mean
luminance and the eye's age (:func:`vrr.optics.pupil_size.adapted_pupil`). Every panel
uses one tone mapping (Reinhard's global operator, adapting luminance 1 cd/m²,
:mod:`vrr.io.tonemap`), so the veils compare across panels.

The glare panel simulates a point source in a dark frame for each eye through
:func:`vrr.simulate` and plots ``L_veil / E_glare`` against the angle, with the CIE 146 General
equation for ages 25 and 70 (the 10 % band of the validation tests).

The pixels are ``COARSER`` times the size's pitch (glare spans degrees); the field is the scene's
21° × 12° at every size.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from vrr.figures.context import FigureContext, view_label
from vrr.figures.sheet import Panel, pyplot, save_figure

__all__ = ["TITLE", "COARSER", "SURROUND_PITCH_ARCMIN", "SURROUND_MARGIN_DEG", "make",
           "night_eyes", "surround_canvas"]

TITLE = "the night road: glare and veils by age, cataract and LASIK, against CIE 146"
#: The night figure's pixels are this many times the size's pitch.
COARSER = 4
#: Focus: the driver looks down the road.
FOCUS = "inf"
#: The surround rendered for the scatter: pitch, arcmin, and its margin beyond the frame, deg.
#: Measured on a 16′ render of the night road with a 64° margin (the veil of
#: cataract-advanced, direct sums over the pixels' true directions): a 30° margin holds
#: 99.4 % of the frame's mean veil and at least 96.9 % of any pixel's; none holds 85 % of
#: the mean and 26 % of the worst pixel's (the street lamps overhead are outside the frame).
SURROUND_PITCH_ARCMIN = 16.0
SURROUND_MARGIN_DEG = 30.0


def night_eyes() -> list[tuple[str, object, bool]]:
    """``(file stem, eye, pupil from the scene)`` for the five eyes of the figure."""
    import vrr

    young = vrr.Eye(vrr.Wavefront({}, 8.0), age_years=25, name="young emmetrope (25)")
    older = dataclasses.replace(vrr.load_eye("typical-6mm"), age_years=70, name="age 70, clear")
    return [
        ("young", young, True),
        ("age70", older, True),
        ("cataract_early", vrr.load_eye("cataract-early"), True),
        ("cataract_advanced", vrr.load_eye("cataract-advanced"), True),
        ("lasik_7mm", vrr.load_eye("lasik-night", pupil_diameter_mm=7.0), False),
    ]


def _with_scene_pupil(eye, rgb, pitch_arcmin: float):
    from vrr.optics.pupil_size import (
        UNITS_CD_M2,
        adapted_pupil,
        adapting_luminance_cd_m2,
        frame_field_deg2,
    )

    luminance, source = adapting_luminance_cd_m2(rgb, units=UNITS_CD_M2, what="the night road")
    chosen = adapted_pupil(eye, luminance, frame_field_deg2(*rgb.shape[:2], pitch_arcmin),
                           source=source, warn=False)
    pupil = round(chosen.pupil_diameter_mm, 1)  # as a label shows it
    return dataclasses.replace(eye, pupil_diameter_mm=pupil)


def surround_canvas(frame_rgb: np.ndarray, surround_rgb: np.ndarray, factor: int,
                    margin_px: int) -> np.ndarray:
    """The frame inside its surround, at the frame's pitch: the surround (pixels ``factor``
    times the frame's, ``margin_px`` of them beyond the frame on every side) with each pixel
    repeated ``factor × factor`` times (radiance: the light of each is kept), the frame's own
    pixels pasted over its part. ``scatter_light(canvas, ..., margin_px=factor * margin_px)``
    then scatters the surround's light into the frame.

    Raises
    ------
    ValueError
        If the surround's frame part is not the frame's size over ``factor``.
    """
    h, w = frame_rgb.shape[:2]
    inner = (surround_rgb.shape[0] - 2 * margin_px, surround_rgb.shape[1] - 2 * margin_px)
    if (inner[0] * factor, inner[1] * factor) != (h, w):
        raise ValueError(f"the surround's frame part ({inner[1]}x{inner[0]} px) times {factor} "
                         f"must be the frame's {w}x{h} px")
    canvas = np.repeat(np.repeat(np.asarray(surround_rgb, np.float32), factor, axis=0),
                       factor, axis=1)
    m = margin_px * factor
    canvas[m:m + h, m:m + w] = frame_rgb
    return canvas


def _surround(context: FigureContext, pitch_arcmin: float):
    """The night road's surround for the scatter: :data:`SURROUND_MARGIN_DEG` beyond the frame
    at :data:`SURROUND_PITCH_ARCMIN`, and its pixels' size in the frame's."""
    factor = round(SURROUND_PITCH_ARCMIN / pitch_arcmin)
    margin = math.ceil(SURROUND_MARGIN_DEG * 60.0 / SURROUND_PITCH_ARCMIN)
    render = context.render("night-road", layers=1, coarser=COARSER * factor,
                            overscan_px=margin)
    return render, factor


def _write(path: Path, rgb) -> Path:
    from vrr.io.png import write_png
    from vrr.io.tonemap import NIGHT_ADAPTING_CD_M2

    return write_png(path, rgb, tone="photographic", adapting_cd_m2=NIGHT_ADAPTING_CD_M2)


def make(context: FigureContext) -> list[Path]:
    from vrr.layered.scatter import scatter_light

    render = context.render("night-road", layers=1, coarser=COARSER)
    surround, factor = _surround(context, render.pitch_arcmin)
    folder = context.folder()
    frame = render.rgb
    panels = [Panel("pinhole render (no eye)\ntone: Reinhard global, L_a = 1 cd/m²",
                    _write(folder / "pinhole.png", frame))]
    eyes = []
    for stem, eye, from_scene in night_eyes():
        seen_eye = _with_scene_pupil(eye, frame, render.pitch_arcmin) if from_scene else eye
        eyes.append(seen_eye)
        glare = seen_eye.glare_spread
        # the optics on the frame, then the scatter of the frame and its surround (the lamps
        # overhead and beside the road, outside the frame, veil it too)
        optical = context.see(render, seen_eye, FOCUS, scatter=False)
        seen = scatter_light(surround_canvas(optical, surround.rgb, factor, surround.overscan_px),
                             glare, pitch_arcmin=render.pitch_arcmin,
                             margin_px=factor * surround.overscan_px)
        note = f"log s {glare.straylight_log_s:.2f}, scatters {glare.scattered_fraction:.0%}"
        panels.append(Panel(view_label(seen_eye, "infinity", "vrr + CIE 146 scatter"),
                            _write(folder / f"{stem}.png", seen), note))
    panels.append(Panel("glare: point-source veil vs CIE 146", _glare_panel(
        folder / "glare.png", eyes, render.pitch_arcmin), ""))
    around = f"{SURROUND_MARGIN_DEG:g}° around it ({SURROUND_PITCH_ARCMIN:g}′ pixels)"
    sheet = context.sheet(panels, render, title=TITLE, scope="Optics and intraocular scatter",
                          detail=f" over 21°×12°; scatter from the frame and {around}; "
                                 "luminance in cd/m² (sky 0.003, lamps 1e4, headlamps 1e5)")
    return [sheet, *(p.path for p in panels)]


def _glare_panel(path: Path, eyes, pitch_arcmin: float) -> Path:
    """``L_veil / E_glare`` of a point source through each eye, with the CIE curves."""
    import vrr
    from vrr.optics.scatter import GlareSpread

    radius_deg = 12.5
    n = 2 * int(math.ceil(radius_deg * 60.0 / pitch_arcmin)) + 1
    rgb = np.zeros((n, n, 3), np.float32)
    rgb[n // 2, n // 2] = 1.0
    depth = np.full((n, n), 100.0, np.float32)
    e_glare = math.radians(pitch_arcmin / 60.0) ** 2
    k = np.arange(1, n // 2 + 1)
    theta = k * pitch_arcmin / 60.0
    plt = pyplot()
    figure, axes = plt.subplots(figsize=(5.2, 4.0))
    for eye in eyes:
        seen = vrr.simulate(rgb, depth, eye, focus_distance_m=math.inf, pitch_arcmin=pitch_arcmin,
                            progress=False)[..., 1]
        c = n // 2
        veil = (seen[c, c + k] + seen[c, c - k] + seen[c + k, c] + seen[c - k, c]) / 4.0
        axes.loglog(theta, np.maximum(veil / e_glare, 1e-6), label=eye.name, lw=1.4)
    fine = np.geomspace(0.1, radius_deg, 200)
    for age in (25.0, 70.0):
        cie = GlareSpread.from_age(age).deg_sr(fine)
        axes.fill_between(fine, 0.9 * cie, 1.1 * cie, color="0.8", lw=0)
        axes.loglog(fine, cie, "k--", lw=0.9, label=f"CIE 146 General, age {age:g} (±10 %)")
    axes.set_xlim(0.3, radius_deg)
    axes.set_ylim(1e-2, 1e3)
    axes.set_xlabel("angle from the source, degrees")
    axes.set_ylabel("L_veil / E_glare, sr⁻¹")
    axes.legend(fontsize=6.5, loc="lower left")
    axes.grid(True, which="both", lw=0.3, alpha=0.5)
    figure.tight_layout()
    return save_figure(figure, path)
