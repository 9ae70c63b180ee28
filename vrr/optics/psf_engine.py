"""The PSF engine behind :func:`vrr.optics.psf.psf`: method choice, field, memory guard, kernels.

:mod:`vrr.optics.psf` validates the arguments, resolves the optics into one total wavefront
(defocus and chromatic shift included) and caches; this module turns that wavefront into a
normalised patient's-view PSF and its :class:`PSFInfo`. See :mod:`vrr.optics.psf` for the
conventions (the sign chain), the methods and how the field is chosen.
"""

from __future__ import annotations

import logging
import math
import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from vrr.optics.psf_geometric import geometric_intensity, grid_size
from vrr.optics.psf_poly import TensorPolynomial
from vrr.optics.psf_wave import plan_wave, wave_intensity
from vrr.optics.wavefront import Wavefront

__all__ = ["PSFInfo", "choose_method", "compute_psf", "planned_field_px"]

logger = logging.getLogger("vrr.psf")

#: Default bound on the energy falling outside an automatic field.
DEFAULT_TOLERANCE = 0.01

#: Default number of stratified pupil samples of the geometric method (RAYS used ~10⁶).
DEFAULT_RAYS = 1_000_000
#: The geometric method uses at least this many rays per pixel of its blur disk (so a 10 D,
#: 7 mm disk of 1.8e5 px is not sampled with only ~5 rays per pixel).
RAYS_PER_PIXEL = 16
#: At most this many rays (bounds time and memory).
MAX_RAYS = 16_000_000
#: Halo margin ``HALO_CONSTANT λ/(D tol)``: ``2/π²`` from the Airy encircled-energy asymptote.
HALO_CONSTANT = 2.0 / math.pi**2
#: Refuse to allocate more working memory than this, bytes.
MAX_BYTES = 2 * 1024**3
#: Largest field, pixels per side (a guard against absurd requests; 20001 px = 167° at 0.5′).
MAX_SIZE_PX = 20001
#: ``auto`` picks geometric only when ``λ/D`` is below this many pixels.
AUTO_MAX_DIFFRACTION_PX = 1.0
#: ... and the RMS wavefront error is at least this many waves. The geometric PSF misses the
#: Fresnel ringing of the blur's edge, whose share of the light falls roughly as
#: ``1/sqrt(waves)``: ``vrr bench psf`` measures an L1 error (vs a converged wave PSF) of 0.40 at
#: 3 waves, 0.19 at 10, 0.13 at 32 and 0.11 at 50-64 waves. Below 50 waves the wave method is
#: both more accurate and about as fast, so auto keeps it; beyond, the wave method's cost grows
#: as the blur's area (at 7 mm it reaches the 2 GiB guard near 25 D) while the rays' stays flat.
AUTO_MIN_RMS_WAVES = 50.0
#: ... and the energy tolerance is at least this (geometric optics has no halo).
AUTO_MIN_TOLERANCE = 0.01
#: Field grows by at most this many re-computations to meet the tolerance.
MAX_GROWTH = 3

_ARCMIN = math.pi / (180.0 * 60.0)


@dataclass(frozen=True)
class PSFInfo:
    """How a PSF was computed (returned with ``return_info=True``)."""

    method: str  #: "wave" or "geometric"
    requested: str  #: the method asked for ("auto", "wave", "geometric")
    reason: str  #: why this method (the auto criterion's numbers)
    engine: str  #: "fft", "mft" or "rays"
    size_px: int  #: field side, pixels
    pitch_arcmin: float
    wavelength_nm: float
    pupil_diameter_mm: float
    energy_outside: float  #: fraction of the light outside the field
    tolerance: float
    pupil_samples: int  #: wave: pupil samples across the diameter; geometric: grid cells
    oversample: int  #: wave: angular sub-samples per pixel (1 for geometric)
    fft_size: int  #: wave + fft engine: transform size (0 otherwise)
    rays: int  #: geometric: rays traced (0 for wave)
    geometric_radius_arcmin: float  #: max |∇W| over the pupil
    diffraction_arcmin: float  #: λ / D
    rms_waves: float  #: RMS wavefront error (all terms but piston) in waves
    negative_clipped: float  #: round-off negative mass set to 0 (fraction of the total)
    seconds: float  #: compute time (of the original computation when from the cache)
    from_cache: bool = False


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
    diffraction_px = (wavelength_nm * 1e-6 / pupil_diameter_mm) / (pitch_arcmin * _ARCMIN)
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


