"""Modal least-squares fit of Zernike coefficients to Hartmann-Shack slopes.

Measurement model
-----------------
A lenslet centred at ``(x0, y0)`` (mm, OSA axes, relative to the pupil centre) measures the
wavefront slope ``(∂W/∂x, ∂W/∂y)`` in radians. Two models are offered:

* point gradient (``lenslet_pitch_mm=None``): the slope at the lenslet centre;
* lenslet average (``lenslet_pitch_mm=p``): the mean slope over the lenslet square of side
  ``p``. This is what a spot centroid measures: the centroid of the lenslet's far-field image
  is ``f`` times the aperture-averaged wavefront gradient (for uniform illumination), whatever
  the aberration inside the lenslet.

The lenslet average is computed exactly by Green's theorem,
``<∂Z/∂x> = (1/A) ∮ Z dy`` and ``<∂Z/∂y> = -(1/A) ∮ Z dx``: over an axis-aligned square the
boundary integral reduces to ``(1/A) ∫ [Z(x0 + h, y) - Z(x0 - h, y)] dy`` (and the same in y)
along the two opposite edges, each integrated with Gauss-Legendre of ``n // 2 + 1`` points,
exact for the degree-``n`` polynomial that ``Z_n^m`` is along an edge.

Lenslets at the pupil edge
--------------------------
The model is the mean gradient of the Zernike polynomial over the *whole* lenslet square, so
it is exact for lenslets lying fully inside the pupil. A lenslet whose square crosses the
pupil edge (its centre still inside) is modelled the same way, i.e. with the polynomial
continued beyond the pupil; a real sensor's spot there only sees the part inside, so such
lenslets are counted in :attr:`FitReport.n_partial` for the user to judge. A lenslet whose
centre lies outside the pupil is refused: it does not measure the wavefront over the pupil.
:func:`vrr.shack_hartmann.fit_images` and :func:`vrr.shack_hartmann.synthesize_spots` use only
lenslets fully inside the pupil.

Conditioning
------------
Piston has no slope and is set to 0; modes ``j = 1 .. J-1`` are fitted. The condition number
reported is that of the weighted design matrix after scaling each column to unit norm (so it
measures how well the lenslet geometry separates the modes, not how steep high orders are).
A fit is refused when there are fewer slope equations than modes, when the matrix is
numerically rank-deficient, or when the condition number exceeds :data:`MAX_CONDITION`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, overload

import numpy as np
import numpy.typing as npt

from vrr.checks import integer, positive
from vrr.optics import zernike as zk
from vrr.optics.wavefront import MAX_ORDER, Wavefront

__all__ = ["FitReport", "fit_slopes", "slope_matrix", "median_spacing", "MAX_CONDITION"]

#: Largest accepted condition number of the column-normalised design matrix. The relative
#: error of the coefficients can be up to this factor times the relative slope noise; a
#: 6 mm pupil sampled by the 145 whole 0.4 mm lenslets gives 1.6 at order 6, 4 at order 8,
#: 19 at order 10 and 185 at order 12, and is singular at order 14 (aliasing: too few
#: lenslets across the pupil). 1000 leaves room for sparse but sound grids and refuses fits
#: whose noise amplification (1000 x the relative slope noise) makes coefficients meaningless.
MAX_CONDITION = 1000.0


@dataclass(frozen=True)
class FitReport:
    """Quality figures of a Zernike fit to Hartmann-Shack slopes.

    Attributes
    ----------
    n_lenslets : int
        Lenslets used in the fit (two slope equations each).
    n_missing : int
        Lenslets expected inside the pupil whose spot was not found (0 for slope input).
    n_partial : int
        Lenslets used whose square crosses the pupil edge (see the module notes).
    max_order : int
        Highest radial order fitted.
    n_modes : int
        Modes fitted (all ANSI ``j`` from 1 to the last of ``max_order``; piston is 0).
    condition_number : float
        Condition number of the column-normalised, weighted design matrix.
    residual_rms_rad : float
        RMS of the slope residuals (measured - fitted), radians, over all slope components.
    residual_rms_um : float
        The same expressed as wavefront: ``residual_rms_rad * spacing_mm * 1000``, the path
        difference a slope error of that size builds up across one lenslet, µm.
    spacing_mm : float
        Lenslet pitch used for ``residual_rms_um`` (given, or the median nearest-neighbour
        distance of the lenslet centres).
    """

    n_lenslets: int
    n_missing: int
    n_partial: int
    max_order: int
    n_modes: int
    condition_number: float
    residual_rms_rad: float
    residual_rms_um: float
    spacing_mm: float

    def __str__(self) -> str:
        return "\n".join(
            [
                f"lenslets used      {self.n_lenslets}"
                + (f" ({self.n_partial} crossing the pupil edge)" if self.n_partial else ""),
                f"spots missing      {self.n_missing}",
                f"modes fitted       {self.n_modes} "
                f"(j = 1..{self.n_modes}, order <= {self.max_order})",
                f"condition number   {self.condition_number:.3g} (limit {MAX_CONDITION:g})",
                f"residual RMS       {self.residual_rms_rad:.3g} rad"
                f" = {self.residual_rms_um:.3g} µm across a {self.spacing_mm:g} mm lenslet",
            ]
        )


def _check_order(max_order: object) -> int:
    return integer(max_order, "max_order", minimum=1, maximum=MAX_ORDER)


def _vector(value: npt.ArrayLike, name: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers") from None
    if array.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {array.shape}")
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise ValueError(f"{name}[{bad[0]}] must be finite, got {array[bad[0]]!r}")
    return array


def slope_matrix(
    x_mm: npt.ArrayLike,
    y_mm: npt.ArrayLike,
    *,
    pupil_diameter_mm: float,
    max_order: int,
    lenslet_pitch_mm: float | None = None,
) -> npt.NDArray[np.float64]:
    """Slopes (rad) that 1 µm of each Zernike mode produces at each lenslet.

    Parameters
    ----------
    x_mm, y_mm : array_like, shape (N,)
        Lenslet centres relative to the pupil centre, mm (OSA axes).
    pupil_diameter_mm : float
        Pupil the Zernike modes are normalised over, mm.
    max_order : int
        Highest radial order; columns are ANSI ``j = 0 .. num_terms(max_order) - 1``.
    lenslet_pitch_mm : float, optional
        Side of the square lenslet, mm: average the gradient over it. ``None``: point gradient.

    Returns
    -------
    ndarray of float64, shape (2N, J)
        Rows ``0..N-1`` are ``∂W/∂x`` of each lenslet, rows ``N..2N-1`` are ``∂W/∂y``.
    """
    radius = 0.5 * positive(pupil_diameter_mm, "pupil_diameter_mm")
    max_order = _check_order(max_order)
    x = np.asarray(x_mm, dtype=np.float64).reshape(-1) / radius
    y = np.asarray(y_mm, dtype=np.float64).reshape(-1) / radius
    n_modes = zk.num_terms(max_order)
    matrix = np.zeros((2 * x.size, n_modes), dtype=np.float64)
    # µm per unit-disk coordinate -> µm/mm = 1e-3 rad
    scale = 1e-3 / radius
    if lenslet_pitch_mm is None:
        for j in range(n_modes):
            gx, gy = zk.gradient(*zk.ansi_to_nm(j), x, y)
            matrix[: x.size, j] = gx * scale
            matrix[x.size :, j] = gy * scale
        return matrix
    half = 0.5 * positive(lenslet_pitch_mm, "lenslet_pitch_mm") / radius
    # Gauss-Legendre with k points is exact to degree 2k - 1 >= max_order
    nodes, weights = np.polynomial.legendre.leggauss(max_order // 2 + 1)
    # ∫_{-h}^{h} f(t) dt ≈ h Σ w f(h u); divided by the area (2h)^2 gives the mean
    t = half * nodes[None, :]
    w = weights[None, :] * half / (2.0 * half) ** 2
    xs, ys = x[:, None], y[:, None]
    for j in range(n_modes):
        n, m = zk.ansi_to_nm(j)
        right = zk.zernike_xy(n, m, xs + half, ys + t)
        left = zk.zernike_xy(n, m, xs - half, ys + t)
        top = zk.zernike_xy(n, m, xs + t, ys + half)
        bottom = zk.zernike_xy(n, m, xs + t, ys - half)
        matrix[: x.size, j] = np.sum(w * (right - left), axis=1) * scale
        matrix[x.size :, j] = np.sum(w * (top - bottom), axis=1) * scale
    return matrix


def median_spacing(x: np.ndarray, y: np.ndarray) -> float:
    """Median distance from each lenslet centre to its nearest neighbour (NaN for one)."""
    if x.size < 2:
        return float("nan")
    d2 = (x[:, None] - x[None, :]) ** 2 + (y[:, None] - y[None, :]) ** 2
    np.fill_diagonal(d2, np.inf)
    return float(np.median(np.sqrt(d2.min(axis=1))))


@overload
def fit_slopes(
    x_mm: npt.ArrayLike, y_mm: npt.ArrayLike, slope_x: npt.ArrayLike, slope_y: npt.ArrayLike, *,
    pupil_diameter_mm: float, max_order: int = ..., lenslet_pitch_mm: float | None = ...,
    weights: npt.ArrayLike | None = ..., wavelength_nm: float = ..., n_missing: int = ...,
    return_report: Literal[False] = ...,
) -> Wavefront: ...


@overload
def fit_slopes(
    x_mm: npt.ArrayLike, y_mm: npt.ArrayLike, slope_x: npt.ArrayLike, slope_y: npt.ArrayLike, *,
    pupil_diameter_mm: float, max_order: int = ..., lenslet_pitch_mm: float | None = ...,
    weights: npt.ArrayLike | None = ..., wavelength_nm: float = ..., n_missing: int = ...,
    return_report: Literal[True],
) -> tuple[Wavefront, FitReport]: ...


def fit_slopes(
    x_mm: npt.ArrayLike,
    y_mm: npt.ArrayLike,
    slope_x: npt.ArrayLike,
    slope_y: npt.ArrayLike,
    *,
    pupil_diameter_mm: float,
    max_order: int = 6,
    lenslet_pitch_mm: float | None = None,
    weights: npt.ArrayLike | None = None,
    wavelength_nm: float = 555.0,
    n_missing: int = 0,
    return_report: bool = False,
) -> Wavefront | tuple[Wavefront, FitReport]:
    """Fit OSA/ANSI Zernike coefficients (µm) to wavefront slopes measured at lenslets.

    Parameters
    ----------
    x_mm, y_mm : array_like, shape (N,)
        Lenslet centres relative to the pupil centre, mm, OSA axes (x to the examiner's right,
        y up). Every centre must lie inside the pupil.
    slope_x, slope_y : array_like, shape (N,)
        Measured ``∂W/∂x`` and ``∂W/∂y``, radians (µm of wavefront per mm, times 1e-3).
    pupil_diameter_mm : float
        Pupil the fitted coefficients are defined over, mm.
    max_order : int, default 6
        Highest radial order fitted (1 to 60).
    lenslet_pitch_mm : float, optional
        Square lenslet side, mm: model each slope as the gradient averaged over the lenslet
        (exact, Green's theorem). ``None``: the point gradient at the centre.
    weights : array_like, shape (N,), optional
        Non-negative weight per lenslet (e.g. inverse centroid variance), applied to both of
        its slope equations. Lenslets of weight 0 are left out.
    wavelength_nm : float, default 555
        Wavelength label of the returned :class:`~vrr.optics.Wavefront` (slopes are
        geometric and do not depend on it).
    n_missing : int, default 0
        Number of expected lenslets without a measurement, copied into the report.
    return_report : bool, default False
        Also return the :class:`FitReport`.

    Returns
    -------
    Wavefront or (Wavefront, FitReport)
        Coefficients for ANSI ``j = 0 .. num_terms(max_order) - 1`` (piston 0).

    Raises
    ------
    ValueError
        For mismatched or non-finite inputs, a lenslet centre outside the pupil, fewer slope
        equations than modes, a rank-deficient design, or a condition number above
        :data:`MAX_CONDITION`.

    Notes
    -----
    Weighted linear least squares (Cubalchini 1979; Southwell 1980 for the modal approach),
    solved by SVD of the column-normalised design matrix ``A``: ``c = argmin ||√w (A c - s)||``.
    """
    diameter = positive(pupil_diameter_mm, "pupil_diameter_mm")
    max_order = _check_order(max_order)
    if lenslet_pitch_mm is not None:
        lenslet_pitch_mm = positive(lenslet_pitch_mm, "lenslet_pitch_mm")
    n_missing = integer(n_missing, "n_missing", minimum=0)
    x, y, sx, sy, w = _lenslet_data(x_mm, y_mm, slope_x, slope_y, weights, diameter)
    radius = 0.5 * diameter
    n_modes = zk.num_terms(max_order) - 1
    if 2 * x.size < n_modes:
        raise ValueError(
            f"max_order {max_order} needs {n_modes} modes but {x.size} lenslets give only "
            f"{2 * x.size} slope equations; lower max_order ({2 * x.size} equations can "
            f"determine at most order {_largest_order(2 * x.size)}) or use more lenslets"
        )
    design = slope_matrix(
        x, y, pupil_diameter_mm=diameter, max_order=max_order, lenslet_pitch_mm=lenslet_pitch_mm
    )[:, 1:]
    solution, condition = _solve(design, np.concatenate([sx, sy]), np.concatenate([w, w]),
                                 max_order=max_order, n_lenslets=x.size)
    coefficients = np.concatenate([[0.0], solution])
    residual = np.concatenate([sx, sy]) - design @ solution
    residual_rad = float(np.sqrt(np.mean(residual**2)))
    spacing = lenslet_pitch_mm if lenslet_pitch_mm is not None else median_spacing(x, y)
    n_partial = 0
    if lenslet_pitch_mm is not None:
        h = 0.5 * lenslet_pitch_mm
        corner = np.hypot(np.abs(x) + h, np.abs(y) + h)
        n_partial = int(np.count_nonzero(corner > radius * (1.0 + 1e-9)))
    report = FitReport(
        n_lenslets=int(x.size),
        n_missing=int(n_missing),
        n_partial=n_partial,
        max_order=max_order,
        n_modes=n_modes,
        condition_number=condition,
        residual_rms_rad=residual_rad,
        residual_rms_um=residual_rad * spacing * 1e3 if math.isfinite(spacing) else 0.0,
        spacing_mm=spacing if math.isfinite(spacing) else 0.0,
    )
    wavefront = Wavefront(coefficients, diameter, wavelength_nm)
    return (wavefront, report) if return_report else wavefront


def _largest_order(n_equations: int) -> int:
    order = 0
    while zk.num_terms(order + 1) - 1 <= n_equations:
        order += 1
    return order


def _lenslet_data(
    x_mm: npt.ArrayLike, y_mm: npt.ArrayLike, slope_x: npt.ArrayLike, slope_y: npt.ArrayLike,
    weights: npt.ArrayLike | None, diameter: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Validated lenslet arrays with the zero-weight lenslets left out."""
    names = ("x_mm", "y_mm", "slope_x", "slope_y")
    arrays = [_vector(a, name)
              for a, name in zip((x_mm, y_mm, slope_x, slope_y), names, strict=True)]
    sizes = {a.size for a in arrays}
    if len(sizes) != 1:
        shapes = ", ".join(f"{name} {a.size}" for name, a in zip(names, arrays, strict=True))
        raise ValueError(f"x_mm, y_mm, slope_x and slope_y must have the same length, got {shapes}")
    x, y, sx, sy = arrays
    if weights is None:
        w = np.ones(x.size)
    else:
        w = _vector(weights, "weights")
        if w.size != x.size:
            raise ValueError(f"weights must have one value per lenslet ({x.size}), got {w.size}")
        if np.any(w < 0.0):
            raise ValueError(f"weights must be >= 0, got {w[w < 0.0][0]!r}")
    radius = 0.5 * diameter
    r = np.hypot(x, y)
    outside = np.flatnonzero(r > radius * (1.0 + 1e-9))
    if outside.size:
        i = outside[0]
        raise ValueError(
            f"{outside.size} lenslet centre(s) lie outside the {diameter:g} mm pupil, e.g. "
            f"#{i} at ({x[i]:g}, {y[i]:g}) mm (r = {r[i]:.4g} mm); give centres relative to the "
            "pupil centre and drop lenslets outside it"
        )
    keep = w > 0.0
    x, y, sx, sy, w = x[keep], y[keep], sx[keep], sy[keep], w[keep]
    return x, y, sx, sy, w


def _solve(design: np.ndarray, rhs: np.ndarray, weights: np.ndarray, *, max_order: int,
           n_lenslets: int) -> tuple[np.ndarray, float]:
    """Weighted least squares by SVD of the column-normalised design; refuse bad conditioning."""
    n_modes = design.shape[1]
    root_w = np.sqrt(weights)
    weighted = design * root_w[:, None]
    norms = np.linalg.norm(weighted, axis=0)
    if np.any(norms == 0.0):
        j = int(np.flatnonzero(norms == 0.0)[0]) + 1
        raise ValueError(f"mode j = {j} has no slope at any lenslet given; lower max_order")
    u, sv, vt = np.linalg.svd(weighted / norms, full_matrices=False)
    condition = float(sv[0] / sv[-1]) if sv[-1] > 0.0 else math.inf
    if sv[-1] <= sv[0] * np.finfo(np.float64).eps * max(weighted.shape):
        raise ValueError(
            f"max_order {max_order}: the {n_lenslets} lenslets cannot separate the {n_modes} "
            "modes (rank-deficient design); lower max_order or use more lenslets"
        )
    if condition > MAX_CONDITION:
        raise ValueError(
            f"max_order {max_order}: the fit is ill-conditioned for these {n_lenslets} lenslets "
            f"(condition number {condition:.3g} > {MAX_CONDITION:g}); lower max_order"
        )
    solution = (vt.T @ ((u.T @ (rhs * root_w)) / sv)) / norms
    return solution, condition
