"""Geometric (ray) PSF kernel: the RAYS object-space PSF as a histogram of wavefront slopes.

Each pupil sample ``u`` sends its ray to the object-space angle ``s = +∇W(u)`` (OSA axes; the
sign chain is stated in :mod:`vrr.pointspread`), weighted by the apodisation's intensity
``A(u)²``. The samples are stratified: the pupil square is cut into ``G × G`` cells and each
cell gets one sample, jittered by a random offset per column (x) and per row (y). That keeps
the samples on a (jittered) tensor grid, so the slopes are two small matrix products
(:class:`vrr.pointspread.polynomial.TensorPolynomial`) rather than a per-ray Zernike sum, while the
jitter breaks the moiré a regular lattice makes against the pixel grid. Cells whose jittered
sample falls outside the pupil are dropped (Barsky 2004, "Vision-realistic rendering",
sec. 5.3, the object-space PSF).

The deposit
-----------
The PSF is a kernel for pixel images: vrr blurs an image whose pixels are box averages of the
scene, ``I[j] = (S ⊗ box)(j)``, by the discrete sum ``V[i] = Σ_j I[j] K[i − j]``, while the
eye's image is ``(S ⊗ box ⊗ P)(i)`` with ``P`` the continuous PSF. Reconstruct ``S ⊗ box``
between the pixel centres with an interpolating kernel ``φ``, ``(S ⊗ box)(y) ≈ Σ_j I[j] φ(y − j)``;
then ``(S ⊗ box ⊗ P)(i) ≈ Σ_j I[j] (φ ⊗ P)(i − j)``, so ``K[m] = (φ ⊗ P)(m)``, and for rays
``P = Σ_r w_r δ(s − s_r)`` that is each ray's weight deposited as ``w_r φ(m − s_r)``. The
deposit *is* the reconstruction of the input: a bilinear deposit interpolates the input
linearly, whose transfer ``sinc²(f)`` blurs a sharp texture (an added variance of 1/6 px² per
axis); nearest-pixel deposit is a box reconstruction (``sinc(f)``, and a blur narrower than a
pixel snaps to the grid). :func:`splat` deposits with the Keys cubic convolution kernel
(``a = −1/2``; Keys 1981, IEEE TASSP 29(6), 1153-1160): interpolating (``φ(0) = 1``,
``φ(±1) = φ(±2) = 0``, so a ray on a pixel centre, the in-focus delta, stays exact), a
partition of unity that reproduces quadratics (each ray's weight, centroid and second moment
are kept exactly: the deposit adds no blur), separable, symmetric, four pixels wide per axis
(:data:`DEPOSIT_REACH_PX`; the automatic field keeps the taps within
:data:`FIELD_MARGIN_PX`). Its transfer is flat to third order, so ``K`` approaches what an
ideal (sinc) reconstruction gives. The price is small negative lobes (``φ`` dips to −0.074 at
``|x| = 4/3``): ``K`` is negative next to a sharp rim or around a sub-pixel blur (−1 % to −16 %
of the light, the most for a ray midway between pixels), which are the interpolation's
sharpening, not light, and stay in the kernel. Against an independent reference (a disk PSF
convolved with box-filtered text and 1/f noise at 16× resolution, then box-averaged; disk radii
0-5 px) the Keys deposit gains 1.5-6 dB PSNR over the bilinear one on every case
(docs/guide/psf-accuracy.md, "The ray deposit").

To cost one :func:`numpy.bincount` over the rays rather than sixteen, each ray is first moved
to a cell of a field ``F`` times finer (:func:`fine_factor`: 5, 3 or 1, odd so that every pixel
centre is a cell centre and the delta stays exact), and the fine histogram is filtered onto the
pixels with the Keys weights at the cells' offsets (:func:`fine_reduce`). The move rounds with a
dither (:func:`fine_cells`): ray ``i`` at fine position ``y`` goes to cell ``⌊y + u_i⌋``, with
``u_i`` a low-discrepancy sequence over ``[0, 1)``, so over the rays it is unbiased. Rounding to
the nearest cell instead moved a pure tilt's centroid with every ray, by up to ``1 / (2F)`` px
(2.29 → 2.20 px at ``F = 5``, against the ray-traced eye's 2.29). The weight stays exact, the
centroid is kept to the sequence's discrepancy (``O(log N / N)``), and each ray's variance grows
by ``f (1 − f) / F²`` (``f`` its fraction of a cell; ``1 / (6 F²)`` = 0.0067 px² on average at
``F = 5``, against the bilinear deposit's 1/6); the deposit then costs less than the bilinear
one (four bincounts) on every field size.
"""

