"""The public PSF functions: :func:`psf` (one wavelength), :func:`psf_rgb` (sRGB channels).

Both build :class:`~vrr.pointspread.request.PSFRequest` objects from the optics and options
and evaluate them through :func:`compute_psf`, which looks them up in the cache
(:mod:`~vrr.pointspread.cache`) before running the engine (:mod:`~vrr.pointspread.engine`).
Conventions, methods and fields: :mod:`vrr.pointspread`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import logging
import os
import time
from functools import lru_cache
from typing import Literal, TypedDict, Unpack, overload

import numpy as np
import numpy.typing as npt

from vrr.checks import one_of
from vrr.optics.eye import Eye
from vrr.optics.wavefront import Wavefront
from vrr.pointspread import focus_nodes, hybrid, node_fields, spectral
from vrr.pointspread.cache import CacheStats, PSFCache, resolve_cache_dir
from vrr.pointspread.engine import (
    AUTO_HYBRID_MIN_PITCH_ARCMIN,
    evaluate,
    hybrid_suits,
)
from vrr.pointspread.polynomial import TensorPolynomial
from vrr.pointspread.request import DEFAULT_TOLERANCE, PSFInfo, PSFRequest
from vrr.pointspread.wave import defocus_blur_rad
from vrr.units import ARCMIN_RAD

__all__ = ["psf", "psf_rgb", "compute_psf", "clear_cache", "cache_stats", "SPECTRA"]

logger = logging.getLogger("vrr.psf")

#: Spectral modes of :func:`psf_rgb`.
SPECTRA = ("cie", "simple")

_CACHE = PSFCache()


def compute_psf(
    request: PSFRequest,
    *,
    cache: bool = True,
    cache_dir: str | os.PathLike[str] | None = None,
) -> tuple[npt.NDArray[np.float64], PSFInfo]:
    """The PSF of one request and how it was computed, from the cache when it holds it.

    Parameters
    ----------
    request : PSFRequest
        Everything that determines the PSF (:class:`~vrr.pointspread.request.PSFRequest`).
    cache : bool, default True
        Use the in-memory and the on-disk cache (``cache_dir``, else ``$VRR_PSF_CACHE``, else
        the user's cache folder; :mod:`vrr.pointspread.cache`).
    cache_dir : path, optional
        Folder of the on-disk cache.

    Returns
    -------
    psf : ndarray, shape (n, n), float64
        As :func:`psf` returns it.
    info : PSFInfo
        ``info.from_cache`` says whether it was computed now.
    """
    if not isinstance(request, PSFRequest):
        raise ValueError(f"request must be a PSFRequest, got {type(request).__name__}")
    folder = resolve_cache_dir(cache_dir) if cache else None
    key = request.key if cache else ""
    if cache:
        hit = _CACHE.get(key, folder)
        if hit is not None:
            image, info = hit
            return image, PSFInfo(**{**info, "from_cache": True})
    image, info = evaluate(request)
    logger.info(
        "psf: %s (%s) %d px at %g arcmin, %g nm, %.3g outside, %.3f s; %s",
        info.method, info.engine, info.size_px, info.pitch_arcmin, info.wavelength_nm,
        info.energy_outside, info.seconds, info.reason,
    )
    if cache:
        _CACHE.put(key, image, dataclasses.asdict(info), folder)
    return image, info


class _PSFOptions(TypedDict, total=False):
    """The keyword arguments of :func:`psf` other than ``return_info`` (for the overloads)."""

    defocus_dpt: float
    wavelength_nm: float | None
    pitch_arcmin: float
    method: str
    size_px: int | None
    tolerance: float
    n_rays: int | None
    cache: bool
    cache_dir: str | os.PathLike[str] | None


@overload
def psf(
    optics: Wavefront | Eye, *, return_info: Literal[False] = ..., **options: Unpack[_PSFOptions]
) -> npt.NDArray[np.float64]: ...
@overload
def psf(
    optics: Wavefront | Eye, *, return_info: Literal[True], **options: Unpack[_PSFOptions]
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
    cache_dir: str | os.PathLike[str] | None = None,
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
        See :mod:`vrr.pointspread`.
    size_px : int, optional
        Odd field side in pixels; computed over all of it. Default: fitted to the PSF.
    tolerance : float, default 0.01
        Largest fraction of the energy an automatic field may leave outside (HDR scenes with
        bright lights want less: the halo is what makes glare).
    n_rays : int, optional
        Geometric method: pupil samples (default ``max(10⁶, 16 per pixel of the blur disk)``).
    cache : bool, default True
        Use the in-memory and the on-disk cache (``cache_dir``, else ``$VRR_PSF_CACHE``, else
        the user's cache folder; :mod:`vrr.pointspread.cache`).
    cache_dir : path, optional
        Folder of the on-disk cache.
    return_info : bool, default False
        Also return a :class:`PSFInfo`.

    Returns
    -------
    ndarray, shape (n, n), float64
        Odd ``n``, centred on pixel ``(n // 2, n // 2)``, summing to 1, non-negative (but for
        a ray deposit's lobes, :mod:`vrr.pointspread`); columns increase to the patient's
        right, rows downward. With ``return_info``, ``(psf, info)``.

    Raises
    ------
    ValueError
        For an invalid argument (naming it).
    MemoryBudgetError
        When the PSF would need more working memory than the budget (:mod:`vrr.memory`; also a
        ``ValueError``); the message gives the size.

    Examples
    --------
    >>> import vrr
    >>> kernel = vrr.psf(vrr.load_eye("typical-6mm"), defocus_dpt=1.0)
    >>> kernel.shape[0] % 2, round(float(kernel.sum()), 12)
    (1, 1.0)
    """
    request = PSFRequest.from_optics(
        optics, defocus_dpt=defocus_dpt, wavelength_nm=wavelength_nm, pitch_arcmin=pitch_arcmin,
        method=method, size_px=size_px, tolerance=tolerance, n_rays=n_rays,
    )
    image, info = compute_psf(request, cache=cache, cache_dir=cache_dir)
    return (image, info) if return_info else image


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
    cache_dir: str | os.PathLike[str] | None = None,
    return_info: bool = False,
) -> npt.NDArray[np.float64] | tuple[npt.NDArray[np.float64], list[list[PSFInfo]]]:
    """One PSF per sRGB channel (R, G, B), each integrated over the channel's spectral weight.

    Parameters
    ----------
    optics : Wavefront or Eye
        As :func:`psf`. An :class:`Eye`'s ``chromatic`` mode decides the channels:
        ``"retinal"`` and ``"none"`` give each channel its own PSF; ``"luminance"`` gives all
        three the same PSF, the photopic ``V(λ)``-weighted mean over wavelengths placed by
        their chromatic defocus, denser where one comes into focus, as many as the spectral
        error needs (:mod:`vrr.pointspread.focus_nodes`), each with its chromatic defocus
        (:mod:`vrr.optics.eye`). A :class:`Wavefront` is treated as ``"retinal"`` without
        chromatic defocus.
    spectrum : {"cie", "simple"}
        ``"cie"``: wavelengths weighted by the clipped sRGB colour-matching functions
        (:mod:`vrr.pointspread.spectral`): through a chromatic :class:`Eye` placed by their
        chromatic defocus like the luminance mode's, else ``n_wavelengths`` equal-weight ones
        per channel. ``"simple"``: one wavelength per channel, 700 / 510 / 440 nm.
    n_wavelengths : int, default 3
        Wavelengths per channel for ``"cie"``; through a chromatic :class:`Eye` it scales the
        count :mod:`~vrr.pointspread.focus_nodes` calibrates (``n_wavelengths / 3`` of it).
    Other parameters
        As :func:`psf`; ``size_px`` (or the automatic field, the largest any wavelength needs)
        is shared by the three channels. On the automatic field a wavelength whose own field
        is set by a smaller geometric spread is computed on that field and zero-padded, if it
        leaves at most 0.15 % of its light outside (:mod:`vrr.pointspread.node_fields`; its
        info's ``size_px`` says which).

    Returns
    -------
    ndarray, shape (3, n, n), float64
        Each channel odd, centred and summing to 1 (non-negative but for a ray deposit's
        lobes), in the patient's view. With
        ``return_info``, also ``infos[channel][k]`` for each wavelength.
    """
    options = (("pitch_arcmin", pitch_arcmin), ("method", method), ("size_px", size_px),
               ("tolerance", tolerance), ("n_rays", n_rays))
    try:
        plan = _set_plan(optics, defocus_dpt, spectrum, n_wavelengths, options)
    except TypeError:  # an unhashable argument: plan it unmemoised (it validates as usual)
        plan = _set_plan.__wrapped__(optics, defocus_dpt, spectrum, n_wavelengths, options)
    mode, wavelengths, weights, requests, hybrid_set, set_key = plan
    # the whole set is one cache entry, found before any field is planned
    folder = resolve_cache_dir(cache_dir) if cache else None
    if cache:
        hit = _CACHE.get(set_key, folder)
        if hit is not None:
            image, stored = hit
            if return_info:
                infos = [
                    [PSFInfo(**{**info, "from_cache": True}) for info in channel]
                    for channel in stored["infos"]
                ]
                return image, infos
            return image

    if hybrid_set:
        out, infos = _hybrid_channels(requests, weights, size_px)
        if cache:
            stored = {"infos": [[dataclasses.asdict(i) for i in channel] for channel in infos]}
            _CACHE.put(set_key, out, stored, folder)
        return (out, infos) if return_info else out

    # the channels share one field, the largest any wavelength needs; a wavelength whose own
    # blur is smaller may be computed on its own field (vrr.pointspread.node_fields). The set
    # is cached as a whole (below); its wavelengths are not stored on their own
    results = node_fields.node_psfs(requests, lambda request: compute_psf(request, cache=False))
    n = results[0][0].shape[0]
    channels = wavelengths.shape[0]
    out = np.zeros((channels, n, n), dtype=np.float64)
    infos: list[list[PSFInfo]] = [[] for _ in range(channels)]
    for index, (image, info) in enumerate(results):
        channel, k = divmod(index, wavelengths.shape[1])
        out[channel] += weights[channel, k] * image
        infos[channel].append(info)
    out /= out.sum(axis=(1, 2), keepdims=True)
    if channels == 1:  # luminance: the same PSF in R, G and B, exactly
        out = np.repeat(out, 3, axis=0)
        infos = infos * 3
    if cache:
        stored = {"infos": [[dataclasses.asdict(info) for info in channel] for channel in infos]}
        _CACHE.put(set_key, out, stored, folder)
    return (out, infos) if return_info else out


