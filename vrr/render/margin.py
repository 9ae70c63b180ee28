"""The margin a render needs beyond the frame so that blur near its edges is exact (``--overscan
auto``).

What the eye sees at the frame's edge depends on what lies beyond it: a ray through the rim of
a pupil of diameter ``p`` looks past a pixel by the blur radius ``p · |v − v_s| / 2`` (radians;
:func:`vrr.layered.planes.blur_angle_rad`), for a surface at vergence ``v`` and an eye focused on
``v_s``. The layered simulation of an EXR is exact up to the frame's edge when the EXR's margin
holds the largest such radius.

:func:`auto_margin` finds it for a scene: the nearest and farthest vergences it shows
(``v_near`` clamped to the simulation's ``max_dpt``, ``v_far`` 0 D where the sky is seen) from
a depth probe (one pinhole ray per :data:`PROBE_STRIDE_PX` × :data:`PROBE_STRIDE_PX` pixels,
:func:`vrr.render.camera.depth_layers`), the focus range of the simulation (the eye's sharp
vergence anywhere in ``[0, max_dpt]``: focused from infinity to 0.1 m, or a refractive error
that puts it there), so the largest defocus is ``max(v_near, max_dpt − v_far)``, and a pupil of
:data:`DEFAULT_MAX_PUPIL_MM` (the largest a dark-adapted young eye opens to; ``--max-pupil``).
A scene at one distance (a chart) still gets the margin a blurred view of it needs. The probe covers
the frame plus the margin
found so far, and is repeated until the margin stops growing, so a ground plane that comes
nearer below the frame is seen as it is. ``margin = ceil(radius / pitch) + 1`` px (one pixel for
the bilinear splat of the geometric PSF).

The margin is capped where simulating the rendered EXR at that blur would exceed vrr's memory
budget (:func:`vrr.layered.estimate_memory_bytes` against :func:`vrr.memory.budget_bytes`), with
a warning that names the sizes. The ray-traced eye (``vrr_eye``) sees beyond the frame by itself
and needs no margin.

A sharp vergence below 0 D (an uncorrected hyperope focused at infinity) or a larger ``max_dpt``
needs more; :func:`vrr.simulate` then warns with the width of the border that stays approximate.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from vrr.checks import positive
from vrr.layered import estimate_memory_bytes
from vrr.layered.planes import blur_angle_rad
from vrr.memory import budget_bytes
from vrr.units import ARCMIN_RAD

__all__ = [
    "DEFAULT_MAX_PUPIL_MM",
    "MAX_DPT",
    "PROBE_STRIDE_PX",
    "Margin",
    "auto_margin",
    "fitting_margin_px",
    "margin_px",
]

#: Pupil the automatic margin is sized for, mm: the widest a young dark-adapted pupil opens.
DEFAULT_MAX_PUPIL_MM = 8.0
#: One probe ray per this many pixels along each axis (1/16 of the pixels: the probe costs
#: about 1/1000 of a 64-spp render).
PROBE_STRIDE_PX = 4
#: Vergence range the margin is sized for, D: a focus anywhere from infinity to 10 cm (the near
#: point of a young eye) and scene vergences up to the same 10 D. (``vrr.simulate``'s default
#: ``max_dpt="auto"`` follows the nearest depth present; a scene nearer than 10 cm gets the
#: margin of 10 cm, and the simulation's approximate-border warning says so.)
MAX_DPT = 10.0
#: Probe rounds at most (the margin grows geometrically towards its fixed point; in practice
#: 2-5 rounds, or it reaches the ``MAX_DPT`` bound).
_MAX_ROUNDS = 12


@dataclass(frozen=True)
class Margin:
    """The margin :func:`auto_margin` chose, and why."""

    overscan_px: int  #: the margin to render, px on every side
    needed_px: int  #: what the largest blur needs (more than ``overscan_px`` when capped)
    near_dpt: float  #: nearest vergence seen (clamped to ``MAX_DPT``), D
    far_dpt: float  #: farthest vergence seen (0 for the sky), D
    max_pupil_diameter_mm: float  #: pupil it is sized for, mm
    reason: str = ""  #: why it is smaller than ``needed_px`` (empty when it is not)

    def describe(self) -> str:
        """One line for the EXR's ``vrr.overscan`` attribute and the command line."""
        text = (f"auto: {self.overscan_px} px for pupil {self.max_pupil_diameter_mm:g} mm, scene "
                f"{self.far_dpt:.3g}-{self.near_dpt:.3g} D, focus 0-{MAX_DPT:g} D")
        return text + (f" ({self.reason})" if self.reason else "")


def margin_px(max_defocus_dpt: float, max_pupil_diameter_mm: float, pitch_arcmin: float) -> int:
    """Margin holding the blur radius of ``max_defocus_dpt`` through a pupil, px.

    ``ceil(blur_angle_rad(p, Δ) / 2 / pitch) + 1`` (see the module notes); 0 for a blur radius
    under half a pixel.

    Examples
    --------
    >>> margin_px(9.0, 6.0, 0.5)  # the issue's 6 mm pupil 9 D out of focus: 186 px of blur
    187
    """
    pitch = positive(pitch_arcmin, "pitch_arcmin")
    radius_rad = 0.5 * blur_angle_rad(positive(max_pupil_diameter_mm, "max_pupil_diameter_mm"),
                                      max_defocus_dpt)
    radius_px = radius_rad / (pitch * ARCMIN_RAD)
    if radius_px < 0.5:  # the blur stays inside its own pixel (and float32 depths' round-off)
        return 0
    return math.ceil(radius_px - 1e-9) + 1


