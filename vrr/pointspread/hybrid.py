"""Geometric-plus-diffraction PSF kernel: the ray histogram convolved with the pupil's Airy.

Where the blur is many times the diffraction scale the wave PSF is, to a good approximation,
the pupil's slope histogram (where each part of the pupil sends its light,
:mod:`~vrr.pointspread.geometric`) blurred by the diffraction pattern of the clear pupil
(Airy, with the same Stiles-Crawford apodisation). What the approximation misses is the Fresnel
ringing of the blur's edge; ``vrr bench psf`` measures its L1 error against the converged wave
PSF, and :func:`vrr.pointspread.choose_method` picks this kernel only where that error is small.
Its cost grows with the blur's area only through the rays splatted (a fixed number per pixel
of the blur disk) and one FFT convolution, where the wave method's grows with the area times
the square of the pupil sampling.

The diffraction pattern is a wave PSF of the aberration-free pupil (:func:`diffraction_kernel`),
memoised per pupil, wavelength, apodisation, pitch and tolerance: every plane of an eye shares
it.

Polychromatic (:func:`polychromatic_hybrid`, used by :func:`vrr.pointspread.psf_rgb`): the
wavelengths of one channel differ only in their chromatic defocus, and the slope field is
affine in the defocus, ``∇W = ∇W₀ + 4√3 c₂₀ u / R²``. So one stratified ray set serves them all:
each ray is given one wavelength node (a seeded random assignment, so every node sees the
whole pupil), its slope is ``∇W₀`` (evaluated once) plus its node's defocus term, and one
histogram of all rays is convolved with the nodes' weighted diffraction patterns. The cost of
a channel is that of one monochromatic hybrid PSF however many wavelengths it integrates.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.fft as sfft

from vrr.memory import require
from vrr.pointspread.geometric import (
    geometric_intensity,
    grid_size,
    jittered_axes,
    ray_histogram,
    rays_for_blur,
)
from vrr.pointspread.polynomial import TensorPolynomial
from vrr.pointspread.request import MAX_SIZE_PX
from vrr.units import ARCMIN_RAD

__all__ = [
    "RAYS_PER_PIXEL",
    "MIN_RAYS",
    "POLYCHROMATIC_NODES",
    "diffraction_kernel",
    "hybrid_intensity",
    "polychromatic_hybrid",
]

#: Rays per pixel of the blur disk. Against the converged polychromatic wave PSF the
#: polychromatic hybrid's L1 error is 0.19 (emmetrope, 6 D) at 4 rays per pixel and 0.12 at 32:
#: the rest is the physics it leaves out (the Fresnel rings), not noise.
RAYS_PER_PIXEL = 16
#: Fewest rays (a small blur still gets a well-filled histogram).
MIN_RAYS = 20_000
#: Wavelength nodes per channel of the polychromatic hybrid (they share one ray set, so more
#: nodes cost almost nothing; 16 leaves the node spacing's own error near 1e-3).
POLYCHROMATIC_NODES = 16
#: Rows of the ray grid processed at once (bounds the working memory).
_ROWS_PER_CHUNK = 256


@lru_cache(maxsize=64)
def diffraction_kernel(
    pupil_diameter_mm: float,
    wavelength_nm: float,
    rho_per_mm2: float,
    pitch_arcmin: float,
    tolerance: float,
) -> tuple[np.ndarray, float]:
    """The clear pupil's pixel-integrated PSF (patient's view, sums to 1) and its light outside.

    Read-only; memoised (a pure function of its arguments) so the planes of an eye share it.
    """
    from vrr.optics.wavefront import Wavefront
    from vrr.pointspread.engine import evaluate
    from vrr.pointspread.request import PSFRequest

    request = PSFRequest(
        Wavefront({}, pupil_diameter_mm, wavelength_nm),
        stiles_crawford_rho=rho_per_mm2,
        pitch_arcmin=pitch_arcmin,
        method="wave",
        tolerance=tolerance,
    )
    image, info = evaluate(request)
    image.flags.writeable = False
    return image, info.energy_outside


def hybrid_intensity(
    poly: TensorPolynomial,
    *,
    n_px: int,
    pitch_rad: float,
    n_samples: int,
    kernel: np.ndarray,
    rho_per_mm2: float = 0.0,
) -> tuple[np.ndarray, float, int]:
    """Ray histogram of ``n_px - kernel_side + 1`` pixels convolved with ``kernel``.

    Returns the ``n_px × n_px`` intensity (``[s_y, s_x]``, OSA axes), the fraction of the rays'
    weight inside the histogram's field and the rays traced. ``kernel`` is in the patient's
    view; the histogram is in OSA order, so the kernel is flipped on both axes to match.
    """
    side = n_px - kernel.shape[0] + 1
    histogram, inside, rays = geometric_intensity(
        poly, n_px=side, pitch_rad=pitch_rad, n_samples=n_samples, rho_per_mm2=rho_per_mm2
    )
    return _full_convolution(histogram, kernel[::-1, ::-1]), inside, rays


def _full_convolution(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The full 2-D linear convolution of ``a`` and ``b`` by real FFTs (``scipy.signal.
    fftconvolve(a, b, mode="full")``, without importing ``scipy.signal``: 1-2 s on a cold
    process, most of the first hybrid PSF's time)."""
    shape = tuple(int(p + q - 1) for p, q in zip(a.shape, b.shape, strict=True))
    fast = tuple(sfft.next_fast_len(n, real=True) for n in shape)
    product = sfft.rfft2(a, s=fast) * sfft.rfft2(b, s=fast)
    return sfft.irfft2(product, s=fast)[: shape[0], : shape[1]]


