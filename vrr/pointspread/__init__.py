"""The PSF engine: object-space point-spread functions of an eye at the image's pixel pitch.

:func:`psf` gives one PSF (one wavelength); :func:`psf_rgb` one per sRGB channel. Both return
float64 arrays, odd-sized and square, centred on the middle pixel, summing to 1, in the
patient's-view orientation; non-negative, but for the small negative lobes of the geometric
method's ray deposit (at most :data:`~vrr.pointspread.geometric.DEPOSIT_NEGATIVE_MAX` of
the light; :mod:`vrr.pointspread.geometric`, "The deposit"). Underneath, one frozen
:class:`PSFRequest` describes each PSF completely; it is the engine's input and its cache key
(:func:`compute_psf`).

Modules: :mod:`~vrr.pointspread.api` (the public functions), :mod:`~vrr.pointspread.request`
(:class:`PSFRequest`, :class:`PSFInfo`), :mod:`~vrr.pointspread.engine` (method, field, memory,
normalisation), :mod:`~vrr.pointspread.wave`, :mod:`~vrr.pointspread.geometric` and
:mod:`~vrr.pointspread.hybrid` (the kernels; the wave kernel's cell-averaged pupil samples in
:mod:`~vrr.pointspread.pupil_samples`), :mod:`~vrr.pointspread.polynomial` (fast exact
wavefront evaluation),
:mod:`~vrr.pointspread.cache` (memory + disk) and :mod:`~vrr.pointspread.spectral` (sRGB
channel weights and the photopic V(λ) of the luminance mode, from the CIE table), whose
luminance and retinal wavelengths :mod:`~vrr.pointspread.focus_nodes` places by chromatic defocus.
:mod:`~vrr.pointspread.sets` computes many planes' sets over worker threads
(:func:`psf_rgb_planes`); :mod:`~vrr.pointspread.node_fields` gives a set's wavelengths their
fields (their own where the geometric spread sets it, else the set's shared one).
:mod:`~vrr.pointspread.subaperture` splits a geometric PSF by pupil cell (for the layered
engine).
:mod:`~vrr.pointspread.quadrature` is the independent reference (:func:`reference_psf`: the
pupil integral by Gauss–Legendre quadrature, no FFT) that the engine is tested against.

Sign chain (stated here once; tested in ``tests/pointspread/test_orientation.py``)
----------------------------------------------------------------------------------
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
    ``|F{A exp(i 2π W/λ)}|²``, sampled and pixel-integrated as in :mod:`vrr.pointspread.wave`.
``"geometric"``
    The RAYS ray-slope histogram over ≥ 10⁶ stratified pupil samples, each ray deposited with
    the Keys cubic (the kernel for a pixel image, no added blur),
    :mod:`vrr.pointspread.geometric`. It has no diffraction: no Airy core and no halo.
``"hybrid"``
    The ray histogram convolved with the clear pupil's diffraction pattern,
    :mod:`vrr.pointspread.hybrid`: diffraction's core and halo, but not the Fresnel ringing of
    the blur's edge. ``vrr bench psf`` measures it at L1 ≈ 0.1 against the converged wave PSF
    (that ringing, and the rays' noise), so ``auto`` does not choose it at the image's pitch;
    for a :func:`psf_rgb` set asked for at a coarse pyramid level's pitch (1′ or more) whose
    sharpest wavelength has a blur of many waves, ``auto`` takes the polychromatic hybrid on
    the set's own nodes: its transfer function is then within 0.01 of the wave set's at every
    frequency (:func:`~vrr.pointspread.engine.hybrid_suits`).
``"auto"``
    Geometric when diffraction is negligible at this pitch, wave otherwise. The criterion
    (:func:`choose_method`): the diffraction scale ``λ/D`` is below
    :data:`AUTO_MAX_DIFFRACTION_PX` pixels, the wavefront error is at least
    :data:`AUTO_MIN_RMS_WAVES` waves RMS (the geometric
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

from vrr.pointspread.api import SPECTRA, cache_stats, clear_cache, compute_psf, psf, psf_rgb
from vrr.pointspread.cache import ENV_CACHE_DIR, CacheStats
from vrr.pointspread.engine import (
    AUTO_MAX_DIFFRACTION_PX,
    AUTO_MIN_RMS_WAVES,
    AUTO_MIN_TOLERANCE,
    DEFAULT_RAYS,
    HALO_CONSTANT,
    MAX_GROWTH,
    choose_method,
)
from vrr.pointspread.quadrature import reference_psf
from vrr.pointspread.request import (
    DEFAULT_TOLERANCE,
    MAX_RAYS,
    MAX_SIZE_PX,
    METHODS,
    MIN_RAYS,
    PSFInfo,
    PSFRequest,
)
from vrr.pointspread.sets import psf_rgb_planes
from vrr.pointspread.spectral import SIMPLE_WAVELENGTHS_NM, channel_wavelengths

__all__ = [
    "psf",
    "psf_rgb",
    "psf_rgb_planes",
    "compute_psf",
    "reference_psf",
    "PSFRequest",
    "PSFInfo",
    "CacheStats",
    "clear_cache",
    "cache_stats",
    "choose_method",
    "channel_wavelengths",
    "METHODS",
    "SPECTRA",
    "SIMPLE_WAVELENGTHS_NM",
    "DEFAULT_TOLERANCE",
    "DEFAULT_RAYS",
    "MIN_RAYS",
    "MAX_RAYS",
    "MAX_SIZE_PX",
    "MAX_GROWTH",
    "HALO_CONSTANT",
    "AUTO_MAX_DIFFRACTION_PX",
    "AUTO_MIN_RMS_WAVES",
    "AUTO_MIN_TOLERANCE",
    "ENV_CACHE_DIR",
]
