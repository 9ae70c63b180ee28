"""The pupil: Stiles-Crawford apodisation and quadrature over the disk (each written once).

Stiles-Crawford effect
----------------------
The retina accepts light arriving through pupil radius ``r`` (mm) with relative efficiency
``η(r) = 10^(-ρ r²)`` (intensity; ``ρ`` in mm⁻², about 0.05 in a typical eye, 0 turns it off;
Stiles & Crawford 1933, in the form of Applegate & Lakshminarayanan 1993). The pupil's
amplitude transmission is its square root, :func:`stiles_crawford_amplitude`; the wave PSF uses
the amplitude, the ray histogram and the Strehl ratio its square, the ray-traced eye samples
the pupil with density ``η`` (:func:`stiles_crawford_radius2`).

Quadrature
----------
:func:`disk_rule` integrates over the unit disk by Gauss-Legendre in ``s = ρ²`` (the disk's area
element is ``ds dθ / 2``) times a uniform azimuthal rule; :func:`disk_quadrature` picks the node
counts that make it exact for polynomials of degree ``2 · order`` (products of two Zernike
polynomials of that order).

Sampled rim
-----------
:func:`disk_cell_coverage` gives, for each square cell of a pupil grid, the exact fraction of its
area inside the pupil (the circle-rectangle intersection in closed form), so a sampled pupil
has the disk's exact area and centroid and is the disk convolved with one cell, sampled: the
wave PSF divides that cell's transform back out (:mod:`vrr.pointspread.wave`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "stiles_crawford_amplitude",
    "stiles_crawford_radius2",
    "disk_rule",
    "disk_quadrature",
    "disk_cell_coverage_rim",
    "disk_cell_coverage",
]


def stiles_crawford_amplitude(
    r2_mm2: npt.ArrayLike, rho_per_mm2: float
) -> npt.NDArray[np.float64]:
    """Pupil amplitude ``sqrt(10^(-ρ r²))`` at squared radius ``r2_mm2`` (mm²).

    Examples
    --------
    2 mm from the centre with ρ = 0.05 the retina takes ``10^(-0.2)`` of the light:

    >>> round(float(stiles_crawford_amplitude(4.0, 0.05)) ** 2, 6)
    0.630957
    """
    return 10.0 ** (-0.5 * rho_per_mm2 * np.asarray(r2_mm2, dtype=np.float64))


def stiles_crawford_radius2(
    u: Any, rho_per_mm2: float, radius_mm: float, *, log: Callable[[Any], Any] = np.log
) -> Any:
    """Map uniform ``u`` in [0, 1) to squared pupil radius ``s`` (mm²) with density ``η``.

    The density of ``s = r²`` is proportional to ``10^(-ρ s)`` on ``[0, R²]`` (uniform on the
    disk area for ``ρ = 0``), so ``s = -ln(1 - u (1 - e^{-a R²})) / a``, ``a = ρ ln 10``. Only
    ``*``, ``-`` and ``log`` touch ``u``, so any array type works: the ray-traced eye passes
    Dr.Jit arrays and ``log=drjit.log``.
    """
    r2 = radius_mm * radius_mm
    if rho_per_mm2 <= 0.0:
        return u * r2
    a = rho_per_mm2 * math.log(10.0)
    span = -math.expm1(-a * r2)  # 1 - e^{-a R^2}, accurate for small a R^2
    return log(1.0 - u * span) * (-1.0 / a)


def disk_rule(n_radial: int, n_angular: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points ``(x, y)`` on the unit disk and weights summing to 1 (an average over the disk).

    Gauss-Legendre with ``n_radial`` nodes in ``s = ρ²`` times ``n_angular`` uniform azimuths:
    exact for polynomials of degree ``2 n_radial - 1`` in ``s`` and ``n_angular - 1`` in ``θ``.
    """
    nodes, weights = np.polynomial.legendre.leggauss(n_radial)
    s = 0.5 * (nodes + 1.0)
    w_s = 0.5 * weights
    theta = (np.arange(n_angular) + 0.5) * (2.0 * np.pi / n_angular)
    rho = np.sqrt(s)[:, None]
    xs = (rho * np.cos(theta)[None, :]).ravel()
    ys = (rho * np.sin(theta)[None, :]).ravel()
    ws = np.repeat(w_s / n_angular, n_angular)
    return xs, ys, ws