@lru_cache(maxsize=4096)
def _set_plan(
    optics: Wavefront | Eye,
    defocus_dpt: float,
    spectrum: str,
    n_wavelengths: int,
    option_items: tuple[tuple[str, object], ...],
) -> tuple[str, np.ndarray, np.ndarray, tuple[PSFRequest, ...], bool, str]:
    """:func:`psf_rgb`'s mode, wavelengths, weights, requests, whether it is a hybrid set, and
    the set's cache key.

    Memoised: a pure function of hashable, immutable arguments (frozen optics and requests,
    read-only arrays). A simulation asks for the same planes on every frame, and building and
    hashing a set's requests costs more than the cache hit it leads to.
    """
    mode = optics.chromatic if isinstance(optics, Eye) else "retinal"
    if one_of(spectrum, "spectrum", SPECTRA) == "simple":
        wavelengths = np.array(spectral.SIMPLE_WAVELENGTHS_NM)[:, None]
        weights = np.ones((3, 1))
    else:
        wavelengths, weights = spectral.channel_wavelengths(n_wavelengths)
        if mode == "retinal" and isinstance(optics, Eye):  # nodes by chromatic defocus
            wavelengths, weights = focus_nodes.eye_nodes(optics, defocus_dpt, n_wavelengths, 3)
    if mode == "luminance":
        # one photopic-weighted PSF for all three channels, its wavelengths placed by their
        # chromatic defocus (vrr.pointspread.focus_nodes), as many as its error needs
        wavelengths, weights = focus_nodes.eye_nodes(optics, defocus_dpt, n_wavelengths, 1)
    options = dict(option_items)
    hybrid_set = options["method"] == "hybrid" and isinstance(optics, Eye) and spectrum == "cie"
    if hybrid_set:
        # one shared ray set per channel integrates many wavelengths (vrr.pointspread.hybrid)
        wavelengths, weights = _hybrid_nodes(mode)
    elif options["method"] == "auto" and isinstance(optics, Eye) and spectrum == "cie":
        # at a coarse pyramid level's pitch, a blur of many waves: the hybrid on the set's own
        # nodes (engine.hybrid_suits)
        hybrid_set = _auto_hybrid(optics, defocus_dpt, wavelengths, options)
    requests = [
        PSFRequest.from_optics(optics, defocus_dpt=defocus_dpt, wavelength_nm=float(lam), **options)
        for lam in wavelengths.ravel()
    ]
    wavelengths = np.array(wavelengths)
    weights = np.array(weights)
    wavelengths.flags.writeable = False
    weights.flags.writeable = False
    key = _set_key(mode, requests, weights)
    return mode, wavelengths, weights, tuple(requests), hybrid_set, key


