"""An eye's line of sight: where its PSF's centroid lies, and the eye for a view turned by it.

An aberrated eye moves the whole image: the centroid of its PSF (geometric or wave, the same)
is the pupil-averaged wavefront slope ``⟨∇W⟩ = ∫ A² ∇W dA / ∫ A² dA`` (the "G-tilt"; ``A²``
the Stiles-Crawford intensity), the same at every defocus and wavelength (defocus,
astigmatism and every mode with ``m ≠ ±1`` average to zero slope over the disk). It is not the
Zernike tilt: coma ``c(3,±1)`` moves the centroid by ``2√2 c / R`` (its ``3ρ³ − 2ρ`` only
removes the least-squares tilt), so a coma given over 7 mm and viewed over 3.8 mm shifts a
sharp image by part of a pixel (``lasik-night``: 0.446 px down at 0.5′).

A blur kernel moves a pixel image by a fraction of a pixel only approximately: sharp, in-focus
texture is under-sampled at 0.5′ (a 3.8 mm pupil passes 2 c/arcmin, twice Nyquist), so no
kernel resamples it exactly. The exact way is to render the pinhole input with its view
shifted by the eye's line of sight (:func:`line_of_sight_arcmin`;
``vrr.render_scene(view_shift_arcmin=)``, ``vrr render --line-of-sight``) and to simulate with
the eye whose slope is moved back by the same angle (:func:`eye_for_shifted_view`;
``vrr.simulate(view_shift_arcmin=)``, which an EXR's ``vrr.view_shift_arcmin`` attribute sets
in ``vrr simulate``). A pure shift of the wavefront is a pure shift of every PSF, so the pair
changes nothing but where the resampling happens: in the renderer, exactly.

Axes: a view shift ``(right, down)`` arcmin moves the image's content to the patient's right
and down (columns increase to the right, rows downward; the sign chain of
:mod:`vrr.pointspread`: a slope ``s`` lands at column ``centre − s_x / pitch``, row
``centre − s_y / pitch``), so the eye's own shift is ``(−⟨∂W/∂x⟩, −⟨∂W/∂y⟩)``.
"""

from __future__ import annotations

import dataclasses

from vrr.checks import finite
from vrr.optics.eye import Eye
from vrr.optics.pupil import disk_rule, stiles_crawford_amplitude
from vrr.units import ARCMIN_RAD

__all__ = ["mean_slope_rad", "line_of_sight_arcmin", "eye_for_shifted_view", "view_shift_pair"]

#: Gauss-Legendre nodes in ``ρ²`` of the pupil average (:func:`vrr.optics.pupil.disk_rule`):
#: exact for the slopes of a Zernike expansion of order up to about twice this, and for a
#: Stiles-Crawford weight ``10^(−ρ r²)`` (smooth in ``r²``) far below float64's rounding at
#: ρ ≤ 0.1 mm⁻².
_RADIAL_NODES = 48
#: OSA indices of the tilts: ``j = 1`` is ``Z(1,−1) = 2ρ sin θ`` (y), ``j = 2`` ``Z(1,1)`` (x).
_TILT_Y_J, _TILT_X_J = 1, 2


def mean_slope_rad(eye: Eye) -> tuple[float, float]:
    """The pupil-averaged slope ``(⟨∂W/∂x⟩, ⟨∂W/∂y⟩)`` of the eye's viewing wavefront, rad (OSA).

    Weighted by the Stiles-Crawford intensity; the PSF's centroid (module notes).
    """
    wavefront = eye.viewing_wavefront
    radius = wavefront.pupil_radius_mm
    xs, ys, weights = disk_rule(_RADIAL_NODES, 2 * _RADIAL_NODES + 8)
    x, y = radius * xs, radius * ys
    gx, gy = wavefront.slopes(x, y)
    weights = weights * stiles_crawford_amplitude(x * x + y * y, eye.stiles_crawford_rho) ** 2
    total = float(weights.sum())
    return float((weights * gx).sum() / total), float((weights * gy).sum() / total)


def line_of_sight_arcmin(eye: Eye) -> tuple[float, float]:
    """How far the eye moves the image, ``(right, down)`` arcmin (patient's view; module notes).

    The view shift to render an input with (``vrr.render_scene(view_shift_arcmin=)``).

    Examples
    --------
    >>> from vrr.optics.wavefront import Wavefront
    >>> eye = Eye(Wavefront({2: 1.0}, 6.0))   # c(1,1) = +1 µm: slope 2/3 mrad toward OSA +x
    >>> [round(v, 3) for v in line_of_sight_arcmin(eye)]   # OSA +x is the patient's left
    [-2.292, 0.0]
    """
    gx, gy = mean_slope_rad(eye)
    return -gx / ARCMIN_RAD + 0.0, -gy / ARCMIN_RAD + 0.0


def view_shift_pair(value: object, name: str = "view_shift_arcmin") -> tuple[float, float]:
    """``value`` as a finite ``(right, down)`` pair of arcmin, or a clear error naming ``name``."""
    try:
        right, down = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a (right, down) pair of arcmin, got {value!r}") from None
    return finite(right, f"{name}[0]"), finite(down, f"{name}[1]")


def eye_for_shifted_view(eye: Eye, view_shift_arcmin: object) -> Eye:
    """The eye to simulate an input rendered with its view shifted by ``view_shift_arcmin``.

    Its viewing wavefront gets the linear term that moves every PSF back by the shift
    (``(right, down)`` arcmin, module notes): ``c(1,1)`` and ``c(1,−1)`` change by
    ``R · angle / 2`` (``Z(1,±1) = 2ρ·(cos, sin)``, slope ``2 c / R``); everything else is
    the same eye. ``eye_for_shifted_view(eye, line_of_sight_arcmin(eye))`` is the eye whose
    PSFs are centred.
    """
    right, down = view_shift_pair(view_shift_arcmin)
    if right == 0.0 and down == 0.0:
        return eye
    wavefront = eye.viewing_wavefront
    # µm per rad of slope: W = c · 2 x / R (x, R in mm) has slope 2 c / R µm/mm = 2e-3 c / R rad
    per_rad = 0.5 * wavefront.pupil_radius_mm * 1e3
    coefficients = wavefront.coefficients_um
    tilt_x = float(coefficients[_TILT_X_J]) if coefficients.size > _TILT_X_J else 0.0
    tilt_y = float(coefficients[_TILT_Y_J]) if coefficients.size > _TILT_Y_J else 0.0
    # the content moves right (down) by -slope_x (-slope_y): moving it back adds the shift
    shifted = wavefront.replace({_TILT_X_J: tilt_x + right * ARCMIN_RAD * per_rad,
                                 _TILT_Y_J: tilt_y + down * ARCMIN_RAD * per_rad})
    return dataclasses.replace(eye, wavefront=shifted, pupil_diameter_mm=eye.pupil_diameter_mm)
