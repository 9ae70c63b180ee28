"""Object-space point-spread functions of an eye, sampled at the image's pixel pitch.

:func:`psf` gives one PSF (one wavelength); :func:`psf_rgb` one per sRGB channel. Both return
float64 arrays, odd-sized and square, centred on the middle pixel, non-negative and summing to 1,
in the patient's-view orientation.

Sign chain (stated here once; tested in ``tests/test_psf_orientation.py``)
-------------------------------------------------------------------------
1. A point source's light lands at object-space angles ``s = +∇W_tot(u)`` (radians, OSA axes),
   where ``W_tot`` is the eye's wavefront (µm; positive where it leads) including the object's
   vergence error ``Δ = 1/d − 1/f`` (:meth:`Wavefront.with_defocus`, :meth:`Eye.wavefront_at`).
   A leading edge tilts the wavefront toward it, so the light seems to come from that side.
2. The wave method uses the pupil phase ``exp(+i 2π W / λ)`` and the forward transform
   ``exp(−i 2π u·s / λ)``; by stationary phase its PSF peaks where ``∇W = s``: the same
   orientation as the geometric method's ray histogram.
3. The patient's view shows OSA +x on the image's LEFT and OSA +y UP; columns increase to the
   patient's right, rows downward. So column ``= centre − s_x / pitch`` and
   row ``= centre − s_y / pitch``: the OSA-ordered array is flipped on both axes.

Example: ``c(1,1) = +1 µm`` over a 6 mm pupil (``W = 2 x / R`` µm) has slope ``2/3`` mrad,
``2.29′``, and moves a point 4.58 px toward the patient's left at 0.5′ per pixel.

Methods
-------
``"wave"``
    ``|F{A exp(i 2π W/λ)}|²``, sampled and pixel-integrated as in :mod:`vrr.optics.psf_wave`.
``"geometric"``
    The RAYS ray-slope histogram over ≥ 10⁶ stratified pupil samples,
    :mod:`vrr.optics.psf_geometric`. It has no diffraction: no Airy core and no halo.
``"auto"``
    Geometric when diffraction is negligible at this pitch, wave otherwise. The criterion
    (:func:`choose_method`): the diffraction scale ``λ/D`` is below :data:`AUTO_MAX_DIFFRACTION_PX`
    pixels, the wavefront error is at least :data:`AUTO_MIN_RMS_WAVES` waves RMS (the geometric
    limit: the Fresnel ringing at the blur's edge, which rays miss, is then worth about 0.1 in
    L1; at 7 mm and 555 nm that is beyond about 16 D of defocus), and the tolerance is at least
    :data:`AUTO_MIN_TOLERANCE` (geometric optics has no halo; a tight tolerance asks for the
    halo's energy, which only the wave method gives). The reason is in
    :attr:`PSFInfo.reason` and logged on the ``vrr.psf`` logger.

Field
-----
``size_px`` fixes the field (computed over all of it, never padded with zeros). Otherwise the
field holds the geometric spread (geometric method: ``max|∇W|``; wave method: the slope radius
holding all but ``tolerance/4`` of the pupil) plus the diffraction halo: beyond a radius ``θ`` an
aperture's halo holds ``≈ (2/π²) λ / (D θ)`` of the light (the asymptote of the Airy encircled
energy, Born & Wolf 8.5.2; edge diffraction of an aberrated pupil decays the same way), so the
halo margin is ``HALO_CONSTANT λ / (D · tolerance)``. The energy that still falls outside is
measured (Parseval over the pupil) and reported; if it exceeds the tolerance the field grows
and the PSF is recomputed.
"""

from __future__ import annotations

import logging
import math
import sys
import time
import types
import warnings
from dataclasses import asdict, dataclass
from typing import Any, Literal, overload

import numpy as np
import numpy.typing as npt

from vrr.optics import psf_spectral
from vrr.optics.eye import Eye
from vrr.optics.psf_cache import CacheStats, PSFCache, resolve_cache_dir
from vrr.optics.psf_geometric import geometric_intensity, grid_size
from vrr.optics.psf_poly import TensorPolynomial
from vrr.optics.psf_wave import plan_wave, wave_intensity
from vrr.optics.wavefront import Wavefront

__all__ = [
    "DEFAULT_TOLERANCE",
    "METHODS",
    "PSFInfo",
    "cache_stats",
    "choose_method",
    "clear_cache",
    "psf",
    "psf_rgb",
]

logger = logging.getLogger("vrr.psf")

METHODS = ("auto", "wave", "geometric")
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
_MAX_GROWTH = 3

_ARCMIN = math.pi / (180.0 * 60.0)
_CACHE = PSFCache()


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


# ------------------------------------------------------------------------ validation
def _number(value: object, name: str, *, positive: bool = False) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number) or (positive and number <= 0.0):
        allowed = "a finite number > 0" if positive else "finite"
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return number