def _auto_hybrid(eye: Eye, defocus_dpt: float, wavelengths: np.ndarray, options: dict) -> bool:
    """Whether ``auto`` takes the hybrid for this set (:func:`~vrr.pointspread.engine.
    hybrid_suits`, from the node of least RMS wavefront error)."""
    if options["pitch_arcmin"] < AUTO_HYBRID_MIN_PITCH_ARCMIN:
        return False
    rms_waves, blur_rad = sharpest_node(eye, defocus_dpt, wavelengths)
    return hybrid_suits(rms_waves=rms_waves, blur_rad=blur_rad,
                        pitch_arcmin=options["pitch_arcmin"])


def sharpest_node(eye: Eye, defocus_dpt: float, wavelengths: npt.ArrayLike
                  ) -> tuple[float, float]:
    """RMS wavefront error (waves) and defocus blur radius (rad) of the node of ``wavelengths``
    (nm) with the least RMS error in waves, for ``eye`` at ``defocus_dpt``."""
    fronts = [eye.wavefront_at(defocus_dpt, float(lam)) for lam in np.ravel(wavelengths)]
    sharpest = min(fronts, key=lambda wf: wf.rms_um / wf.wavelength_nm)
    return sharpest.rms_um * 1e3 / sharpest.wavelength_nm, defocus_blur_rad(sharpest)


