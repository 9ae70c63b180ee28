"""The PSF engine: a :class:`~vrr.pointspread.request.PSFRequest` in, a normalised PSF out.

:func:`evaluate` chooses the method (:func:`choose_method`), the field (the geometric spread plus
the diffraction halo, grown until the light outside meets the tolerance), refuses work beyond
the memory budget (:mod:`vrr.memory`), runs the wave (:mod:`~vrr.pointspread.wave`) or
geometric (:mod:`~vrr.pointspread.geometric`) kernel, and flips the OSA-ordered result into the
patient's view. Pure: no cache here (:func:`vrr.pointspread.compute_psf` adds it). The
conventions, the methods and the field rules are stated in :mod:`vrr.pointspread`.
"""

from __future__ import annotations

import logging
import math
import time
import warnings
from typing import Any

import numpy as np

from vrr.memory import require
from vrr.pointspread import hybrid
from vrr.pointspread.geometric import (
    FIELD_MARGIN_PX,
    geometric_intensity,
    grid_size,
    rays_for_blur,
)
from vrr.pointspread.polynomial import TensorPolynomial, tensor_polynomial
from vrr.pointspread.request import (
    DEFAULT_TOLERANCE,
    MAX_SIZE_PX,
    PSFInfo,
    PSFRequest,
)
from vrr.pointspread.wave import WavePlan, plan_wave, subsamples, wave_intensity
from vrr.units import ARCMIN_RAD

__all__ = ["choose_method", "hybrid_suits", "evaluate", "planned_field_px", "planned_halo_share",
           "grown_field_px"]

logger = logging.getLogger("vrr.psf")

#: Default number of stratified pupil samples of the geometric method (RAYS used ~10⁶).
DEFAULT_RAYS = 1_000_000
#: The geometric method uses at least this many rays per pixel of its blur disk (so a 10 D,
#: 7 mm disk of 1.8e5 px is not sampled with only ~5 rays per pixel).
RAYS_PER_PIXEL = 16
#: Halo margin ``HALO_CONSTANT λ/(D tol)``: ``2/π²`` from the Airy encircled-energy asymptote.
HALO_CONSTANT = 2.0 / math.pi**2
#: ``auto`` picks geometric only when ``λ/D`` is below this many pixels.
AUTO_MAX_DIFFRACTION_PX = 1.0
#: ... and the RMS wavefront error is at least this many waves. The geometric PSF misses the
#: Fresnel ringing of the blur's edge, whose share of the light falls roughly as
#: ``1/sqrt(waves)``: ``vrr bench psf`` measures an L1 error (vs a converged wave PSF) of 0.40 at
#: 3 waves, 0.19 at 10, 0.13 at 32 and 0.11 at 50-64 waves. Below 50 waves the wave method is
#: both more accurate and about as fast, so auto keeps it; beyond, the wave method's cost grows
#: as the blur's area (at 7 mm it needs 2 GiB near 25 D) while the rays' stays flat.
AUTO_MIN_RMS_WAVES = 50.0
#: ... and the energy tolerance is at least this (geometric optics has no halo).
AUTO_MIN_TOLERANCE = 0.01
#: Field grows by at most this many re-computations to meet the tolerance.
MAX_GROWTH = 3
#: ``auto`` takes the polychromatic hybrid for a set (:func:`vrr.pointspread.psf_rgb`) asked
#: for at a pitch of at least this many arcmin (a coarse pyramid level's: the layered engine
#: measures its error per spatial frequency, :mod:`vrr.layered.pyramid`) ...
AUTO_HYBRID_MIN_PITCH_ARCMIN = 1.0
#: ... when its sharpest wavelength node's wavefront error is at least this many waves RMS ...
AUTO_HYBRID_MIN_RMS_WAVES = 15.0
#: ... and its defocus blurs over at least this radius in those pixels. Then its transfer
#: function is within :data:`AUTO_HYBRID_TRANSFER_ERROR` of the wave set's at every frequency
#: (the largest ``|DFT|`` of the two PSFs' difference; ``vrr bench simulate``'s calibration in
#: docs/guide/psf-accuracy.md: 0.004-0.008 on keratoconus at 7-10 D and 2-16′; 0.010-0.015 on
#: the 4 mm emmetrope at 4-10 D, 5-10 waves; 0.04-0.19 below 3 px), though its L1 error stays
#: 0.03-0.05: the Fresnel ringing is not averaged away by pixels a few times smaller than the
#: blur, only its effect on the transfer function is small.
AUTO_HYBRID_MIN_BLUR_PX = 4.0
#: The hybrid set's largest transfer-function error where ``auto`` takes it (above).
AUTO_HYBRID_TRANSFER_ERROR = 0.01