def _check_common(
    method: object, pitch_arcmin: object, size_px: object, tolerance: object
) -> tuple[str, float, int | None, float]:
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    pitch = _number(pitch_arcmin, "pitch_arcmin", positive=True)
    if size_px is not None:
        if isinstance(size_px, bool) or not isinstance(size_px, (int, np.integer)):
            raise ValueError(f"size_px must be an odd integer >= 1 or None, got {size_px!r}")
        if size_px < 1 or size_px % 2 == 0 or size_px > MAX_SIZE_PX:
            raise ValueError(
                f"size_px must be an odd integer in [1, {MAX_SIZE_PX}] or None, got {size_px!r}"
            )
        size_px = int(size_px)
    tol = _number(tolerance, "tolerance", positive=True)
    if tol >= 1.0:
        raise ValueError(f"tolerance must lie in (0, 1), got {tolerance!r}")
    return str(method), pitch, size_px, tol


def _wavefront_of(
    optics: Wavefront | Eye, defocus_dpt: object, wavelength_nm: object
) -> tuple[Wavefront, float, float]:
    """The total wavefront, Stiles-Crawford ρ and wavelength for one PSF."""
    delta = _number(defocus_dpt, "defocus_dpt")
    if isinstance(optics, Eye):
        wavelength = (
            optics.reference_wavelength_nm
            if wavelength_nm is None
            else _number(wavelength_nm, "wavelength_nm", positive=True)
        )
        return optics.wavefront_at(delta, wavelength), optics.stiles_crawford_rho, wavelength
    if isinstance(optics, Wavefront):
        wavelength = (
            optics.wavelength_nm
            if wavelength_nm is None
            else _number(wavelength_nm, "wavelength_nm", positive=True)
        )
        return optics.with_defocus(delta), 0.0, wavelength
    raise ValueError(f"optics must be a vrr.Wavefront or vrr.Eye, got {type(optics).__name__}")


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
    for attempt in range(_MAX_GROWTH + 1):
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
        if size_px is not None or outside <= tol or attempt == _MAX_GROWTH:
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


