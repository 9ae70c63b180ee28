"""Stratification by vergence: which dioptric planes an image is split into, and with what weight.

Planes
------
RAYS (Barsky 2004, §5.4-5.5) cuts the scene into 41 planes of constant vergence ``1/Z``,
0 D (infinity) to 10 D (0.1 m) in 0.25 D steps. The step comes from the just-noticeable blur:
a blur circle of angle ``θ = p · ΔD`` (pupil diameter ``p`` in metres, vergence error ``ΔD``)
is invisible to a 20/20 observer below ``θ = 1′ = 2.9e-4 rad``; with a 2.4 mm daylight pupil
that is ``ΔD ≈ 0.12 D``. Rounding a depth to the nearest plane errs by at most half a step, so
the step is twice that, ``2 θ / p ≈ 0.24 D``, which RAYS rounds to 0.25 D.
:func:`jnd_step_dpt` derives the step the same way for any pupil and rounds it to the nearest
power-of-two fraction of a dioptre (on a log scale, as 0.24 → 0.25); the powers of two nest,
so a finer step holds every plane of a coarser one.

vrr places the planes on the lattice ``v_s + k · step`` anchored at the vergence ``v_s`` that is
actually sharp (:func:`plane_vergences`), so the plane the eye focuses on is rendered exactly
and every plane's defocus is a whole number of steps (the PSF cache is shared across focus
distances). The range ``[0, max_dpt]`` is closed by planes at exactly 0 D and ``max_dpt``.
Focused at infinity with ``step = 0.25`` and ``max_dpt = 10`` this is exactly RAYS's 41 planes.

A lattice finer near the focus
------------------------------
A uniform step is set by the largest blur error it may cause, ``p · step / 2``; but a pixel
between two planes gets a *blend* of their PSFs, and how far that blend is from the PSF at its
own vergence depends on how much the two PSFs differ relative to their size: for blur growing
as ``p · |v − v_s|``, about ``step / |v − v_s|`` (Weber's fraction of the blur). Far from the
focus a 0.25 D step is a small relative change; next to it a sharp PSF is blended with one
0.25 D out, a blur whose shape is not the midway one's (on the report corpus this was
s2026-006's error: interior ``1 − SSIM`` 0.034 at a uniform 0.25 D step, 0.007 at 0.125 D).
:func:`plane_vergences` with ``finest_dpt`` keeps the relative step at most
:data:`WEBER_FRACTION` ``= 1/2`` (the uniform 0.25 D lattice's own value two steps from the
focus), down to a floor ``finest_dpt`` next to the focus: each finer step ``s`` (halving from
``step_dpt`` down to ``finest_dpt``) adds its lattice points within ``|v − v_s| ≤ 2 s /``
:data:`WEBER_FRACTION` of the focus. The steps nest (``s`` a power-of-two fraction of
``step_dpt``), every plane's defocus is a whole number of ``finest_dpt`` (the PSF cache still
holds across focus distances), and beyond ``2 step_dpt /`` :data:`WEBER_FRACTION` the lattice is
the uniform one. :func:`auto_steps_dpt` gives ``step_dpt="auto"``'s pair: RAYS's 0.25 D away
from the focus (or the pupil's :func:`jnd_step_dpt` if coarser) and, next to it, the pupil's
:func:`jnd_step_dpt`, at most half RAYS's step. 0.25 D with a 0.125 D floor adds four planes
(``v_s ± 0.125`` and ``v_s ± 0.375`` D), a 0.0625 D floor eight.

Weights
-------
A pixel at vergence ``v`` between planes ``p_i ≤ v < p_{i+1}`` gives weight
``1 − t`` to plane ``i`` and ``t = (v − p_i) / (p_{i+1} − p_i)`` to plane ``i + 1``
(:func:`split`), so its blur varies continuously with depth (no bands along a slanted road).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import numpy.typing as npt

from vrr.checks import positive
from vrr.units import ARCMIN_RAD

__all__ = [
    "blur_angle_rad",
    "JND_ANGLE_ARCMIN",
    "RAYS_PUPIL_MM",
    "jnd_step_dpt",
    "auto_steps_dpt",
    "RAYS_STEP_DPT",
    "WEBER_FRACTION",
    "plane_vergences",
    "vergence_from_depth",
    "split",
]

#: Smallest blur a 20/20 observer notices, arcmin (RAYS §5.5).
JND_ANGLE_ARCMIN = 1.0
#: RAYS's typical daylight pupil, mm (their reference [19]).
RAYS_PUPIL_MM = 2.4


def blur_angle_rad(pupil_diameter_mm: float, defocus_dpt: float) -> float:
    """Angular diameter of the geometric blur disk of an aberration-free eye, radians.

    ``p · |Δ|`` for a pupil of diameter ``p`` (m) and a vergence error ``Δ`` (D): seen from the
    eye, the blur on the object has the pupil's diameter (RAYS §6.1).
    """
    return pupil_diameter_mm * 1e-3 * abs(defocus_dpt)


def jnd_step_dpt(pupil_diameter_mm: float, *, angle_arcmin: float = JND_ANGLE_ARCMIN) -> float:
    """Plane spacing from the just-noticeable-blur argument of RAYS, for any pupil, D.

    ``2 θ / p`` (the largest rounding error, half a step, equals the just-noticeable vergence
    error ``θ / p``), rounded to the nearest power of two on a log scale. 2.4 mm → 0.25 D
    (RAYS's choice), 3 mm → 0.25 D, 6 mm → 0.125 D, 7 mm → 0.0625 D.

    Raises
    ------
    ValueError
        For a pupil or angle that is not a finite number > 0.
    """
    pupil = positive(pupil_diameter_mm, "pupil_diameter_mm")
    angle = positive(angle_arcmin, "angle_arcmin")
    # the vergence error whose blur (blur_angle_rad) is twice the just-noticeable angle
    exact = 2.0 * angle * ARCMIN_RAD / (pupil * 1e-3)
    return float(2.0 ** round(math.log2(exact)))


#: RAYS's plane step, D (their §5.5; :func:`jnd_step_dpt` of :data:`RAYS_PUPIL_MM`).
RAYS_STEP_DPT = 0.25
#: Largest step between neighbouring planes relative to their defocus ``|v − v_s|`` on a
#: lattice with ``finest_dpt`` (:func:`plane_vergences`): the uniform 0.25 D lattice's own value
#: two steps from the focus, where its blur changes by a half between planes.
WEBER_FRACTION = 0.5


def auto_steps_dpt(pupil_diameter_mm: float) -> tuple[float, float]:
    """``step_dpt="auto"``'s ``(step_dpt, finest_dpt)`` for a pupil, D (the module notes).

    Away from the focus RAYS's :data:`RAYS_STEP_DPT`, or the pupil's :func:`jnd_step_dpt` where
    that is coarser (a pupil under ~1.7 mm); next to it the pupil's :func:`jnd_step_dpt`, at most
    half of that step. 3 mm → (0.25, 0.125), 5 mm → (0.25, 0.125), 7 mm → (0.25, 0.0625).

    Raises
    ------
    ValueError
        For a pupil that is not a finite number > 0.
    """
    jnd = jnd_step_dpt(pupil_diameter_mm)
    step = max(RAYS_STEP_DPT, jnd)
    return step, min(jnd, 0.5 * step)


#: Most dioptric planes a simulation may use: 0.01 D over 10 D, six times finer than the finest
#: ``jnd_step_dpt`` (0.0625 D); more is a typo (``--step 1e-6``), not a finer simulation.
MAX_PLANES = 1002


def plane_vergences(sharp_dpt: float, step_dpt: float, max_dpt: float, *,
                    finest_dpt: float | None = None) -> npt.NDArray[np.float64]:
    """Vergences of the dioptric planes, ascending (far to near), D.

    Parameters
    ----------
    sharp_dpt : float
        Vergence that is in focus, D (may lie outside ``[0, max_dpt]``, e.g. a hyperope
        focused at infinity has it below 0).
    step_dpt : float
        Plane spacing, D (> 0); with ``finest_dpt``, the spacing away from the focus.
    max_dpt : float
        Nearest vergence represented, D (> 0).
    finest_dpt : float, optional
        The spacing next to the focus, D: ``step_dpt / 2**n``; each finer step ``s`` adds its
        lattice points within ``2 s /`` :data:`WEBER_FRACTION` of ``sharp_dpt`` (the module
        notes). None (or ``step_dpt``): a uniform lattice.

    Raises
    ------
    ValueError
        For more than :data:`MAX_PLANES` planes, or a ``finest_dpt`` that is not ``step_dpt``
        over a power of two.

    Returns
    -------
    ndarray
        ``0``, the lattice points strictly inside ``(0, max_dpt)``, and ``max_dpt``;
        consecutive planes are at most ``step_dpt`` apart, and every plane but the two ends is
        a whole number of ``finest_dpt`` (or ``step_dpt``) from ``sharp_dpt``.
    """
    levels = _finer_levels(step_dpt, finest_dpt)
    # each finer level adds at most 2 * (2 / WEBER_FRACTION) points
    planes = math.floor(max_dpt / step_dpt) + 2 + levels * (4 * round(1 / WEBER_FRACTION) + 1)
    if planes > MAX_PLANES:  # refused before anything is allocated (a PSF and a blur each)
        raise ValueError(
            f"step_dpt {step_dpt:g} D over max_dpt {max_dpt:g} D makes about {planes} dioptric "
            f"planes, more than the {MAX_PLANES} vrr allows; use step_dpt "
            f"{max_dpt / (MAX_PLANES - 2):.2g} or more"
        )
    k_lo = math.ceil((0.0 - sharp_dpt) / step_dpt - 1e-9)
    k_hi = math.floor((max_dpt - sharp_dpt) / step_dpt + 1e-9)
    # offsets from the focus in whole finest steps, so that equal defocus is equal exactly
    unit = step_dpt / 2**levels
    offsets = [2**levels * np.arange(k_lo, k_hi + 1)]
    for n in range(1, levels + 1):  # the step s = step_dpt / 2**n, within 2 s / w of the focus
        reach = round(2.0 / WEBER_FRACTION)
        offsets.append(2 ** (levels - n) * np.arange(-reach, reach + 1))
    lattice = sharp_dpt + unit * np.unique(np.concatenate(offsets)).astype(np.float64)
    # snap lattice points within round-off of the ends onto them
    tol = 1e-9 * max(1.0, max_dpt)
    inner = lattice[(lattice > tol) & (lattice < max_dpt - tol)]
    return np.concatenate(([0.0], inner, [float(max_dpt)]))


def _finer_levels(step_dpt: float, finest_dpt: float | None) -> int:
    """``n`` with ``finest_dpt = step_dpt / 2**n`` (0 for None)."""
    if finest_dpt is None:
        return 0
    ratio = step_dpt / positive(finest_dpt, "finest_dpt")
    n = round(math.log2(ratio)) if ratio >= 1.0 else -1
    if n < 0 or abs(ratio - 2.0**n) > 1e-9 * ratio:
        raise ValueError(f"finest_dpt must be step_dpt ({step_dpt:g} D) over a power of two, "
                         f"got {finest_dpt!r}")
    return n


def vergence_from_depth(
    depth_m: npt.ArrayLike, max_dpt: float, *, name: str = "depth_m", stacklevel: int = 2
) -> npt.NDArray[np.float64]:
    """Vergence ``1/Z`` in D from depth in metres (+inf = sky = 0 D), clamped to ``max_dpt``.

    Raises
    ------
    ValueError
        For NaN, zero or negative depths (naming ``name``, the count and the first pixel).

    Warns
    -----
    UserWarning
        When pixels nearer than ``1 / max_dpt`` are clamped to it.
    """
    depth = np.asarray(depth_m, dtype=np.float64)
    bad = ~(depth > 0.0)  # catches NaN too
    if bad.any():
        first = np.unravel_index(int(np.flatnonzero(bad)[0]), depth.shape)
        value = depth[first]
        raise ValueError(
            f"{name} must be > 0 metres (+inf for sky) everywhere; {int(bad.sum())} pixel(s) "
            f"are not, the first at (row, col) {tuple(int(i) for i in first)} is {value!r}"
        )
    with np.errstate(divide="ignore"):
        vergence = 1.0 / depth
    near = vergence > max_dpt
    if near.any():
        warnings.warn(
            f"{int(near.sum())} pixel(s) of {name} are nearer than 1/max_dpt = "
            f"{1.0 / max_dpt:.4g} m and were simulated at that distance",
            UserWarning,
            stacklevel=stacklevel,
        )
        vergence = np.minimum(vergence, max_dpt)
    return vergence


def split(
    vergence: npt.ArrayLike, planes: npt.NDArray[np.float64]
) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.float64]]:
    """Linear split of each vergence between its two neighbouring planes.

    Returns
    -------
    lower : ndarray of int
        Index ``i`` of the plane at or below each vergence (``0 … len(planes) − 2``).
    t : ndarray of float
        Weight of plane ``i + 1``; plane ``i`` gets ``1 − t``. ``t`` is in ``[0, 1]``.
    """
    v = np.asarray(vergence, dtype=np.float64)
    lower = np.clip(np.searchsorted(planes, v, side="right") - 1, 0, planes.size - 2)
    t = (v - planes[lower]) / (planes[lower + 1] - planes[lower])
    return lower, np.clip(t, 0.0, 1.0)
