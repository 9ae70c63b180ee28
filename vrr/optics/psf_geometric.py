"""Geometric (ray) PSF kernel: the RAYS object-space PSF as a histogram of wavefront slopes.

Each pupil sample ``u`` sends its ray to the object-space angle ``s = +∇W(u)`` (OSA axes; the
sign chain is stated in :mod:`vrr.optics.psf`), weighted by the apodisation's intensity
``A(u)²``. The samples are stratified: the pupil square is cut into ``G × G`` cells and each
cell gets one sample, jittered by a random offset per column (x) and per row (y). That keeps
the samples on a (jittered) tensor grid, so the slopes are two small matrix products
(:class:`vrr.optics.psf_poly.TensorPolynomial`) rather than a per-ray Zernike sum, while the
jitter breaks the moiré a regular lattice makes against the pixel grid. Rays are splatted
bilinearly (each ray's weight shared among the four nearest pixel centres) with
:func:`numpy.bincount`. Cells whose jittered sample falls outside the pupil are dropped
(Barsky 2004, "Vision-realistic rendering", sec. 5.3, the object-space PSF).
"""

from __future__ import annotations

import math

import numpy as np

from vrr.optics.psf_poly import TensorPolynomial

__all__ = ["geometric_intensity", "grid_size"]

#: Rows of the sample grid processed at once (bounds the working memory to ~100 MB).
_ROWS_PER_CHUNK = 512


def grid_size(n_samples: int) -> int:
    """Cells per side so that about ``n_samples`` cells lie inside the disk."""
    return max(8, math.ceil(math.sqrt(n_samples * 4.0 / math.pi)))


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
    radius = poly.radius_mm
    cells = grid_size(n_samples)
    cell = 2.0 * radius / cells
    rng = np.random.default_rng(seed)
    centres = -radius + (np.arange(cells) + 0.5) * cell
    x = centres + rng.uniform(-0.5, 0.5, cells) * cell
    y = centres + rng.uniform(-0.5, 0.5, cells) * cell
    histogram = np.zeros(n_px * n_px, dtype=np.float64)
    centre = n_px // 2
    total = 0.0
    rays = 0
    for start in range(0, cells, _ROWS_PER_CHUNK):
        yc = y[start : start + _ROWS_PER_CHUNK]
        r2 = x[None, :] ** 2 + yc[:, None] ** 2
        inside = r2 <= radius * radius
        if not inside.any():
            continue
        gx, gy = poly.grid_slopes(x, yc)
        weight = 10.0 ** (-rho_per_mm2 * r2[inside]) if rho_per_mm2 > 0.0 else np.ones(
            int(inside.sum())
        )
        rays += weight.size
        total += float(weight.sum())
        col = centre + gx[inside] / pitch_rad
        row = centre + gy[inside] / pitch_rad
        _splat(histogram, row, col, weight, n_px)
    histogram = histogram.reshape(n_px, n_px)
    inside_fraction = float(histogram.sum() / total) if total > 0 else 0.0
    return histogram, min(inside_fraction, 1.0), rays


def _splat(out: np.ndarray, row: np.ndarray, col: np.ndarray, weight: np.ndarray, n: int) -> None:
    """Add ``weight`` bilinearly at fractional pixel positions into the flat ``n × n`` ``out``."""
    r0 = np.floor(row)
    c0 = np.floor(col)
    fr = row - r0
    fc = col - c0
    r0 = r0.astype(np.int64)
    c0 = c0.astype(np.int64)
    for dr, wr in ((0, 1.0 - fr), (1, fr)):
        rr = r0 + dr
        for dc, wc in ((0, 1.0 - fc), (1, fc)):
            cc = c0 + dc
            ok = (rr >= 0) & (rr < n) & (cc >= 0) & (cc < n)
            out += np.bincount(
                rr[ok] * n + cc[ok], weights=(weight * wr * wc)[ok], minlength=n * n
            )