def _compute(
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
    if method == "auto":
        chosen, reason = choose_method(
            rms_um=wf.rms_um,
            pupil_diameter_mm=wf.pupil_diameter_mm,
            wavelength_nm=wavelength_nm,
            pitch_arcmin=pitch_arcmin,
            tolerance=tol,
        )
    else:
        chosen, reason = method, "requested"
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


def _cached_psf(
    wf: Wavefront,
    rho: float,
    wavelength_nm: float,
    *,
    method: str,
    pitch_arcmin: float,
    size_px: int | None,
    tol: float,
    n_rays: int | None,
    cache: bool,
    cache_dir: Any,
    options: dict[str, Any],
) -> tuple[np.ndarray, PSFInfo]:
    folder = resolve_cache_dir(cache_dir) if cache else None
    key = (
        "psf",
        method,
        wf.coefficients_um.tobytes().hex(),
        float(wf.pupil_diameter_mm),
        float(wavelength_nm),
        float(rho),
        float(pitch_arcmin),
        size_px,
        float(tol),
        n_rays,
        tuple(sorted(options.items())),
    )
    digest = PSFCache.digest(key)
    if cache:
        hit = _CACHE.get(digest, folder)
        if hit is not None:
            image, info = hit
            info["from_cache"] = True
            return image, PSFInfo(**info)
    image, info = _compute(
        wf,
        rho,
        wavelength_nm,
        method=method,
        pitch_arcmin=pitch_arcmin,
        size_px=size_px,
        tol=tol,
        n_rays=n_rays,
        options=options,
    )
    logger.info(
        "psf: %s (%s) %d px at %g arcmin, %g nm, %.3g outside, %.3f s; %s",
        info["method"],
        info["engine"],
        info["size_px"],
        pitch_arcmin,
        wavelength_nm,
        info["energy_outside"],
        info["seconds"],
        info["reason"],
    )
    if cache:
        _CACHE.put(digest, image, info, folder)
    return image, PSFInfo(**info)


@overload
def psf(
    optics: Wavefront | Eye,
    *,
    defocus_dpt: float = ...,
    wavelength_nm: float | None = ...,
    pitch_arcmin: float = ...,
    method: str = ...,
    size_px: int | None = ...,
    tolerance: float = ...,
    n_rays: int | None = ...,
    cache: bool = ...,
    cache_dir: Any = ...,
    return_info: Literal[False] = ...,
) -> npt.NDArray[np.float64]: ...
@overload
def psf(
    optics: Wavefront | Eye,
    *,
    defocus_dpt: float = ...,
    wavelength_nm: float | None = ...,
    pitch_arcmin: float = ...,
    method: str = ...,
    size_px: int | None = ...,
    tolerance: float = ...,
    n_rays: int | None = ...,
    cache: bool = ...,
    cache_dir: Any = ...,
    return_info: Literal[True],
) -> tuple[npt.NDArray[np.float64], PSFInfo]: ...


def psf(
    optics: Wavefront | Eye,
    *,
    defocus_dpt: float = 0.0,
    wavelength_nm: float | None = None,
    pitch_arcmin: float = 0.5,
    method: str = "auto",
    size_px: int | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    n_rays: int | None = None,
    cache: bool = True,
    cache_dir: Any = None,
    return_info: bool = False,
) -> npt.NDArray[np.float64] | tuple[npt.NDArray[np.float64], PSFInfo]:
    """The object-space PSF of an eye for one wavelength, at the image's pixel pitch.

    Parameters
    ----------
    optics : Wavefront or Eye
        A :class:`Wavefront` is used exactly as given, over its pupil, with no chromatic shift
        and no apodisation. An :class:`Eye` uses its viewing pupil and its chromatic shift
        relative to its reference wavelength (:meth:`Eye.wavefront_at`) and its Stiles-Crawford
        apodisation.
    defocus_dpt : float, default 0
        Vergence error ``Δ = 1/d − 1/f``, D. For an Eye this is the *effective* error relative to
        the plane the eye is focused on (:meth:`Eye.defocus_dpt`).
    wavelength_nm : float, optional
        Defaults to the wavefront's (Eye: reference) wavelength.
    pitch_arcmin : float, default 0.5
        Angular size of one image pixel, arcmin.
    method : {"auto", "wave", "geometric"}
        See the module notes.
    size_px : int, optional
        Odd field side in pixels; computed over all of it. Default: fitted to the PSF.
    tolerance : float, default 0.01
        Largest fraction of the energy an automatic field may leave outside (HDR scenes with
        bright lights want less: the halo is what makes glare).
    n_rays : int, optional
        Geometric method: pupil samples (default ``max(10⁶, 16 per pixel of the blur disk)``).
    cache : bool, default True
        Use the in-memory (and, with ``cache_dir`` or ``$VRR_PSF_CACHE``, on-disk) cache.
    cache_dir : path, optional
        Folder of the on-disk cache.
    return_info : bool, default False
        Also return a :class:`PSFInfo`.

    Returns
    -------
    ndarray, shape (n, n), float64
        Odd ``n``, centred on pixel ``(n // 2, n // 2)``, non-negative, summing to 1; columns
        increase to the patient's right, rows downward. With ``return_info``, ``(psf, info)``.

    Raises
    ------
    ValueError
        For an invalid argument, or when the PSF would need more than :data:`MAX_BYTES` of
        working memory (the message gives the size).

    Examples
    --------
    >>> import vrr
    >>> kernel = vrr.psf(vrr.load_eye("typical-6mm"), defocus_dpt=1.0)
    >>> kernel.shape[0] % 2, round(float(kernel.sum()), 12)
    (1, 1.0)
    """
    method, pitch, size, tol = _check_common(method, pitch_arcmin, size_px, tolerance)
    rays = _check_rays(n_rays)
    wf, rho, wavelength = _wavefront_of(optics, defocus_dpt, wavelength_nm)
    image, info = _cached_psf(
        wf,
        rho,
        wavelength,
        method=method,
        pitch_arcmin=pitch,
        size_px=size,
        tol=tol,
        n_rays=rays,
        cache=cache,
        cache_dir=cache_dir,
        options={},
    )
    return (image, info) if return_info else image


def _check_rays(n_rays: object) -> int | None:
    if n_rays is None:
        return None
    if isinstance(n_rays, bool) or not isinstance(n_rays, (int, np.integer)) or n_rays < 1000:
        raise ValueError(f"n_rays must be an integer >= 1000 or None, got {n_rays!r}")
    if n_rays > 4 * MAX_RAYS:
        raise ValueError(f"n_rays must be at most {4 * MAX_RAYS}, got {n_rays!r}")
    return int(n_rays)


# ------------------------------------------------------------------------ sRGB channels
def _planned_field_px(
    wf: Wavefront, wavelength_nm: float, method: str, pitch_arcmin: float, tol: float
) -> int:
    """The automatic field :func:`psf` starts from for this wavefront (no PSF computed)."""
    poly = TensorPolynomial(wf)
    if method == "auto":
        method, _ = choose_method(
            rms_um=wf.rms_um,
            pupil_diameter_mm=wf.pupil_diameter_mm,
            wavelength_nm=wavelength_nm,
            pitch_arcmin=pitch_arcmin,
            tolerance=tol,
        )
    return _auto_field_px(
        poly,
        method,
        wavelength_nm=wavelength_nm,
        pupil_diameter_mm=wf.pupil_diameter_mm,
        pitch_rad=pitch_arcmin * _ARCMIN,
        tol=tol,
        max_slope=poly.max_slope_rad(),
    )


def psf_rgb(
    optics: Wavefront | Eye,
    *,
    defocus_dpt: float = 0.0,
    pitch_arcmin: float = 0.5,
    method: str = "auto",
    size_px: int | None = None,
    spectrum: str = "cie",
    n_wavelengths: int = 3,
    tolerance: float = DEFAULT_TOLERANCE,
    n_rays: int | None = None,
    cache: bool = True,
    cache_dir: Any = None,
    return_info: bool = False,
) -> npt.NDArray[np.float64] | tuple[npt.NDArray[np.float64], list[list[PSFInfo]]]:
    """One PSF per sRGB channel (R, G, B), each integrated over the channel's spectral weight.

    Parameters
    ----------
    spectrum : {"cie", "simple"}
        ``"cie"``: ``n_wavelengths`` wavelengths per channel, weighted by the clipped sRGB
        colour-matching functions (:mod:`vrr.optics.psf_spectral`), each with its own chromatic
        defocus when ``optics`` is a chromatic :class:`Eye`. ``"simple"``: one wavelength per
        channel, 700 / 510 / 440 nm.
    n_wavelengths : int, default 3
        Wavelengths per channel for ``"cie"``.
    Other parameters
        As :func:`psf`; ``size_px`` (or the automatic field, the largest any wavelength needs)
        is shared by the three channels.

    Returns
    -------
    ndarray, shape (3, n, n), float64
        Each channel odd, centred, non-negative and summing to 1, in the patient's view. With
        ``return_info``, also ``infos[channel][k]`` for each wavelength.
    """
    method, pitch, size, tol = _check_common(method, pitch_arcmin, size_px, tolerance)
    rays = _check_rays(n_rays)
    if spectrum == "simple":
        wavelengths = np.array(psf_spectral.SIMPLE_WAVELENGTHS_NM)[:, None]
        weights = np.ones((3, 1))
    elif spectrum == "cie":
        wavelengths, weights = psf_spectral.channel_wavelengths(n_wavelengths)
    else:
        raise ValueError(f"spectrum must be 'cie' or 'simple', got {spectrum!r}")
    jobs = [
        _wavefront_of(optics, defocus_dpt, float(lam)) for lam in wavelengths.ravel()
    ]

    def run(field: int | None, which: list[int]) -> list[tuple[np.ndarray, PSFInfo]]:
        return [
            _cached_psf(
                wf,
                rho,
                lam,
                method=method,
                pitch_arcmin=pitch,
                size_px=field,
                tol=tol,
                n_rays=rays,
                cache=cache,
                cache_dir=cache_dir,
                options={},
            )
            for wf, rho, lam in (jobs[k] for k in which)
        ]

    everything = list(range(len(jobs)))
    if size is not None:
        results = run(size, everything)
    else:
        # the channels share one field: the largest any wavelength plans for, computed once
        field = max(_planned_field_px(wf, lam, method, pitch, tol) for wf, _, lam in jobs)
        results = run(field, everything)
        for _ in range(_MAX_GROWTH):
            worst = max(info.energy_outside for _, info in results)
            if worst <= tol:
                break
            field = 2 * math.ceil(0.5 * field * max(1.25, 1.2 * worst / tol)) + 1
            results = run(field, everything)
    n = results[0][0].shape[0]
    out = np.zeros((3, n, n), dtype=np.float64)
    infos: list[list[PSFInfo]] = [[], [], []]
    for index, (image, info) in enumerate(results):
        channel, k = divmod(index, wavelengths.shape[1])
        out[channel] += weights[channel, k] * image
        infos[channel].append(info)
    out /= out.sum(axis=(1, 2), keepdims=True)
    return (out, infos) if return_info else out


# ------------------------------------------------------------------------ cache control
def clear_cache() -> None:
    """Empty the in-memory PSF cache and reset its counters (on-disk files stay)."""
    _CACHE.clear()


def cache_stats() -> CacheStats:
    """A snapshot of the in-memory cache's counters (hits, disk hits, misses, entries, bytes)."""
    return CacheStats(**asdict(_CACHE.stats))


# ------------------------------------------------------------------------ `vrr.psf(...)`
class _CallableModule(types.ModuleType):
    """Lets ``vrr.psf(...)`` work while ``vrr/__init__.py``'s lazy loader hands out this module.

    The loader returns the module itself for a name that ends the module path
    (``"vrr.optics.psf".endswith(".psf")``), so ``vrr.psf`` is this module rather than the
    function. Calling the module calls :func:`psf`. Remove once the loader maps ``psf`` to the
    function.
    """

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return psf(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