def fitting_margin_px(frame_w: int, frame_h: int, needed_px: int, budget: float) -> int:
    """Largest margin ``<= needed_px`` whose simulation at the blur of ``needed_px`` fits
    ``budget``.

    The simulation's peak memory (:func:`vrr.layered.estimate_memory_bytes`, occlusion
    compositing) for the frame plus margin, with PSFs of ``2 needed_px + 1`` px; -1 when even
    no margin fits (the simulation itself will then refuse, with its own message).
    """
    n_max = 2 * needed_px + 1

    def fits(m: int) -> bool:
        shape = (frame_h + 2 * m, frame_w + 2 * m)
        return estimate_memory_bytes(shape, n_max, "occlusion") <= budget

    if fits(needed_px):
        return needed_px
    if not fits(0):
        return -1
    low, high = 0, needed_px  # fits(low), not fits(high)
    while high - low > 1:
        mid = (low + high) // 2
        low, high = (mid, high) if fits(mid) else (low, mid)
    return low


def _probe_vergence(scene, pose, full_w: int, full_h: int, pitch_arcmin: float, near_clip: float
                    ) -> tuple[float, float]:
    """Farthest and nearest vergence (D) seen by pinhole rays over a ``full_w × full_h`` field."""
    import mitsuba as mi

    from vrr.render import camera
    from vrr.render.plugins import plugin_class

    probe_w = max(2, math.ceil(full_w / PROBE_STRIDE_PX) + 1)
    probe_h = max(2, math.ceil(full_h / PROBE_STRIDE_PX) + 1)
    # the same horizontal field; the extra row and column keep the probe's edge rays at or
    # beyond the field's edges
    fov_x = camera.fov_x_for_pitch_deg(full_w, pitch_arcmin)
    sensor = mi.load_dict(camera.sensor_dict(pose, probe_w, probe_h, fov_x, near_clip, 1, None))
    (depth,) = camera.depth_layers(scene, sensor, pose, probe_w, probe_h, 1,
                                   plugin_class("vrr_peel"))
    depth = np.asarray(depth, dtype=np.float64)
    hit = np.isfinite(depth) & (depth > 0.0)
    far = 0.0 if not hit.all() else float(1.0 / depth.max())
    near = float(1.0 / depth[hit].min()) if hit.any() else 0.0
    return far, near


def auto_margin(
    scene,
    pose: np.ndarray,
    frame_w: int,
    frame_h: int,
    pitch_arcmin: float,
    near_clip: float,
    *,
    max_pupil_diameter_mm: float = DEFAULT_MAX_PUPIL_MM,
    stacklevel: int = 2,
) -> Margin:
    """The margin a pinhole render of ``scene`` needs for exact blur up to its edges.

    Parameters
    ----------
    scene
        A loaded Mitsuba scene (current variant).
    pose : (4, 4) array
        The eye's camera-to-world transform.
    frame_w, frame_h : int
        The frame, px.
    pitch_arcmin : float
        Pixel pitch at the image centre, arcmin.
    near_clip : float
        The sensor's near clip, m.
    max_pupil_diameter_mm : float, default 8
        Largest pupil the margin must serve, mm.
    stacklevel : int, default 2
        Of the warning when the margin is capped, counted from the caller.

    Returns
    -------
    Margin

    Warns
    -----
    UserWarning
        When the memory budget caps the margin below what the blur needs.
    """
    pupil = positive(max_pupil_diameter_mm, "max_pupil_diameter_mm")
    margin, rounds = 0, 0
    while True:
        far, near = _probe_vergence(scene, pose, frame_w + 2 * margin, frame_h + 2 * margin,
                                    pitch_arcmin, near_clip)
        near = min(near, MAX_DPT)
        far = min(far, near)
        # the eye's sharp vergence anywhere in [0, MAX_DPT] (see the module notes)
        needed = margin_px(max(near, MAX_DPT - far), pupil, pitch_arcmin)
        rounds += 1
        # nothing can need more than the whole 0 … MAX_DPT range
        if needed <= margin or rounds >= _MAX_ROUNDS or near >= MAX_DPT or far == 0.0:
            needed = max(needed, margin)
            break
        margin = needed
    budget = budget_bytes()
    fitting = fitting_margin_px(frame_w, frame_h, needed, budget)
    if fitting >= needed:
        return Margin(needed, needed, near, far, pupil)
    chosen = max(fitting, 0)
    reason = (f"capped from {needed} px: simulating "
              f"{frame_w + 2 * needed}x{frame_h + 2 * needed} px "
              f"would exceed the {budget / (1 << 30):.1f} GiB memory budget")
    warnings.warn(
        f"overscan auto: the blur of a {pupil:g} mm pupil over {far:.3g}-{near:.3g} D needs a "
        f"{needed}-px margin, but simulating the {frame_w + 2 * needed}x{frame_h + 2 * needed} px "
        f"result would exceed the memory budget of {budget / (1 << 30):.1f} GiB (vrr.memory); "
        f"rendering a {chosen}-px margin, so the outer {needed - chosen} px of the frame stay "
        f"approximate. Raise VRR_MEMORY_GB, give a smaller --max-pupil, or choose --overscan PX",
        UserWarning,
        stacklevel=stacklevel + 1,
    )
    return Margin(chosen, needed, near, far, pupil, reason)
