"""``occlusion``: one depth edge three ways — the RAYS sum, vrr's occlusion-aware result, the eye.

The cubes seen by an aberration-free, non-chromatic 3 mm eye focused on the far (blue) cube, so
the near white cube's edge, 7.5 D out of focus, spreads over the cubes behind it. Both vrr
results use geometric PSFs, the ray-traced eye's physics (rays through the pupil, no
diffraction), so the comparison sees only the compositing: the RAYS sum ``Σ PSF_k * layer_k``
darkens and haloes the edge where the blurred front hides nothing; vrr composites the planes
back to front with their blurred coverage and the depth-peeled surface behind. The ray-traced
eye (:func:`vrr.render_scene` with ``eye=``) is the ground truth; each result's PSNR and SSIM
against it (as displayed) are in its title and in ``occlusion/scores.csv``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from vrr.figures.context import FigureContext, view_label
from vrr.figures.sheet import Panel, pinhole_panel, write_panel
from vrr.io.atomic import write_csv_rows

__all__ = ["TITLE", "FOCUS", "PUPIL_MM", "make"]

TITLE = "one depth edge: the RAYS sum, vrr's occlusion-aware compositing and the ray-traced eye"
#: The cube focused on, and the pupil, mm.
FOCUS = "blue"
PUPIL_MM = 3.0


def _geometric_kernels(eye, pitch_arcmin: float):
    """One geometric PSF per plane for all three channels.

    Exact for this eye: without chromatic aberration and without diffraction the ray-slope
    histogram does not depend on the wavelength, so the engine's nine per-channel wavelengths
    would compute the same PSF nine times.
    """
    import numpy as np

    import vrr

    def kernels(defocus_dpt: float):
        return np.stack([vrr.psf(eye, defocus_dpt=defocus_dpt, pitch_arcmin=pitch_arcmin,
                                 method="geometric")] * 3)

    return kernels


def _noise(render) -> str:
    """A render's estimated noise: fresh (``render.noise``) or read back from its EXR header."""
    db = render.attributes.get("vrr.noise_psnr_db") if render.noise is None else \
        render.noise.psnr_db
    return "not recorded" if db is None else f"{float(db):.1f} dB"


def make(context: FigureContext) -> list[Path]:
    import vrr
    from vrr.quality import display_scores

    render = context.render("cubes")
    focus_m = render.targets[FOCUS]
    eye = dataclasses.replace(vrr.load_eye("emmetrope", pupil_diameter_mm=PUPIL_MM),
                              chromatic=False)
    truth = context.ray_traced("cubes", eye="emmetrope", focus_distance_m=focus_m,
                               pupil_diameter_mm=PUPIL_MM, chromatic=False)
    folder = context.folder()
    where = f"{FOCUS} cube ({focus_m:.2g} m)"
    panels = [pinhole_panel(folder, render.rgb)]
    rows = []
    for mode, compositing in (("RAYS sum", "sum"), ("vrr occlusion + layer behind", "occlusion")):
        seen = context.see(render, eye, repr(focus_m), compositing=compositing,
                           kernels=_geometric_kernels(eye, render.pitch_arcmin))
        psnr, ssim = display_scores(seen, truth.rgb)
        name = f"{compositing}.png"
        rows.append({"panel": name, "mode": mode, "psnr_db": round(psnr, 4),
                     "ssim": round(ssim, 6)})
        panels.append(Panel(view_label(eye, where, f"{mode}, geometric PSFs")
                            + f"\nvs eye: PSNR {psnr:.1f} dB, SSIM {ssim:.3f}",
                            write_panel(folder / name, seen)))
    panels.append(Panel(view_label(eye, where, f"ray-traced eye, {context.size.truth_spp} spp")
                        + f"\n(the ground truth; noise {_noise(truth)})",
                        write_panel(folder / "ray_traced.png", truth.rgb)))
    table = folder / "scores.csv"
    write_csv_rows(table, rows)
    for row in rows:
        context.say(f"{row['mode']}: PSNR {row['psnr_db']:.2f} dB, SSIM {row['ssim']:.4f} "
                    "against the ray-traced eye")
    context.say(f"noise (estimated PSNR against converged): pinhole input {_noise(render)}, "
                f"ray-traced truth {_noise(truth)}")
    sheet = context.sheet(panels, render, title=TITLE,
                          detail=f", non-chromatic eye. Render noise: input {_noise(render)}, "
                                 f"truth {_noise(truth)}")
    return [sheet, table, *(p.path for p in panels)]