def disk_quadrature(order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`disk_rule` exact for polynomials of degree ``2 * order`` on the unit disk."""
    return disk_rule(order + 2, 2 * order + 2)


def _quadrant_area(
    x0: np.ndarray, x1: np.ndarray, y0: np.ndarray, y1: np.ndarray, radius: float
) -> np.ndarray:
    """Area of ``[x0, x1] × [y0, y1]`` inside the disk of ``radius`` (all bounds >= 0)."""
    r2 = radius * radius

    def primitive(x: np.ndarray) -> np.ndarray:  # ∫ sqrt(R² - x²) dx
        x = np.minimum(x, radius)
        return 0.5 * (x * np.sqrt(np.maximum(r2 - x * x, 0.0)) + r2 * np.arcsin(x / radius))

    xa = np.sqrt(np.maximum(r2 - y1 * y1, 0.0))  # the rim leaves the top edge here
    xb = np.sqrt(np.maximum(r2 - y0 * y0, 0.0))  # ... and the bottom edge here
    full = np.maximum(np.minimum(x1, xa) - x0, 0.0) * (y1 - y0)
    lo = np.maximum(x0, xa)
    hi = np.maximum(np.minimum(x1, xb), lo)
    arc = primitive(hi) - primitive(lo) - y0 * (hi - lo)
    return full + arc


def _halves(lo: np.ndarray, hi: np.ndarray) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """``[lo, hi]`` as its non-negative part and its mirrored negative part (either may be
    empty)."""
    return (
        (np.maximum(lo, 0.0), np.maximum(hi, 0.0)),
        (np.maximum(-hi, 0.0), np.maximum(-lo, 0.0)),
    )


def disk_cell_coverage(
    x_mm: npt.ArrayLike, y_mm: npt.ArrayLike, radius_mm: float
) -> npt.NDArray[np.float64]:
    """Fraction of each grid cell inside the disk ``x² + y² <= R²``, exactly; shape ``[iy, ix]``.

    The cells are centred on the tensor grid of the equally spaced 1-D coordinates ``x_mm`` and
    ``y_mm`` (mm, same step). Cells wholly inside are 1, wholly outside 0; cells the rim
    crosses get the circle-rectangle intersection area in closed form.

    Examples
    --------
    The coverage sums to the disk's area in cells:

    >>> u = (np.arange(41) - 20) * 0.1
    >>> round(float(disk_cell_coverage(u, u, 1.5).sum()) * 0.01 / (np.pi * 1.5**2), 12)
    1.0
    """
    return disk_cell_coverage_rim(x_mm, y_mm, radius_mm)[0]


def disk_cell_coverage_rim(
    x_mm: npt.ArrayLike, y_mm: npt.ArrayLike, radius_mm: float
) -> tuple[npt.NDArray[np.float64], tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]]:
    """:func:`disk_cell_coverage` and the indices ``(iy, ix)`` of the cells the rim crosses
    (coverage strictly between 0 and 1, in row-major order), found without a second pass over
    the grid."""
    x = np.asarray(x_mm, dtype=np.float64)
    y = np.asarray(y_mm, dtype=np.float64)
    step = float(x[1] - x[0]) if x.size > 1 else 2.0 * radius_mm
    # squared radii: the same cells as comparing r with R ± half the diagonal, without hypot
    r2 = x[None, :] ** 2 + y[:, None] ** 2
    half_diagonal = step / math.sqrt(2.0)
    inner = radius_mm - half_diagonal
    inner2 = inner * inner if inner > 0.0 else -1.0
    coverage = (r2 <= inner2).astype(np.float64)
    rim = np.nonzero((r2 > inner2) & (r2 < (radius_mm + half_diagonal) ** 2))
    if rim[0].size:
        xc, yc = x[rim[1]], y[rim[0]]
        area = np.zeros(xc.shape)
        for xs in _halves(xc - 0.5 * step, xc + 0.5 * step):
            for ys in _halves(yc - 0.5 * step, yc + 0.5 * step):
                area += _quadrant_area(xs[0], xs[1], ys[0], ys[1], radius_mm)
        partial = np.clip(area / (step * step), 0.0, 1.0)
        coverage[rim] = partial
        crossed = (partial > 0.0) & (partial < 1.0)
        rim = (rim[0][crossed], rim[1][crossed])
    return coverage, rim