# ------------------------------------------------------------------------ method choice
def choose_method(
    *,
    rms_um: float,
    pupil_diameter_mm: float,
    wavelength_nm: float,
    pitch_arcmin: float,
    tolerance: float = DEFAULT_TOLERANCE,
) -> tuple[str, str]:
    """The ``auto`` criterion: ``("geometric" | "wave", reason)``; see the module notes."""
    diffraction_px = (wavelength_nm * 1e-6 / pupil_diameter_mm) / (pitch_arcmin * ARCMIN_RAD)
    rms_waves = rms_um * 1e3 / wavelength_nm
    geometric = (
        diffraction_px <= AUTO_MAX_DIFFRACTION_PX
        and rms_waves >= AUTO_MIN_RMS_WAVES
        and tolerance >= AUTO_MIN_TOLERANCE
    )
    reason = (
        f"lambda/D = {diffraction_px:.3g} px (geometric needs <= {AUTO_MAX_DIFFRACTION_PX:g}), "
        f"RMS = {rms_waves:.3g} waves (needs >= {AUTO_MIN_RMS_WAVES:g}), "
        f"tolerance {tolerance:g} (needs >= {AUTO_MIN_TOLERANCE:g})"
    )
    return ("geometric" if geometric else "wave"), reason


def hybrid_suits(*, rms_waves: float, blur_rad: float, pitch_arcmin: float) -> bool:
    """Whether ``auto`` takes the polychromatic hybrid for a set (see
    :data:`AUTO_HYBRID_MIN_PITCH_ARCMIN`): ``rms_waves`` and ``blur_rad`` (the defocus term's
    blur radius) of the set's sharpest node, at ``pitch_arcmin``."""
    return (pitch_arcmin >= AUTO_HYBRID_MIN_PITCH_ARCMIN
            and rms_waves >= AUTO_HYBRID_MIN_RMS_WAVES
            and blur_rad / (pitch_arcmin * ARCMIN_RAD) >= AUTO_HYBRID_MIN_BLUR_PX)


# ------------------------------------------------------------------------ one PSF
def _field_px(radius_rad: float, margin_rad: float, pitch_rad: float) -> int:
    half = math.ceil((radius_rad + margin_rad) / pitch_rad - 1e-9)
    return 2 * max(half, 1) + 1


def grown_field_px(n_px: int, outside: float, tolerance: float) -> int:
    """The next field after one that left ``outside`` of the light out (more than ``tolerance``).

    The halo's share falls as 1/radius, so the half-width grows by ``1.2 outside / tolerance``,
    by at least a quarter.
    """
    return 2 * math.ceil(0.5 * n_px * max(1.25, 1.2 * outside / tolerance)) + 1


def _auto_field_px(
    request: PSFRequest, poly: TensorPolynomial, method: str, max_slope: float
) -> int:
    """The automatic field (pixels) of one PSF, before any growth to meet the tolerance."""
    pitch_rad = request.pitch_arcmin * ARCMIN_RAD
    if method == "geometric":
        # the deposit's taps beyond the outermost ray (vrr.pointspread.geometric.FIELD_MARGIN_PX)
        return _field_px(max_slope, FIELD_MARGIN_PX * pitch_rad, pitch_rad)
    return _field_px(*_wave_field_parts(request, poly), pitch_rad)


def _wave_field_parts(request: PSFRequest, poly: TensorPolynomial) -> tuple[float, float]:
    """The two parts of a wave PSF's automatic field radius, rad: its geometric spread and its
    diffraction halo's margin (:mod:`vrr.pointspread`, "Field")."""
    tol = request.tolerance
    # the field holds the rays of all but a quarter of the tolerance (a steep rim, as in an
    # order-20 wavefront, would otherwise set the field by a sliver of the pupil); the pupil is
    # still sampled for the steepest slope, so the light outside is measured, not aliased in
    spread = poly.slope_quantile_rad(1.0 - 0.25 * tol)
    margin = (
        HALO_CONSTANT * request.wavelength_nm * 1e-6
        / (request.wavefront.pupil_diameter_mm * tol)
    )
    return spread, margin


def _check_memory(bytes_needed: float, what: str) -> None:
    require(
        bytes_needed, f"this PSF ({what})",
        "use a coarser pitch_arcmin, a larger tolerance, a smaller size_px, or method='geometric'",
    )