# ------------------------------------------------------------------------ one PSF
def _field_px(radius_rad: float, margin_rad: float, pitch_rad: float) -> int:
    half = math.ceil((radius_rad + margin_rad) / pitch_rad - 1e-9)
    return 2 * max(half, 1) + 1


def _auto_field_px(
    poly: TensorPolynomial,
    method: str,
    *,
    wavelength_nm: float,
    pupil_diameter_mm: float,
    pitch_rad: float,
    tol: float,
    max_slope: float,
) -> int:
    """The automatic field (pixels) of one PSF, before any growth to meet the tolerance."""
    if method == "geometric":
        # one pixel margin: the bilinear splat spreads a ray over its 4 neighbours
        return _field_px(max_slope, 1.5 * pitch_rad, pitch_rad)
    # the field holds the rays of all but a quarter of the tolerance (a steep rim, as in an
    # order-20 wavefront, would otherwise set the field by a sliver of the pupil); the pupil is
    # still sampled for the steepest slope, so the light outside is measured, not aliased in
    spread = poly.slope_quantile_rad(1.0 - 0.25 * tol)
    margin = HALO_CONSTANT * wavelength_nm * 1e-6 / (pupil_diameter_mm * tol)
    return _field_px(spread, margin, pitch_rad)


def _check_memory(bytes_needed: float, what: str) -> None:
    if bytes_needed > MAX_BYTES:
        raise ValueError(
            f"this PSF needs about {bytes_needed / 1024**3:.1f} GiB of working memory ({what}); "
            f"the limit is {MAX_BYTES / 1024**3:.0f} GiB. Use a coarser pitch_arcmin, a larger "
            "tolerance, a smaller size_px, or method='geometric'"
        )


def _wave(
    poly: TensorPolynomial,
    wf: Wavefront,
    *,
    wavelength_nm: float,
    rho: float,
    pitch_rad: float,
    size_px: int | None,
    tol: float,
    max_slope: float,
    pupil_oversample: float = 1.0,
    engine: str | None = None,
) -> tuple[np.ndarray, dict[str, Any]]:
    lam_mm = wavelength_nm * 1e-6
    diameter = wf.pupil_diameter_mm
    n_px = size_px
    if n_px is None:
        n_px = _auto_field_px(
            poly,
            "wave",
            wavelength_nm=wavelength_nm,
            pupil_diameter_mm=diameter,
            pitch_rad=pitch_rad,
            tol=tol,
            max_slope=max_slope,
        )
    for attempt in range(MAX_GROWTH + 1):
        if n_px > MAX_SIZE_PX:
            raise ValueError(
                f"the field for tolerance {tol:g} would be {n_px} px wide (at most "
                f"{MAX_SIZE_PX}); use a larger tolerance or set size_px"
            )
        plan = plan_wave(
            n_px=n_px,
            pitch_rad=pitch_rad,
            pupil_diameter_mm=diameter,
            wavelength_mm=lam_mm,
            max_slope_rad=max_slope,
            pupil_oversample=pupil_oversample,
            engine=engine,
        )
        _check_memory(plan.bytes_needed, f"{plan.engine}, {n_px} px field x {plan.q} sub-samples")
        image, inside = wave_intensity(poly, plan, wavelength_nm=wavelength_nm, rho_per_mm2=rho)
        outside = max(0.0, 1.0 - inside)
        if size_px is not None or outside <= tol or attempt == MAX_GROWTH:
            break
        # the halo's share falls as 1/radius: grow the field's half-width accordingly
        n_px = 2 * math.ceil(0.5 * n_px * max(1.25, 1.2 * outside / tol)) + 1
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
    poly: TensorPolynomial,
    *,
    rho: float,
    pitch_rad: float,
    size_px: int | None,
    max_slope: float,
    n_rays: int | None,
) -> tuple[np.ndarray, dict[str, Any]]:
    n_px = size_px
    if n_px is None:
        n_px = _field_px(max_slope, 1.5 * pitch_rad, pitch_rad)
    _check_memory(n_px * n_px * 8 * 6, f"geometric, {n_px} px field")
    if n_rays is None:
        disk_px = math.pi * (max_slope / pitch_rad) ** 2
        n_rays = int(min(MAX_RAYS, max(DEFAULT_RAYS, RAYS_PER_PIXEL * disk_px)))
    image, inside, rays = geometric_intensity(
        poly, n_px=n_px, pitch_rad=pitch_rad, n_samples=n_rays, rho_per_mm2=rho
    )
    details = {
        "engine": "rays",
        "size_px": n_px,
        "energy_outside": max(0.0, 1.0 - inside),
        "pupil_samples": grid_size(n_rays),
        "oversample": 1,
        "fft_size": 0,
        "rays": rays,
    }
    return image, details


