"""Layered vision-realistic simulation: stratify by vergence, blur each plane, composite.

``vrr.simulate(rgb, depth_m, eye, focus_distance_m=...)`` is the entry point
(:func:`vrr.layered.pipeline.simulate`). :mod:`~vrr.layered.planes` chooses the dioptric planes
and splits each pixel between two of them, :mod:`~vrr.layered.domain` says where each plane
lives in the image (its pixels listed once by :mod:`~vrr.layered.plane_pixels`),
:mod:`~vrr.layered.convolve` blurs a plane with its PSFs (on a coarser level of
:mod:`~vrr.layered.pyramid` when its blur allows),
:mod:`~vrr.layered.occlusion` composites the blurred planes (into the accumulators of
:mod:`~vrr.layered.canvas`, kept as coarse as the blur allows) back to front (or adds them, the RAYS
sum), :mod:`~vrr.layered.fill` invents the background hidden behind foreground edges,
:mod:`~vrr.layered.border` extends the image beyond the frame's edges (and says how wide a border
that leaves approximate), and
:mod:`~vrr.layered.compositing` runs the plane loop and :mod:`~vrr.layered.pipeline` turns depth,
an eye and a focus into its input (:mod:`~vrr.layered.escaped` colours what a peeled layer
found behind the farthest surface); :mod:`~vrr.layered.scatter` adds the eye's intraocular
scatter (CIE 146 glare spread) to the composited image; :mod:`~vrr.layered.subapertures`
composites by pupil cells where a surface is partly hidden by a nearer blurred one
(``subapertures="auto"`` or ``g``; ``"auto"`` only on the crops of
:mod:`~vrr.layered.crops`), :mod:`~vrr.layered.edges` finds the occluding edges
within a blur's reach (what lies behind is kept and blocks only near them), and
:mod:`~vrr.layered.level_choice` picks a plane's pyramid level before its PSFs are made (at
that level's pitch). :mod:`~vrr.layered.reference` holds
the independent checks (analytic disk PSFs, a ray-gather eye); :mod:`~vrr.layered.exr_frame`
simulates an EXR's frame with its margin (``vrr simulate`` and every sweep frame).
"""

from vrr.layered.compositing import (
    COMPOSITING_MODES,
    PlaneRecord,
    composite,
    estimate_memory_bytes,
)
from vrr.layered.pipeline import planes_for, sharp_vergence_dpt, simulate
from vrr.layered.planes import jnd_step_dpt

__all__ = [
    "simulate",
    "composite",
    "planes_for",
    "sharp_vergence_dpt",
    "jnd_step_dpt",
    "estimate_memory_bytes",
    "PlaneRecord",
    "COMPOSITING_MODES",
]