from __future__ import annotations

import math

import numpy as np

from vrr.optics.pupil import stiles_crawford_amplitude
from vrr.pointspread.polynomial import TensorPolynomial
from vrr.pointspread.request import MAX_RAYS

__all__ = ["DEPOSIT_NEGATIVE_MAX", "DEPOSIT_REACH_PX", "FIELD_MARGIN_PX", "FINE_CELLS_MAX",
           "deposit_weights", "fine_bin", "fine_cells", "fine_factor", "fine_histogram",
           "fine_reduce", "geometric_intensity", "grid_size", "jittered_axes", "ray_histogram",
           "rays_for_blur", "splat"]

#: How far a ray's deposit reaches, px: the Keys kernel is non-zero for ``|x| < 2``, so a ray
#: at ``s`` touches the pixels within 2 of it along each axis (:func:`fine_bin` keeps the rays
#: up to this far outside the field; the automatic field is narrower, :data:`FIELD_MARGIN_PX`).
DEPOSIT_REACH_PX = 2
#: The automatic field's margin beyond the outermost ray, px. It holds every tap of weight
#: ``|φ| > 1/16`` (``|φ(1.5)| = 1/16``); the taps 1.5-2 px out, all negative lobes, fall outside
#: for rays at the rim and are given away (a rim sliver's lobes). A field wide enough for them
#: (2.5 px) moves the coarse pyramid grid of a plane convolved on a coarse level by one fine
#: pixel, which alone cost the bundled card 0.7 dB with the bilinear deposit (measured:
#: 51.07 -> 50.35 dB), so the field stays as it was.
FIELD_MARGIN_PX = 1.5
#: The most negative mass one ray's deposit carries, over its weight: 9/32, for a ray midway
#: between pixels on both axes (per axis the lobes are ``−f(1 − f)/2 = −1/8`` and the main taps
#: ``9/8`` at ``f = 1/2``; the 2 D deposit is their product, negative where one factor is:
#: ``2 · 9/8 · 1/8``). A sum of rays' deposits is at most this negative over its sum.
DEPOSIT_NEGATIVE_MAX = 9.0 / 32.0
#: The most cells of the deposit's fine histogram (:func:`fine_factor`): 32 MB of float64,
#: and the filter's work stays below the bincount's over 10⁶ rays.
FINE_CELLS_MAX = 1 << 22
#: The R2 sequence's steps ``1/g, 1/g²`` (``g`` the plastic number, the real root of
#: ``g³ = g + 1``): the rows' and the columns' dither (:func:`fine_cells`).
_DITHER_STEPS = (0.7548776662466927, 0.5698402909980532)
#: Rows of the sample grid processed at once (bounds the working memory to ~100 MB).
_ROWS_PER_CHUNK = 512


def grid_size(n_samples: int) -> int:
    """Cells per side so that about ``n_samples`` cells lie inside the disk."""
    return max(8, math.ceil(math.sqrt(n_samples * 4.0 / math.pi)))