def compute_psf(
    wf: Wavefront,
    rho: float,
    wavelength_nm: float,
    *,
    method: str,
    pitch_arcmin: float,
    size_px: int | None,
    tol: float,
    n_rays: int | None,
    options: dict[str, Any],
) -> tuple[np.ndarray, dict[str, Any]]:
    start = time.perf_counter()
    pitch_rad = pitch_arcmin * _ARCMIN
    poly = TensorPolynomial(wf)
    max_slope = poly.max_slope_rad()
    chosen, reason = _resolve_method(wf, method, wavelength_nm, pitch_arcmin, tol)
    if chosen == "wave":
        image, details = _wave(
            poly,
            wf,
            wavelength_nm=wavelength_nm,
            rho=rho,
            pitch_rad=pitch_rad,
            size_px=size_px,
            tol=tol,
            max_slope=max_slope,
            **options,
        )
    else:
        image, details = _geometric(
            poly, rho=rho, pitch_rad=pitch_rad, size_px=size_px, max_slope=max_slope, n_rays=n_rays
        )
    # OSA-ordered [s_y, s_x] -> patient's view (OSA +x left, +y up): flip both axes
    image = image[::-1, ::-1]
    total = float(np.sum(image))
    negative = float(-np.sum(image[image < 0.0]))
    image = np.maximum(image, 0.0)
    positive = float(np.sum(image))
    if not (positive > 0.0 and math.isfinite(positive)):
        raise ValueError(
            f"no light lands in the {details['size_px']} px field (geometric radius "
            f"{max_slope / _ARCMIN:.3g} arcmin); use a larger size_px"
        )
    image = np.ascontiguousarray(image / positive)
    info = {
        "method": chosen,
        "requested": method,
        "reason": reason,
        **details,
        "pitch_arcmin": pitch_arcmin,
        "wavelength_nm": wavelength_nm,
        "pupil_diameter_mm": wf.pupil_diameter_mm,
        "tolerance": tol,
        "geometric_radius_arcmin": max_slope / _ARCMIN,
        "diffraction_arcmin": wavelength_nm * 1e-6 / wf.pupil_diameter_mm / _ARCMIN,
        "rms_waves": wf.rms_um * 1e3 / wavelength_nm,
        "negative_clipped": max(0.0, negative / total) if total > 0 else 0.0,
        "seconds": time.perf_counter() - start,
    }
    return image, info


def _resolve_method(
    wf: Wavefront, method: str, wavelength_nm: float, pitch_arcmin: float, tol: float
) -> tuple[str, str]:
    """The method to run and why: ``auto`` resolved by :func:`choose_method`."""
    if method != "auto":
        return method, "requested"
    return choose_method(
        rms_um=wf.rms_um,
        pupil_diameter_mm=wf.pupil_diameter_mm,
        wavelength_nm=wavelength_nm,
        pitch_arcmin=pitch_arcmin,
        tolerance=tol,
    )


def planned_field_px(
    wf: Wavefront, wavelength_nm: float, method: str, pitch_arcmin: float, tol: float
) -> int:
    """The automatic field :func:`psf` starts from for this wavefront (no PSF computed)."""
    poly = TensorPolynomial(wf)
    method, _ = _resolve_method(wf, method, wavelength_nm, pitch_arcmin, tol)
    return _auto_field_px(
        poly,
        method,
        wavelength_nm=wavelength_nm,
        pupil_diameter_mm=wf.pupil_diameter_mm,
        pitch_rad=pitch_arcmin * _ARCMIN,
        tol=tol,
        max_slope=poly.max_slope_rad(),
    )