def _node_pattern(cells: int, weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Node of each pupil cell: every ``b × b`` block holds each node in proportion to its weight.

    A random assignment puts a node's rays in clumps and gaps (noise of the order of the
    chromatic spread); tiling the pupil with one shuffled block of ``b² >= K`` slots, whose
    slots are dealt to the nodes by weight, gives every node an even share of every part of
    the pupil (stratified in the pupil and in wavelength).
    """
    k = len(weights)
    b = max(2, int(np.ceil(np.sqrt(k))))
    slots = b * b
    cumulative = np.cumsum(weights / weights.sum())
    deal = np.searchsorted(cumulative, (np.arange(slots) + 0.5) / slots)
    block = rng.permutation(np.minimum(deal, k - 1)).reshape(b, b)
    index = np.arange(cells)
    return block[(index % b)[:, None], (index % b)[None, :]]


def _combined_kernel(
    pupil_diameter_mm: float,
    wavelengths_nm: np.ndarray,
    weights: np.ndarray,
    rho_per_mm2: float,
    pitch_arcmin: float,
    tolerance: float,
) -> tuple[np.ndarray, float]:
    """``Σ w_k Airy_k`` on one odd field and its weighted light outside (weights sum to 1)."""
    kernels = [
        diffraction_kernel(pupil_diameter_mm, float(lam), rho_per_mm2, pitch_arcmin, tolerance)
        for lam in wavelengths_nm
    ]
    side = max(image.shape[0] for image, _ in kernels)
    combined = np.zeros((side, side))
    outside = 0.0
    for (image, out), weight in zip(kernels, weights, strict=True):
        lo = (side - image.shape[0]) // 2
        combined[lo : lo + image.shape[0], lo : lo + image.shape[0]] += weight * image
        outside += weight * out
    return combined, outside


def polychromatic_hybrid(
    base: TensorPolynomial,
    c20_um: np.ndarray,
    weights: np.ndarray,
    wavelengths_nm: np.ndarray,
    *,
    pupil_diameter_mm: float,
    pitch_arcmin: float,
    tolerance: float,
    rho_per_mm2: float = 0.0,
    n_samples: int | None = None,
    seed: int = 0,
) -> tuple[np.ndarray, float, int]:
    """The weighted mean over wavelength nodes of hybrid PSFs, from one shared ray set.

    Parameters
    ----------
    base : TensorPolynomial
        The wavefront without its ``c(2,0)`` term (µm).
    c20_um, weights, wavelengths_nm : ndarray, shape (K,)
        Each node's total ``c(2,0)`` (defocus and chromatic shift), weight (sum 1) and
        wavelength.

    Returns
    -------
    psf : ndarray
        Odd-sized, patient's view, summing to 1.
    outside : float
        Fraction of the light outside the field.
    rays : int
        Rays traced.
    """
    radius = base.radius_mm
    pitch_rad = pitch_arcmin * ARCMIN_RAD
    rate = 4.0 * np.sqrt(3.0) * 1e-3 / radius**2  # rad of slope per mm of u per µm of c(2,0)
    # |∇W| is convex in c(2,0) at every u: the extreme nodes bound the largest slope
    u = np.linspace(-radius, radius, 129)
    gx0, gy0 = base.grid_slopes(u, u)
    disk = (u[None, :] ** 2 + u[:, None] ** 2) <= radius * radius
    max_slope = 0.0
    for c20 in (float(c20_um.min()), float(c20_um.max())):
        gx = gx0 + c20 * rate * u[None, :]
        gy = gy0 + c20 * rate * u[:, None]
        max_slope = max(max_slope, float(np.sqrt(np.max((gx * gx + gy * gy)[disk]))))
    half = int(np.ceil(max_slope / pitch_rad + 1.5 - 1e-9))
    side = 2 * max(half, 1) + 1
    if side > MAX_SIZE_PX:
        raise ValueError(
            f"the hybrid PSF's field would be {side} px wide (at most {MAX_SIZE_PX}); use a "
            "coarser pitch_arcmin"
        )
    if n_samples is None:
        n_samples = rays_for_blur(max_slope, pitch_rad, minimum=MIN_RAYS, per_pixel=RAYS_PER_PIXEL)
    # histogram + padded splat + the convolution's transforms: about ten field-sized arrays
    require(
        10 * 16 * (side + 64) ** 2 + 8 * 24 * _ROWS_PER_CHUNK * grid_size(n_samples),
        f"this hybrid PSF ({side} px field, {n_samples} rays)",
        "use a coarser pitch_arcmin or method='wave'",
    )
    cells = grid_size(n_samples)
    rng = np.random.default_rng(seed)
    x, y = jittered_axes(radius, cells, rng)
    node = _node_pattern(cells, weights, rng)
    histogram, total, rays = ray_histogram(base, x, y, n_px=side, pitch_rad=pitch_rad,
                                           rho_per_mm2=rho_per_mm2,
                                           defocus_rate=c20_um[node] * rate)
    inside_fraction = float(histogram.sum() / total) if total > 0 else 0.0
    kernel, kernel_outside = _combined_kernel(
        pupil_diameter_mm, wavelengths_nm, weights, rho_per_mm2, pitch_arcmin, tolerance
    )
    # OSA order [s_y, s_x] -> patient's view (flip both axes), then blur by diffraction
    image = _full_convolution(histogram[::-1, ::-1], kernel)
    image = np.maximum(image, 0.0)
    image /= image.sum()
    outside = max(0.0, 1.0 - inside_fraction * (1.0 - kernel_outside))
    return image, outside, rays