def _wave_plan(
    request: PSFRequest, n_px: int, *, pitch_rad: float, max_slope: float
) -> WavePlan:
    """The sampling of ``request``'s wave PSF on an ``n_px`` field (:func:`plan_wave`)."""
    lam_mm = request.wavelength_nm * 1e-6
    return plan_wave(
        n_px=n_px,
        pitch_rad=pitch_rad,
        pupil_diameter_mm=request.wavefront.pupil_diameter_mm,
        wavelength_mm=lam_mm,
        max_slope_rad=max_slope,
        pupil_oversample=request.pupil_oversample,
        engine=request.engine,
        q=subsamples(request.wavefront, pitch_rad=pitch_rad, wavelength_mm=lam_mm,
                     tolerance=request.tolerance),
    )


def _wave(
    request: PSFRequest, poly: TensorPolynomial, *, pitch_rad: float, max_slope: float
) -> tuple[np.ndarray, dict[str, Any]]:
    wavelength_nm, tol, size_px = request.wavelength_nm, request.tolerance, request.size_px
    n_px = size_px if size_px is not None else _auto_field_px(request, poly, "wave", max_slope)
    for attempt in range(MAX_GROWTH + 1):
        if n_px > MAX_SIZE_PX:
            raise ValueError(
                f"the field for tolerance {tol:g} would be {n_px} px wide (at most "
                f"{MAX_SIZE_PX}); use a larger tolerance or set size_px"
            )
        plan = _wave_plan(request, n_px, pitch_rad=pitch_rad, max_slope=max_slope)
        _check_memory(plan.bytes_needed, f"{plan.engine}, {n_px} px field x {plan.q} sub-samples")
        image, inside = wave_intensity(
            poly, plan, wavelength_nm=wavelength_nm, rho_per_mm2=request.stiles_crawford_rho
        )
        outside = max(0.0, 1.0 - inside)
        if size_px is not None or outside <= tol or attempt == MAX_GROWTH:
            break
        n_px = grown_field_px(n_px, outside, tol)
        logger.debug("psf: %.3g outside > tolerance %g; growing the field", outside, tol)
    if size_px is None and outside > tol:
        warnings.warn(
            f"PSF field of {n_px} px still leaves {outside:.3g} of the energy outside "
            f"(tolerance {tol:g})",
            stacklevel=5,
        )
    details = {
        "engine": plan.engine,
        "size_px": n_px,
        "energy_outside": outside,
        "pupil_samples": plan.n_pupil,
        "oversample": plan.q,
        "fft_size": plan.n_fft,
        "rays": 0,
    }
    return image, details


def _geometric(
    request: PSFRequest, poly: TensorPolynomial, *, pitch_rad: float, max_slope: float
) -> tuple[np.ndarray, dict[str, Any]]:
    size_px, n_rays = request.size_px, request.n_rays
    n_px = size_px if size_px is not None else _auto_field_px(request, poly, "geometric", max_slope)
    _check_memory(n_px * n_px * 8 * 6, f"geometric, {n_px} px field")
    if n_rays is None:
        n_rays = rays_for_blur(max_slope, pitch_rad, minimum=DEFAULT_RAYS, per_pixel=RAYS_PER_PIXEL)
    image, inside, rays = geometric_intensity(
        poly, n_px=n_px, pitch_rad=pitch_rad, n_samples=n_rays,
        rho_per_mm2=request.stiles_crawford_rho,
    )
    return image, _ray_details("rays", n_px, inside, n_rays, rays)


def _hybrid(
    request: PSFRequest, poly: TensorPolynomial, *, pitch_rad: float, max_slope: float
) -> tuple[np.ndarray, dict[str, Any]]:
    wf = request.wavefront
    kernel, kernel_outside = hybrid.diffraction_kernel(
        wf.pupil_diameter_mm, request.wavelength_nm, request.stiles_crawford_rho,
        request.pitch_arcmin, request.tolerance,
    )
    side = _auto_field_px(request, poly, "geometric", max_slope)
    if request.size_px is not None:
        side = max(1, request.size_px - kernel.shape[0] + 1)
    n_px = side + kernel.shape[0] - 1
    _check_memory(n_px * n_px * 8 * 8, f"hybrid, {n_px} px field")
    n_rays = request.n_rays
    if n_rays is None:
        n_rays = rays_for_blur(max_slope, pitch_rad, minimum=hybrid.MIN_RAYS,
                               per_pixel=hybrid.RAYS_PER_PIXEL)
    image, inside, rays = hybrid.hybrid_intensity(
        poly, n_px=n_px, pitch_rad=pitch_rad, n_samples=n_rays, kernel=kernel,
        rho_per_mm2=request.stiles_crawford_rho,
    )
    if request.size_px is not None and n_px > request.size_px:
        cut = (n_px - request.size_px) // 2
        kept = image[cut : cut + request.size_px, cut : cut + request.size_px]
        inside *= float(kept.sum() / image.sum()) if image.sum() > 0 else 0.0
        image, n_px = kept, request.size_px
    else:
        inside *= 1.0 - kernel_outside
    return image, _ray_details("rays+fft", n_px, inside, n_rays, rays)


