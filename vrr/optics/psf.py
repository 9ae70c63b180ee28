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
from dataclasses import asdict
from typing import Any, Literal, overload

import numpy as np
import numpy.typing as npt

from vrr.optics import psf_spectral
from vrr.optics.eye import Eye
from vrr.optics.psf_cache import CacheStats, PSFCache, resolve_cache_dir
from vrr.optics.psf_engine import (  # re-exported: the constants the notes above refer to
    AUTO_MAX_DIFFRACTION_PX,
    AUTO_MIN_RMS_WAVES,
    AUTO_MIN_TOLERANCE,
    DEFAULT_RAYS,
    DEFAULT_TOLERANCE,
    HALO_CONSTANT,
    MAX_BYTES,
    MAX_GROWTH,
    MAX_RAYS,
    MAX_SIZE_PX,
    PSFInfo,
    choose_method,
    compute_psf,
    planned_field_px,
)
from vrr.optics.wavefront import Wavefront

__all__ = [
    "AUTO_MAX_DIFFRACTION_PX",
    "AUTO_MIN_RMS_WAVES",
    "AUTO_MIN_TOLERANCE",
    "DEFAULT_RAYS",
    "DEFAULT_TOLERANCE",
    "HALO_CONSTANT",
    "MAX_BYTES",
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
_CACHE = PSFCache()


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
    image, info = compute_psf(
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
        field = max(planned_field_px(wf, lam, method, pitch, tol) for wf, _, lam in jobs)
        results = run(field, everything)
        for _ in range(MAX_GROWTH):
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
