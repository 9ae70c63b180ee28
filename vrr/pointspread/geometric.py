"""Geometric (ray) PSF kernel: the RAYS object-space PSF as a histogram of wavefront slopes.

Each pupil sample ``u`` sends its ray to the object-space angle ``s = +∇W(u)`` (OSA axes; the
sign chain is stated in :mod:`vrr.pointspread`), weighted by the apodisation's intensity
``A(u)²``. The samples are stratified: the pupil square is cut into ``G × G`` cells and each
cell gets one sample, jittered by a random offset per column (x) and per row (y). That keeps
the samples on a (jittered) tensor grid, so the slopes are two small matrix products
(:class:`vrr.pointspread.polynomial.TensorPolynomial`) rather than a per-ray Zernike sum, while the
jitter breaks the moiré a regular lattice makes against the pixel grid. Rays are splatted
bilinearly (each ray's weight shared among the four nearest pixel centres) with
:func:`numpy.bincount`. Cells whose jittered sample falls outside the pupil are dropped
(Barsky 2004, "Vision-realistic rendering", sec. 5.3, the object-space PSF).
"""

from __future__ import annotations

import math

import numpy as np

from vrr.optics.pupil import stiles_crawford_amplitude
from vrr.pointspread.polynomial import TensorPolynomial
from vrr.pointspread.request import MAX_RAYS

__all__ = ["geometric_intensity", "grid_size", "jittered_axes", "ray_histogram", "rays_for_blur",
           "splat"]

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
    histogram = np.zeros(n_px * n_px, dtype=np.float64)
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
        splat(histogram, centre + gy[inside] / pitch_rad, centre + gx[inside] / pitch_rad,
              weight, n_px)
    return histogram.reshape(n_px, n_px), total, rays


def rays_for_blur(max_slope_rad: float, pitch_rad: float, *, minimum: int, per_pixel: float) -> int:
    """Rays for a blur of largest slope ``max_slope_rad``: ``per_pixel`` per pixel of its disk.

    At least ``minimum``, at most :data:`vrr.pointspread.request.MAX_RAYS`.
    """
    disk_px = math.pi * (max_slope_rad / pitch_rad) ** 2
    return int(min(MAX_RAYS, max(minimum, per_pixel * disk_px)))


def splat(out: np.ndarray, row: np.ndarray, col: np.ndarray, weight: np.ndarray, n: int) -> None:
    """Add ``weight`` bilinearly at fractional pixel positions into the flat ``n × n`` ``out``.

    Hand-written on purpose: scipy and scikit-image interpolate *from* a grid
    (``map_coordinates``), none scatters weighted samples *onto* one bilinearly. Four
    :func:`numpy.bincount` calls on flat indices do it in about 10 ms per 10⁶ rays
    (``np.add.at`` is as fast in numpy 2, slower in numpy 1).

    Splats into a histogram padded by one pixel on each side (so the four neighbours of any ray
    in the field are valid indices without per-corner masks), then drops the padding: a ray
    within a pixel of the field's edge gives the part of its weight that falls outside away.
    """
    r0 = np.floor(row)
    c0 = np.floor(col)
    fr = row - r0
    fc = col - c0
    keep = (r0 >= -1) & (r0 < n) & (c0 >= -1) & (c0 < n)
    if not keep.all():
        r0, c0, fr, fc, weight = r0[keep], c0[keep], fr[keep], fc[keep], weight[keep]
    width = n + 2
    index = (r0.astype(np.int64) + 1) * width + (c0.astype(np.int64) + 1)
    size = width * width + width + 2
    wr1 = weight * fr
    wr0 = weight - wr1
    padded = np.bincount(index, wr0 * (1.0 - fc), minlength=size)
    padded += np.bincount(index + 1, wr0 * fc, minlength=size)
    padded += np.bincount(index + width, wr1 * (1.0 - fc), minlength=size)
    padded += np.bincount(index + width + 1, wr1 * fc, minlength=size)
    out += padded[: width * width].reshape(width, width)[1:-1, 1:-1].ravel()
