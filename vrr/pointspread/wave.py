"""Wave-optics PSF kernel: ``|F{A exp(i 2π W / λ)}|²``, pixel-integrated at the image pitch.

Pure numerics on primitives (the public entry point is :func:`vrr.pointspread.psf`;
:mod:`vrr.pointspread` states the sign chain). Angles ``s`` are in radians in the OSA axes,
pupil coordinates ``u`` in mm; the arrays returned here are indexed ``[s_y, s_x]`` with both
increasing, and :mod:`vrr.pointspread.engine` flips them into the patient's view.

Sampling (all chosen from the wavefront, see :func:`plan_wave`)
-----------------------------------------------------------------
* Angular sub-pitch ``ds = pitch / q`` with ``q = ceil(2 D ds_0 / λ)`` so that the intensity,
  whose spectrum (the OTF) is cut off at ``D / λ`` cycles per radian, is Nyquist sampled.
* Pupil step ``du``: at most ``λ / (2 max|∇W|)`` (phase step below π per sample, so the pupil
  phase never aliases), and small enough that the DFT's angular period ``λ / du`` is
  :data:`PERIOD_FACTOR` times the computed field (the periodic replicas of the PSF stay outside).
  At least :data:`MIN_PUPIL_SAMPLES` across the pupil. Each sample is the pupil function
  averaged over its cell: the exact area of the cell inside the rim
  (:func:`vrr.optics.pupil.disk_cell_coverage`) times the cell average of the locally linear
  phase (a cell the rim crosses: the phase averaged over its covered part only,
  :func:`vrr.pointspread.pupil_samples.covered_phasor`). The sampled pupil is then the true
  pupil convolved with one cell, so the transform is
  divided by the cell's response ``sinc(s_x du/λ) sinc(s_y du/λ)``; what remains is the halo
  beyond the DFT period folding back, which the minimum sample count bounds. Against the exact
  pixel-integrated Airy pattern this gives L1 ≈ 3e-4 at 2, 3 and 6 mm (a point-sampled rim
  with a linear ramp gave 5e-3: the ramp is a blur the halo pays for); against the quadrature
  reference (:mod:`vrr.pointspread.quadrature`) aberrated 3-6 mm pupils are within 1.5e-3.
* Precision: the phase is reduced to [-1/2, 1/2] waves in float64, then the phasor and the
  FFT run in single precision (float32 SIMD sin/cos are ~20x faster than float64's; the
  complex64 FFT moves half the bytes), which moves the PSF by at most ~2e-7 of its peak; the
  intensity, its pixel integration and the PSF are float64.
* Transform: a zero-padded FFT of size ``N = λ / (du ds)`` or a matrix Fourier transform
  ``U = E P E^T`` (``E_jk = exp(-2πi s_j u_k / λ)``, Soummer et al. 2007, Opt. Express 15:15935)
  that evaluates only the field's samples; :func:`plan_wave` picks the cheaper by an operation
  count.
* Pixel integration: the Nyquist-sampled intensity is band limited, so its box-filtered version
  (the pixel-integrated PSF) is obtained exactly by multiplying its spectrum by
  ``sinc(pitch ν_x) sinc(pitch ν_y)`` and sampling at the pixel centres (Goodman, Introduction
  to Fourier Optics, ch. 6, on the OTF of a detector aperture).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft

from vrr.optics.wavefront import Wavefront
from vrr.pointspread.polynomial import TensorPolynomial
from vrr.pointspread.pupil_samples import pupil_field, pupil_rows
from vrr.units import ARCMIN_RAD

__all__ = ["WavePlan", "plan_wave", "subsamples", "nyquist_subsamples", "wave_intensity",
           "defocus_blur_rad"]

#: The DFT period λ/du is at least this times the computed field, so replicas stay outside it.
#: Against the quadrature reference (``vrr bench psf``) 1.25 left ~1e-3 of L1 from the
#: neighbouring replicas' halos folding back on 6 mm aberrated pupils; 1.5 leaves 4e-4 to 1e-3
#: at about the same time (the FFT sizes it picks are often no larger), 2.0 halves that again
#: at 1.5-3x the time.
PERIOD_FACTOR = 1.5
#: Fewest pupil samples across the diameter. The DFT period is then at least this many λ/D,
#: and the Airy halo beyond half of it (``≈ (2/π²) · 2 / MIN_PUPIL_SAMPLES`` of the light)
#: folds back thinly: 58 samples left L1 3e-3 against the exact Airy, 110 leave 4e-4.
MIN_PUPIL_SAMPLES = 110
#: Cost of one complex multiply-add of the MFT (with its share of the kernel's exp) relative to
#: one ``n log2 n`` unit of the pruned FFT. Timed on the 2-core CI machine: the pruned FFT wins
#: nearly everywhere, the MFT only for tiny fields (a few tens of pixels), hence the high value.
_MFT_COST_PER_MAC = 0.4
#: :func:`subsamples` samples below the intensity's Nyquist rate only where the defocus term
#: alone blurs over this radius (pixels), ... (40 px took 2 D at 6 mm coarse, L1 7e-3 against
#: the quadrature reference; 60 px keeps every pupil up to 7 mm at <= 2 D on the Nyquist rate)
COARSE_MIN_BLUR_PX = 60.0
#: ... pixels of at most this pitch, arcmin: at a coarser pitch (a PSF asked for at a pyramid
#: level's pitch) the blur is still counted in pixels of this size, as the rim's aliased fine
#: fringes that set the limit are summed over the larger pixels. Measured against the Nyquist
#: rate on the same field at 2-8': L1 <= 8e-4 (4 and 6 mm, 3-10 D; 1e-4 to 2.7e-3 at 0.5'),
#: where counting coarse pixels would have kept the Nyquist rate at 1.3-2x the time
COARSE_REFERENCE_PITCH_ARCMIN = 0.5
#: ... its coefficient is this many times the RMS of the other non-tilt terms, ...
COARSE_DEFOCUS_RATIO = 3.0
#: ... and the tolerance is at least this. The L1 cost against the Nyquist-rate PSF on the same
#: field (tests/pointspread/test_subsampling.py, and a calibration over the presets) is
#: ~2e-3 to 8e-3 beyond 3 D on 4-7 mm pupils (the rim's fine fringes),
#: within this tolerance's own field truncation; near focus, where the fine structure carries
#: real light, it would be 0.02-0.1, hence the defocus rules.
COARSE_MIN_TOLERANCE = 0.01
#: Complex128 field-sized arrays alive at once (the MFT's field; the pixel integration's
#: spectrum, folded spectrum and inverse).
_FFT_ARRAYS = 3.0


@dataclass(frozen=True)
class WavePlan:
    """Sampling of one wave PSF (all lengths in samples)."""

    n_px: int  #: output field, pixels (odd)
    q: int  #: angular sub-samples per pixel
    ds_rad: float  #: angular sub-pitch
    du_mm: float  #: pupil sample step
    n_pupil: int  #: pupil samples across the diameter
    n_fft: int  #: FFT size (period of the DFT in sub-samples)
    engine: str  #: "fft" or "mft"
    bytes_needed: int  #: peak working memory estimate


def plan_wave(
    *,
    n_px: int,
    pitch_rad: float,
    pupil_diameter_mm: float,
    wavelength_mm: float,
    max_slope_rad: float,
    pupil_oversample: float = 1.0,
    engine: str | None = None,
    q: int | None = None,
) -> WavePlan:
    """Sampling for a wave PSF of ``n_px`` pixels; see the module notes for the rules.

    ``q`` (angular sub-samples per pixel) defaults to :func:`nyquist_subsamples`; a smaller one
    is exact at the pixel centres and aliases only the intensity's spectrum beyond ``q / 2``
    cycles per pixel (:func:`subsamples` says when that is allowed).
    """
    if q is None:
        q = nyquist_subsamples(pupil_diameter_mm, pitch_rad, wavelength_mm)
    ds = pitch_rad / q
    fine = fine_samples(n_px, q)
    du_limits = [
        wavelength_mm / (PERIOD_FACTOR * fine * ds),
        pupil_diameter_mm / MIN_PUPIL_SAMPLES,
    ]
    if max_slope_rad > 0.0:
        du_limits.append(wavelength_mm / (2.0 * max_slope_rad))
    du = min(du_limits) / pupil_oversample
    n_fft = sfft.next_fast_len(max(fine, math.ceil(wavelength_mm / (du * ds))))
    du_fft = wavelength_mm / (n_fft * ds)
    n_pupil_fft = math.ceil(pupil_diameter_mm / du_fft) + 2
    n_pupil_mft = math.ceil(pupil_diameter_mm / du) + 2
    # pruned 2-D FFT: n_pupil rows along x, then `fine` columns along y, plus the pixel filter
    filter_cost = fine * fine * math.log2(fine)
    cost_fft = (n_pupil_fft + fine) * n_fft * max(math.log2(n_fft), 1.0) + filter_cost
    cost_mft = _MFT_COST_PER_MAC * n_pupil_mft * fine * (n_pupil_mft + fine) + filter_cost
    # the peak of the FFT path's three stages: the complex64 row buffer with one column block's
    # float64/float32 temporaries (about 12 bytes per pupil sample); the row buffer with the
    # complex64 wanted columns and their float32 magnitudes; the float64 intensity with the
    # pixel integration's complex128 spectra
    rows_bytes = 8 * n_pupil_fft * n_fft
    bytes_fft = int(max(rows_bytes + 12 * n_pupil_fft**2, rows_bytes + 12 * n_fft * fine,
                        (8 + 16 * _FFT_ARRAYS) * fine * fine))
    bytes_mft = int(16 * (2 * n_pupil_mft * fine + n_pupil_mft**2 + 2 * fine * fine
                          + fine * n_pupil_mft))
    if engine is None:
        engine = "mft" if cost_mft < cost_fft else "fft"
    if engine == "fft":
        return WavePlan(n_px, q, ds, du_fft, n_pupil_fft, n_fft, "fft", bytes_fft)
    return WavePlan(n_px, q, ds, du, n_pupil_mft, 0, "mft", bytes_mft)


def nyquist_subsamples(pupil_diameter_mm: float, pitch_rad: float, wavelength_mm: float) -> int:
    """Sub-samples per pixel that Nyquist-sample the intensity: ``ceil(2 D pitch / λ)``."""
    return max(1, math.ceil(2.0 * pupil_diameter_mm * pitch_rad / wavelength_mm - 1e-9))


def subsamples(
    wavefront: Wavefront, *, pitch_rad: float, wavelength_mm: float, tolerance: float
) -> int:
    """Angular sub-samples per pixel for a wave PSF: the intensity's Nyquist rate, or fewer.

    A plane dominated by its defocus (the defocus term's blur radius at least
    :data:`COARSE_MIN_BLUR_PX` pixels, its coefficient at least :data:`COARSE_DEFOCUS_RATIO`
    times the RMS of the other non-tilt terms) at a tolerance of at least
    :data:`COARSE_MIN_TOLERANCE` is sampled at the field amplitude's Nyquist rate,
    ``max(2, ceil(D pitch / λ))`` (at most the intensity's): the field samples stay exact (no
    pupil folding) and only the intensity's spectrum beyond ``q / 2`` cycles per pixel, the
    faint fine fringes of a large blur's rim, aliases.
    """
    diameter = wavefront.pupil_diameter_mm
    full = nyquist_subsamples(diameter, pitch_rad, wavelength_mm)
    c = wavefront.coefficients_um
    c20 = abs(wavefront.coefficient(2, 0))
    others = math.sqrt(float(np.sum(c[3:4] ** 2) + np.sum(c[5:] ** 2)))
    counted_rad = min(pitch_rad, COARSE_REFERENCE_PITCH_ARCMIN * ARCMIN_RAD)
    blur_px = defocus_blur_rad(wavefront) / counted_rad
    coarse = (
        tolerance >= COARSE_MIN_TOLERANCE
        and blur_px >= COARSE_MIN_BLUR_PX
        and c20 >= COARSE_DEFOCUS_RATIO * others
    )
    if not coarse:
        return full
    amplitude = max(1, math.ceil(diameter * pitch_rad / wavelength_mm - 1e-9))
    return min(full, max(2, amplitude))


def defocus_blur_rad(wavefront: Wavefront) -> float:
    """Radius of the defocus term's blur, rad: the largest slope of ``c₂₀ √3 (2ρ² − 1)``,
    ``4√3 |c₂₀| / R`` (µm over mm)."""
    return 4.0 * math.sqrt(3.0) * abs(wavefront.coefficient(2, 0)) * 1e-3 \
        / wavefront.pupil_radius_mm


def fine_samples(n_px: int, q: int) -> int:
    """Angular samples per axis: a fast FFT length of whole pixels, at least one spare each side.

    Whole pixels (``m q`` samples) let the pixel filter fold the spectrum onto the pixel grid
    (:func:`_pixel_integrate`); the spare pixels keep the periodic filter's wrap outside.
    """
    return sfft.next_fast_len(n_px + 2) * q


def _pixel_integrate(intensity_t: np.ndarray, q: int, first: int, n_px: int) -> np.ndarray:
    """Box integrals over the pixels of a Nyquist-sampled intensity, at every ``q``-th sample.

    ``intensity_t`` is indexed ``[s_x, s_y]`` (transposed); the result ``[s_y, s_x]``, as the
    two passes each run along rows and transpose once between them, so that every transform
    reads contiguous memory (a strided column FFT costs about three times a row FFT).
    Per axis: the DFT (length ``m q``) times ``sinc(ν pitch)`` and the phase ramp that puts
    pixel 0's centre (sample ``first``) at index 0, folded modulo ``m`` (sampling every
    ``q``-th point of the inverse aliases the spectrum onto ``m`` bins), then an inverse DFT of
    length ``m``. Exactly the full-size filter sampled at the pixel centres, at about a third
    of its cost: the second axis and both inverses run on ``q`` times fewer points. The
    intensity and the filter are real, so both passes use real transforms (half spectra).
    """
    n = intensity_t.shape[0]
    # the filter at the half spectrum's bins (at an even length's last bin, n / 2, the sinc and
    # the ramp are the same as at fftfreq's -n / 2)
    k = np.arange(n // 2 + 1)
    weight = np.sinc(k * (q / n)) * np.exp((2j * np.pi * first / n) * k)  # ν in cycles/pixel
    rows = _integrate_rows(intensity_t, q, weight)  # [s_x, pixel y]
    pixels = _integrate_rows(np.ascontiguousarray(rows.T), q, weight)  # [pixel y, pixel x]
    return np.ascontiguousarray(pixels[:n_px, :n_px])


def _integrate_rows(array: np.ndarray, q: int, weight: np.ndarray) -> np.ndarray:
    """One axis of :func:`_pixel_integrate`: each real row filtered by ``weight`` (the half
    spectrum's), every ``q``-th sample kept.

    The fold sums the full spectrum ``P`` at ``k + j m`` (``j < q``) for the ``m // 2 + 1``
    bins the real inverse needs; a full bin ``i > n / 2`` is ``conj(P[n − i])``, so each ``j``
    adds at most one run of the half spectrum and one reversed, conjugated run.
    """
    n = array.shape[1]
    m = n // q
    bins = m // 2 + 1
    half = n // 2
    spectrum = sfft.rfft(array, axis=1, workers=-1)
    spectrum *= weight[None, :]
    folded = np.zeros((array.shape[0], bins), dtype=spectrum.dtype)
    for j in range(q):
        lo = j * m  # this fold's full bins: lo … lo + bins - 1
        direct = min(lo + bins, half + 1)
        if direct > lo:
            folded[:, : direct - lo] += spectrum[:, lo:direct]
        start = max(lo, half + 1)
        if start < lo + bins:  # full bins start … lo + bins - 1 from n - start down
            stop = n - (lo + bins)
            mirrored = spectrum[:, n - start : (stop if stop >= 0 else None) : -1]
            folded[:, start - lo :] += np.conj(mirrored)
    del spectrum
    return sfft.irfft(folded, n=m, axis=1, workers=-1, overwrite_x=True)


def _cell_response(s_rad: np.ndarray, du_mm: float, wavelength_mm: float) -> np.ndarray:
    """Transform of one pupil cell at the angles ``s`` (1-D; the 2-D response is its outer)."""
    return np.sinc(s_rad * (du_mm / wavelength_mm))


def wave_intensity(
    poly: TensorPolynomial,
    plan: WavePlan,
    *,
    wavelength_nm: float,
    rho_per_mm2: float = 0.0,
) -> tuple[np.ndarray, float]:
    """Pixel-integrated PSF (``[s_y, s_x]``, OSA axes, unnormalised) and its energy fraction.

    Returns
    -------
    psf : ndarray, shape (n_px, n_px)
        Pixel-integrated intensity, pixel ``k`` centred at ``s = (k - n_px // 2) * pitch``.
    inside : float
        Fraction of the pupil's total energy (Parseval) that falls inside the field.
    """
    wavelength_mm = wavelength_nm * 1e-6
    q, ds, n_px = plan.q, plan.ds_rad, plan.n_px
    fine = fine_samples(n_px, q)
    half = math.ceil(poly.radius_mm / plan.du_mm) + 1
    u = np.arange(-half, half + 1) * plan.du_mm
    options = dict(wavelength_nm=wavelength_nm, rho_per_mm2=rho_per_mm2)
    s = (np.arange(fine) - fine // 2) * ds
    # the intensity transposed, [s_x, s_y]: see _pruned_fft_intensity and _pixel_integrate
    if plan.engine == "fft":
        pupil, pupil_energy = pupil_rows(poly, u, plan.n_fft, **options)
        intensity_t = _pruned_fft_intensity(pupil, fine)
        total = pupil_energy * plan.n_fft * plan.n_fft
    else:
        pupil, pupil_energy = pupil_field(poly, u, **options)
        kernel = np.exp((-2j * np.pi / wavelength_mm) * np.outer(s, u))
        field_t = kernel @ pupil.T @ kernel.T
        intensity_t = field_t.real**2 + field_t.imag**2
        del field_t
        total = pupil_energy * (wavelength_mm / (plan.du_mm * ds)) ** 2
    del pupil
    # the samples are the cell-averaged pupil: divide the cell's transform out (the same
    # response on both axes)
    response2 = _cell_response(s, plan.du_mm, wavelength_mm) ** -2
    intensity_t *= response2[:, None]
    intensity_t *= response2[None, :]
    first = fine // 2 - q * (n_px // 2)  # sample of pixel 0's centre
    lo = first - q // 2
    box = intensity_t[lo : lo + n_px * q, lo : lo + n_px * q]
    inside = float(np.sum(box) / total) if total > 0 else 0.0
    # exact pixel (box) integration of the band-limited intensity: spectrum x sinc, resample
    pixels = _pixel_integrate(intensity_t, q, first, n_px)
    return pixels, min(inside, 1.0)


def _pruned_fft_intensity(rows: np.ndarray, fine: int) -> np.ndarray:
    """``|·|²`` of the central ``fine × fine`` samples of the 2-D DFT of a centred pupil,
    transposed: indexed ``[s_x, s_y]``.

    ``rows`` is the pupil (odd side ``m``) zero-padded to the DFT size ``n`` along x with
    wrapped indices (:func:`vrr.pointspread.pupil_samples.pupil_rows`). Equivalent to
    ``fftshift(fft2(ifftshift(padded pupil)))`` cropped, but transforms only the pupil's ``m``
    non-zero rows along x and only the wanted columns along y, places the data at wrapped
    indices instead of rolling (``fftshift`` on a 3000² array costs more than the FFT), and lays
    the wanted columns out as rows, so that both transforms read contiguous memory. The field is
    complex64 (half the memory traffic of complex128; it moves the PSF by at most ~2e-7 of its
    peak); the intensity, its pixel integration and the PSF are float64.
    """
    m, n = rows.shape
    half = m // 2
    rows = sfft.fft(rows, axis=1, workers=-1, overwrite_x=True)
    low = fine // 2  # wanted output angles: -low .. fine-low-1, wrapped modulo n
    cols = np.zeros((fine, n), dtype=np.complex64)  # [s_x, wrapped u_y]
    for dst, src in ((slice(0, m - half), slice(half, m)), (slice(n - half, n), slice(0, half))):
        cols[:low, dst] = rows[src, n - low :].T
        cols[low:, dst] = rows[src, : fine - low].T
    del rows
    cols = sfft.fft(cols, axis=1, workers=-1, overwrite_x=True)
    # |·| of the wanted columns only, then squared in float64: faster than re² + im² on the
    # complex array
    magnitude = np.empty((fine, fine), dtype=np.float32)
    np.abs(cols[:, n - low :], out=magnitude[:, :low])
    np.abs(cols[:, : fine - low], out=magnitude[:, low:])
    del cols
    return np.square(magnitude, dtype=np.float64)