def _ray_details(engine: str, n_px: int, inside: float, n_rays: int, rays: int) -> dict[str, Any]:
    """The PSFInfo details of a ray kernel (no pupil transform: oversample 1, no FFT size)."""
    return {"engine": engine, "size_px": n_px, "energy_outside": max(0.0, 1.0 - inside),
            "pupil_samples": grid_size(n_rays), "oversample": 1, "fft_size": 0, "rays": rays}


_KERNELS = {"wave": _wave, "geometric": _geometric, "hybrid": _hybrid}


def evaluate(request: PSFRequest) -> tuple[np.ndarray, PSFInfo]:
    """The normalised patient's-view PSF of ``request`` and how it was computed.

    Raises
    ------
    MemoryBudgetError
        When the work would not fit in the memory budget (:mod:`vrr.memory`).
    ValueError
        When the field would exceed :data:`MAX_SIZE_PX` or no light lands in a fixed field.
    """
    start = time.perf_counter()
    wf = request.wavefront
    wavelength_nm, pitch_arcmin = request.wavelength_nm, request.pitch_arcmin
    pitch_rad = pitch_arcmin * ARCMIN_RAD
    poly = tensor_polynomial(wf)
    max_slope = poly.max_slope_rad()
    chosen, reason = _resolve_method(request)
    kernel = _KERNELS[chosen]
    image, details = kernel(request, poly, pitch_rad=pitch_rad, max_slope=max_slope)
    # OSA-ordered [s_y, s_x] -> patient's view (OSA +x left, +y up): flip both axes
    image = image[::-1, ::-1]
    total = float(np.sum(image))
    negative = 0.0
    if chosen == "wave":
        # a wave PSF's negatives are FFT round-off; a ray kernel's are its deposit's lobes
        # (vrr.pointspread.geometric, "The deposit"), which it needs to stay sharp
        negative = float(-np.sum(image[image < 0.0]))
        image = np.maximum(image, 0.0)
    positive = float(np.sum(image))
    if not (positive > 0.0 and math.isfinite(positive)):
        raise ValueError(
            f"no light lands in the {details['size_px']} px field (geometric radius "
            f"{max_slope / ARCMIN_RAD:.3g} arcmin); use a larger size_px"
        )
    image = np.ascontiguousarray(image / positive)
    info = PSFInfo(
        method=chosen,
        requested=request.method,
        reason=reason,
        **details,
        pitch_arcmin=pitch_arcmin,
        wavelength_nm=wavelength_nm,
        pupil_diameter_mm=wf.pupil_diameter_mm,
        tolerance=request.tolerance,
        geometric_radius_arcmin=max_slope / ARCMIN_RAD,
        diffraction_arcmin=wavelength_nm * 1e-6 / wf.pupil_diameter_mm / ARCMIN_RAD,
        rms_waves=wf.rms_um * 1e3 / wavelength_nm,
        negative_clipped=max(0.0, negative / total) if total > 0 else 0.0,
        seconds=time.perf_counter() - start,
    )
    return image, info


def _resolve_method(request: PSFRequest) -> tuple[str, str]:
    """The method to run and why: ``auto`` resolved by :func:`choose_method`."""
    if request.method != "auto":
        return request.method, "requested"
    return choose_method(
        rms_um=request.wavefront.rms_um,
        pupil_diameter_mm=request.wavefront.pupil_diameter_mm,
        wavelength_nm=request.wavelength_nm,
        pitch_arcmin=request.pitch_arcmin,
        tolerance=request.tolerance,
    )


def planned_field_px(request: PSFRequest) -> int:
    """The automatic field :func:`evaluate` starts from for ``request`` (no PSF computed)."""
    poly = tensor_polynomial(request.wavefront)
    method, _ = _resolve_method(request)
    return _auto_field_px(request, poly, method, poly.max_slope_rad())


def planned_halo_share(request: PSFRequest) -> float:
    """The share of ``request``'s automatic field radius that is the diffraction halo's margin
    (0 to 1; no PSF computed): small where the geometric spread sets the field. 1 for a method
    other than the wave method (its field is not planned in these two parts)."""
    method, _ = _resolve_method(request)
    if method != "wave":
        return 1.0
    spread, margin = _wave_field_parts(request, tensor_polynomial(request.wavefront))
    return margin / (spread + margin)