def _hybrid_nodes(mode: str) -> tuple[np.ndarray, np.ndarray]:
    """Wavelengths and weights, ``(channels, K)``, of the polychromatic hybrid's channels."""
    k = hybrid.POLYCHROMATIC_NODES
    if mode == "luminance":
        nodes, node_weights = spectral.luminance_wavelengths(k)
        return nodes[None, :], node_weights[None, :]
    return spectral.channel_wavelengths(k)


def _hybrid_channels(
    requests: list[PSFRequest], weights: np.ndarray, size_px: int | None
) -> tuple[np.ndarray, list[list[PSFInfo]]]:
    """psf_rgb's channels by the polychromatic hybrid (requests ordered channel-major)."""
    start = time.perf_counter()
    first = requests[0]
    wf = first.wavefront
    base = TensorPolynomial(wf.replace({4: 0.0}))
    channels, k = weights.shape
    images, details = [], []
    for c in range(channels):
        chunk = requests[c * k : (c + 1) * k]
        c20 = np.array([r.wavefront.coefficient(2, 0) for r in chunk])
        lams = np.array([r.wavelength_nm for r in chunk])
        image, outside, rays = hybrid.polychromatic_hybrid(
            base, c20, weights[c], lams, pupil_diameter_mm=wf.pupil_diameter_mm,
            pitch_arcmin=first.pitch_arcmin, tolerance=first.tolerance,
            rho_per_mm2=first.stiles_crawford_rho, n_samples=first.n_rays, seed=c,
        )
        images.append(image)
        details.append((outside, rays, float(np.sum(lams * weights[c]))))
    n = size_px if size_px is not None else max(image.shape[0] for image in images)
    out = np.zeros((channels, n, n))
    for c, image in enumerate(images):
        out[c] = node_fields.fit(image, n)
        if size_px is not None:
            kept = float(out[c].sum())
            details[c] = (1.0 - kept * (1.0 - details[c][0]), *details[c][1:])
    out /= out.sum(axis=(1, 2), keepdims=True)
    seconds = (time.perf_counter() - start) / channels
    infos = []
    for c in range(channels):
        outside, rays, mean_nm = details[c]
        infos.append([PSFInfo(
            method="hybrid", requested=first.method,
            reason="requested (polychromatic set)" if first.method == "hybrid"
            else "auto: a blur of many waves at a coarse pitch (polychromatic set)",
            engine="rays+fft", size_px=n, pitch_arcmin=first.pitch_arcmin,
            wavelength_nm=mean_nm, pupil_diameter_mm=wf.pupil_diameter_mm,
            energy_outside=outside, tolerance=first.tolerance, pupil_samples=0, oversample=1,
            fft_size=0, rays=rays, geometric_radius_arcmin=0.0,
            diffraction_arcmin=mean_nm * 1e-6 / wf.pupil_diameter_mm / ARCMIN_RAD,
            rms_waves=wf.rms_um * 1e3 / mean_nm, negative_clipped=0.0, seconds=seconds,
        )])
    if channels == 1:
        out = np.repeat(out, 3, axis=0)
        infos = infos * 3
    return out, infos


def _set_key(mode: str, requests: list[PSFRequest], weights: np.ndarray) -> str:
    """Cache key of a whole :func:`psf_rgb` result: its mode, requests and weights."""
    text = repr(("psf_rgb", mode, [r.key for r in requests], weights.tolist()))
    return hashlib.sha256(text.encode()).hexdigest()


# ------------------------------------------------------------------------ cache control
def clear_cache() -> None:
    """Empty the in-memory PSF cache and reset its counters (on-disk files stay)."""
    _CACHE.clear()


def cache_stats() -> CacheStats:
    """A snapshot of the in-memory cache's counters (hits, disk hits, misses, entries, bytes)."""
    return CacheStats(**dataclasses.asdict(_CACHE.stats))