def jittered_axes(radius_mm: float, cells: int,
                  rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Sample positions ``x`` (columns) and ``y`` (rows) of the jittered ``cells × cells`` grid, mm.

    The pupil's square ``[-R, R]²`` is cut into ``cells`` columns and rows; each column (x) and
    each row (y) gets one uniform offset within its cell (the stratification of the module
    docstring). The draws are ``x`` first, then ``y``, from ``rng``.
    """
    cell = 2.0 * radius_mm / cells
    centres = -radius_mm + (np.arange(cells) + 0.5) * cell
    x = centres + rng.uniform(-0.5, 0.5, cells) * cell
    y = centres + rng.uniform(-0.5, 0.5, cells) * cell
    return x, y


def geometric_intensity(
    poly: TensorPolynomial,
    *,
    n_px: int,
    pitch_rad: float,
    n_samples: int,
    rho_per_mm2: float = 0.0,
    seed: int = 0,
) -> tuple[np.ndarray, float, int]:
    """Ray histogram (``[s_y, s_x]``, OSA axes, unnormalised), inside fraction and ray count.

    Pixel ``k`` is centred at ``s = (k - n_px // 2) * pitch``. The inside fraction is the
    apodised weight landing in the field over the total weight.
    """
    x, y = jittered_axes(poly.radius_mm, grid_size(n_samples), np.random.default_rng(seed))
    histogram, total, rays = ray_histogram(poly, x, y, n_px=n_px, pitch_rad=pitch_rad,
                                           rho_per_mm2=rho_per_mm2)
    inside_fraction = float(histogram.sum() / total) if total > 0 else 0.0
    return histogram, min(inside_fraction, 1.0), rays


def ray_histogram(
    poly: TensorPolynomial,
    x: np.ndarray,
    y: np.ndarray,
    *,
    n_px: int,
    pitch_rad: float,
    rho_per_mm2: float = 0.0,
    defocus_rate: np.ndarray | None = None,
) -> tuple[np.ndarray, float, int]:
    """The rays of the grid ``x × y`` (mm) inside the pupil, splatted onto an ``n_px²`` field.

    Each ray goes to ``s = ∇W(u)`` (plus ``k · u`` where ``defocus_rate`` gives a per-ray
    defocus slope ``k``, rad per mm, shape ``(len(y), len(x))``), weighted by the apodised
    intensity. Returns the ``[s_y, s_x]`` histogram, the total weight traced and the ray count.
    """
    radius = poly.radius_mm
    fine = fine_histogram(n_px)
    centre = n_px // 2
    total = 0.0
    rays = 0
    for start in range(0, y.size, _ROWS_PER_CHUNK):
        yc = y[start : start + _ROWS_PER_CHUNK]
        r2 = x[None, :] ** 2 + yc[:, None] ** 2
        inside = r2 <= radius * radius
        if not inside.any():
            continue
        gx, gy = poly.grid_slopes(x, yc)
        if defocus_rate is not None:
            k = defocus_rate[start : start + _ROWS_PER_CHUNK]
            gx = gx + k * x[None, :]
            gy = gy + k * yc[:, None]
        if rho_per_mm2 > 0.0:
            weight = stiles_crawford_amplitude(r2[inside], rho_per_mm2) ** 2
        else:
            weight = np.ones(int(inside.sum()))
        rays += weight.size
        total += float(weight.sum())
        fine_bin(fine, centre + gy[inside] / pitch_rad, centre + gx[inside] / pitch_rad,
                 weight, n_px)
    return fine_reduce(fine, n_px), total, rays


def rays_for_blur(max_slope_rad: float, pitch_rad: float, *, minimum: int, per_pixel: float) -> int:
    """Rays for a blur of largest slope ``max_slope_rad``: ``per_pixel`` per pixel of its disk.

    At least ``minimum``, at most :data:`vrr.pointspread.request.MAX_RAYS`.
    """
    disk_px = math.pi * (max_slope_rad / pitch_rad) ** 2
    return int(min(MAX_RAYS, max(minimum, per_pixel * disk_px)))


def deposit_weights(frac: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Keys cubic (``a = −1/2``) weights of the pixels ``k − 1, k, k + 1, k + 2`` for a ray at
    ``k + frac`` (``0 <= frac < 1``): ``φ(1 + f), φ(f), φ(1 − f), φ(2 − f)``.

    They sum to 1 and reproduce ``x`` and ``x²`` (``Σ_t w_t (t − f)^p = 0`` for ``p = 1, 2``);
    at ``frac = 0`` they are ``(0, 1, 0, 0)``.
    """
    f = frac
    g = 1.0 - f
    return -0.5 * f * g * g, 1.0 + f * f * (1.5 * f - 2.5), f * (0.5 + f * (2.0 - 1.5 * f)), \
        -0.5 * f * f * g


def fine_factor(n: int) -> int:
    """Fine cells per pixel and axis of the deposit's histogram for an ``n × n`` field (odd).

    The largest of 5, 3, 1 whose fine field, ``((n + 3) F)²`` cells, holds at most
    :data:`FINE_CELLS_MAX`: 5 up to 406 px fields, 3 up to 679 px, then 1 (a nearest-pixel
    deposit, whose added 1/12 px² is still half the bilinear one's, under a PSF that wide).
    """
    for factor in (5, 3):
        if ((n + 3) * factor) ** 2 <= FINE_CELLS_MAX:
            return factor
    return 1


def fine_histogram(n: int) -> np.ndarray:
    """An empty fine histogram for an ``n × n`` field (:func:`fine_bin`, :func:`fine_reduce`)."""
    side = (n + 3) * fine_factor(n)
    return np.zeros(side * side)


def fine_cells(position: np.ndarray, factor: int, sequence: int) -> np.ndarray:
    """Fine cell index of each ray along one axis: ``⌊position · F + u_i⌋`` for ray ``i``.

    ``u_i = frac(1/2 + i α)``, with ``α`` the R2 sequence's step for this axis (``sequence`` 0
    or 1; Roberts 2018, "The unreasonable effectiveness of quasirandom sequences"): a dither
    whose mean over ``N`` rays is ``1/2`` to ``O(log N / N)``, so a cell's index is the position
    on average, while a ray on a cell centre (an integer ``position · F``) stays on it.
    """
    u = np.modf(0.5 + _DITHER_STEPS[sequence] * np.arange(position.size, dtype=np.float64))[0]
    return np.floor(position * factor + u)


def fine_bin(fine: np.ndarray, row: np.ndarray, col: np.ndarray, weight: np.ndarray,
             n: int) -> None:
    """Add each ray's weight to its dithered fine cell of ``fine`` (:func:`fine_cells`; one
    :func:`numpy.bincount`).

    Fine cell ``i`` along an axis is centred at pixel position ``(i − 2F) / F``; cells from
    2 px before the field to 2 px past it are kept (a ray farther out deposits nothing on it).
    """
    factor = fine_factor(n)
    side = (n + 3) * factor
    r = fine_cells(row, factor, 0) + 2 * factor
    c = fine_cells(col, factor, 1) + 2 * factor
    keep = (r >= 0) & (r < side) & (c >= 0) & (c < side)
    if not keep.all():
        r, c, weight = r[keep], c[keep], weight[keep]
    fine += np.bincount(r.astype(np.int64) * side + c.astype(np.int64), weight,
                        minlength=side * side)


def _reduce_rows(fine: np.ndarray, n: int, factor: int) -> np.ndarray:
    # a fine cell ``b`` of block ``k + 2`` is a ray at pixel position ``k + b / F``: its Keys
    # taps go to pixels k - 1 .. k + 2 (deposit_weights), so pixel m gathers tap t of block
    # m + 3 - t
    blocks = fine.reshape(n + 3, factor, fine.shape[1])
    taps = np.array(deposit_weights(np.arange(factor) / factor))  # (4, F)
    gathered = np.tensordot(taps, blocks, axes=([1], [1]))  # (4, n + 3, columns)
    return sum(gathered[t, 3 - t : 3 - t + n] for t in range(4))


def fine_reduce(fine: np.ndarray, n: int) -> np.ndarray:
    """The ``n × n`` deposit of a fine histogram: the separable Keys filter at the fine cells'
    offsets, along rows then columns."""
    factor = fine_factor(n)
    side = (n + 3) * factor
    rows = _reduce_rows(fine.reshape(side, side), n, factor)
    return np.ascontiguousarray(_reduce_rows(rows.T, n, factor).T)


def splat(out: np.ndarray, row: np.ndarray, col: np.ndarray, weight: np.ndarray, n: int) -> None:
    """Deposit ``weight`` at fractional pixel positions into the flat ``n × n`` ``out``.

    Each ray goes to a cell of a field :func:`fine_factor` ``F`` times finer, rounded with a
    dither (:func:`fine_bin`), then the fine histogram is filtered onto the pixels with the
    separable Keys cubic weights :func:`deposit_weights` at the fine cells' offsets
    (:func:`fine_reduce`; why this kernel and this rounding: the module docstring, "The
    deposit"). That is the Keys deposit of each ray moved to its fine cell's centre, by less than
    ``1 / F`` px per axis and unbiased over the rays: one bincount over the rays and ``4 F`` taps
    per pixel and axis, instead of sixteen bincounts over the rays.
    Hand-written on purpose: scipy and scikit-image interpolate *from* a grid
    (``map_coordinates``), none scatters weighted samples *onto* one.

    A ray near the field's edge gives the part of its deposit that falls outside away.
    """
    fine = fine_histogram(n)
    fine_bin(fine, row, col, weight, n)
    out += fine_reduce(fine, n).ravel()
