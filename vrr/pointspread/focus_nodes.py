"""Spectral nodes that follow the PSF: denser where a wavelength comes into focus.

A polychromatic PSF is ``∫ w(λ) PSF_λ dλ`` for a spectral weight ``w`` (the photopic ``V(λ)``
of the luminance mode, a clipped sRGB colour-matching function of the retinal mode). Through
the chromatic eye each wavelength has its own defocus ``Δ(λ) = Δ + ΔRx(λ)``
(:mod:`vrr.optics.chromatic`), in waves ``ω(λ) = Δ R² / (2 λ)`` (the peak of ``W₂₀``: ``Δ`` in D,
``R`` in mm, ``λ`` in µm).

The rule
--------
The range is cut into cells; each cell's node is the centroid of ``w`` over it and its weight
is ``w`` integrated over it. That is exact for PSFs linear in ``λ`` across a cell, so its error
per cell is ``~ w ‖∂²PSF/∂λ²‖₁ h³ / 24`` for a cell of width ``h``. The cells are equal steps of
``S(λ) = ∫ d dλ`` with the density

    d(λ) = ( ŵ ρ² )^{1/3} + F |ω′| exp(−(ω / ω₁)²),
    ρ²(λ) = A ω′² / sqrt(ω² + ω₀²) + B / λ²,

``ŵ = w / ∫ w`` (the first term is the spacing that minimises the total error, as ``h ∝
(w ρ²)^{-1/3}``). ``ρ²`` models ``‖∂²PSF/∂λ²‖₁`` per nm², fitted to the second differences of
1-nm PSF libraries (clear chromatic eye, 3 and 7 mm, 0-3 D, ``vrr bench psf_colour``'s cases):
the defocus rings move through a pixel once per wave or so, so the PSF's curvature in ``λ``
goes as ``ω′²`` over the blur's size in waves (``1 / |ω|``, not ``1 / ω²``: a ring pattern, not
only a blur that grows), with a floor ``B / λ²`` from the diffraction scale ``λ / D``. The
second term keeps cells narrow in ``ω`` where a wavelength is in focus, whatever its weight:
a small weight in focus (the blue end at +2 D, the red channel's blue lobe) still makes the
tallest peak of the sum, and the cells there must resolve the on-axis ``sinc²(ω)``.

The weight's lobes (where it is positive; the clipped red channel has one near 380-460 nm) are
integrated apart, each with its share of the nodes, so no node falls where ``w`` is zero. Cell
edges sit on :data:`GRID_NM`, and the weights and centroids are the exact integrals of the
piecewise-linear weight there: the weights sum to the weight's integral over 380-780 nm.

The node count follows the error (:func:`node_count`): it falls as ``S³ / n²`` and the measured
counts that reach L1 4e-3 and the peak within 2 % of the 5-nm sums fit ``n ≈ 2 S + 1.75 R``.
Beyond 3 D (:data:`FULL_COUNT_DPT`, outside the calibrated range) :func:`eye_nodes` lets the
count fall as ``1/|Δ|``, as the rule before issue 21 did beyond 1.25 D: a simulation has many
far planes, each with a large field.

Before issue 21 the luminance mode used 9 nodes of equal ``V(λ)`` weight from 496 nm: at +1 D
the wavelength in focus (~436 nm) had none, and the peak was 31-55 % too low.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from vrr.checks import integer, positive
from vrr.optics.chromatic import chromatic_difference_dpt
from vrr.optics.eye import Eye
from vrr.pointspread import spectral

__all__ = ["focus_nodes", "channel_nodes", "eye_nodes", "focus_cells", "focus_density",
           "node_count", "GRID_NM", "FOCUS_WAVES"]

#: Wavelength grid of the node placement (nm): 380-780 nm every 0.5 nm.
GRID_NM = np.linspace(380.0, 780.0, 801)
GRID_NM.flags.writeable = False
#: ``ω₀``: within this many waves of focus the PSF's curvature in ``λ`` stops growing. Fitted
#: with :data:`RING_CURVATURE` to the second differences of 1-nm PSF libraries (0.8 needed 2-6
#: fewer nodes at 7 mm, 1 D than 1.6 for the same L1, and as many elsewhere).
FOCUS_WAVES = 0.8
#: ``A``: ``‖∂²PSF/∂λ²‖₁ ≈ A ω′² / |ω|`` away from focus (measured 6-9 at 7 mm, 0 D).
RING_CURVATURE = 8.0
#: ``B`` (nm²): the curvature floor ``B / λ²`` of the diffraction scale (measured ~150 in the
#: red at 3 mm, where the defocus hardly changes).
SCALE_CURVATURE = 150.0
#: ``F``: cells per wave of ``ω`` near focus, per unit of ``S`` (0.3 held the peak within 2 % at
#: 7 mm, 0.5-1 D from 22 nodes; without it the peak swung ±40 % with the node count).
FOCUS_CELLS_PER_WAVE = 0.3
#: ``ω₁``: the half-width of that band around focus, waves (the on-axis ``sinc²(ω)`` has its
#: first zero at 1 wave).
FOCUS_BAND_WAVES = 1.5
#: Node count ``ceil(COUNT_PER_SPREAD · S + COUNT_PER_MM · R)`` (see :func:`node_count`).
COUNT_PER_SPREAD = 2.0
COUNT_PER_MM = 1.75
#: Most nodes :func:`node_count` gives.
MAX_NODES = 64
#: :func:`eye_nodes`' full count up to this defocus (D; issue 21's range, where the count is
#: calibrated); beyond, it falls as ``1/|Δ|`` to keep a simulation's many far planes cheap.
#: Measured at 6 D against the 5-nm sum: 5 nodes 0.0083 (3 mm), 7 nodes 0.0077 (7 mm); the
#: full count (9, 14) 0.0044 and 0.0027; the count before issue 21 (3) 0.020 and 0.027.
FULL_COUNT_DPT = 3.0
#: Fewest nodes beyond :data:`FULL_COUNT_DPT`.
MIN_NODES = 3


def _waves(defocus_dpt: np.ndarray, pupil_radius_mm: float) -> np.ndarray:
    """``ω(λ)`` on :data:`GRID_NM`, waves."""
    return defocus_dpt * pupil_radius_mm**2 / (2.0 * GRID_NM * 1e-3)


def focus_density(
    weight: npt.ArrayLike, defocus_dpt: npt.ArrayLike, pupil_radius_mm: float
) -> npt.NDArray[np.float64]:
    """The node density ``d(λ)`` of the module notes on :data:`GRID_NM`, per nm.

    Parameters are as :func:`focus_nodes`. 0 where ``weight`` is 0.
    """
    w, d = _checked(weight, defocus_dpt)
    radius = positive(pupil_radius_mm, "pupil_radius_mm")
    waves = _waves(d, radius)
    slope = np.gradient(waves, GRID_NM)
    curvature = (RING_CURVATURE * slope**2 / np.hypot(waves, FOCUS_WAVES)
                 + SCALE_CURVATURE / GRID_NM**2)
    share = w / _integral(w)
    focus = FOCUS_CELLS_PER_WAVE * np.abs(slope) * np.exp(-((waves / FOCUS_BAND_WAVES) ** 2))
    return np.where(w > 0.0, np.cbrt(share * curvature) + focus, 0.0)


def node_count(
    weight: npt.ArrayLike, defocus_dpt: npt.ArrayLike, pupil_radius_mm: float
) -> int:
    """Nodes for :func:`focus_nodes` to reach the 5-nm sum within L1 5e-3 and 3 % in the peak.

    ``ceil(2 S + 1.75 R)`` (``S = ∫ d dλ``, ``R`` in mm), at most :data:`MAX_NODES`: the counts
    measured to reach L1 4e-3 and the peak within 2 % on the clear chromatic eye (3 and 7 mm,
    0-3 D, ``V(λ)``) lie on or below it (10-12 at 3 mm, 14-26 at 7 mm).
    """
    spread = _integral(focus_density(weight, defocus_dpt, pupil_radius_mm))
    n = math.ceil(COUNT_PER_SPREAD * spread + COUNT_PER_MM * float(pupil_radius_mm) - 1e-9)
    return min(MAX_NODES, max(1, n))


def focus_cells(
    weight: npt.ArrayLike, defocus_dpt: npt.ArrayLike, pupil_radius_mm: float, n: int
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """The cells of :func:`focus_nodes`: their centroids (nm), integrated weights and edges.

    Returns
    -------
    centroids : (m,) ndarray
        Each cell's centroid of ``weight``, nm, ascending (``m <= n``: a lobe of the weight
        narrower than its share of cells gets fewer).
    masses : (m,) ndarray
        ``∫ weight dλ`` over each cell (the piecewise-linear weight on :data:`GRID_NM`, exact);
        they sum to the weight's integral over 380-780 nm.
    edges : (m, 2) ndarray
        Each cell's ends, nm (on :data:`GRID_NM`).
    """
    w, _ = _checked(weight, defocus_dpt)
    n = integer(n, "n", minimum=1)
    density = focus_density(weight, defocus_dpt, pupil_radius_mm)
    m0, m1 = _moments(w)
    lobes = _lobes(w)
    spreads = np.array([_integral(density[a : b + 1], GRID_NM[a : b + 1]) for a, b in lobes])
    cells: list[tuple[int, int]] = []
    for (a, b), count in zip(lobes, _shares(spreads, n), strict=True):
        steps = 0.5 * (density[a + 1 : b + 1] + density[a:b]) * np.diff(GRID_NM[a : b + 1])
        spread = np.concatenate([[0.0], np.cumsum(steps)])
        steps = np.interp(np.linspace(0.0, spread[-1], count + 1), spread, np.arange(a, b + 1))
        edges = np.unique(np.concatenate([[a], np.round(steps[1:-1]).astype(int), [b]]))
        cells += list(zip(edges[:-1], edges[1:], strict=True))
    lo, hi = np.array(cells).T
    masses = m0[hi] - m0[lo]
    centroids = (m1[hi] - m1[lo]) / masses
    return centroids, masses, np.stack([GRID_NM[lo], GRID_NM[hi]], axis=1)


def focus_nodes(
    weight: npt.ArrayLike, defocus_dpt: npt.ArrayLike, pupil_radius_mm: float,
    n: int | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Wavelengths (nm, ascending) and weights (sum 1) for ``∫ weight(λ) PSF_λ dλ``.

    Parameters
    ----------
    weight : (801,) array_like
        The spectral weight on :data:`GRID_NM` (e.g. ``V(λ)``), >= 0.
    defocus_dpt : (801,) array_like
        Each wavelength's total defocus ``Δ + ΔRx(λ)``, D, on :data:`GRID_NM`.
    pupil_radius_mm : float
        Pupil radius, mm.
    n : int, optional
        Number of cells (default :func:`node_count`); a lobe of the weight narrower than its
        share may take fewer, so up to ``n`` nodes come back.

    Examples
    --------
    >>> from vrr.optics.chromatic import chromatic_difference_dpt
    >>> v = np.exp(-0.5 * ((GRID_NM - 560.0) / 45.0) ** 2)
    >>> lam, w = focus_nodes(v, 1.0 + chromatic_difference_dpt(GRID_NM, 555.0), 1.5, 9)
    >>> bool(np.all(np.diff(lam) > 0)), round(float(w.sum()), 12), bool(lam[0] < 440)
    (True, 1.0, True)
    """
    if n is None:
        n = node_count(weight, defocus_dpt, pupil_radius_mm)
    centroids, masses, _ = focus_cells(weight, defocus_dpt, pupil_radius_mm, n)
    return centroids, masses / masses.sum()


def channel_nodes(
    weights: npt.ArrayLike, defocus_dpt: npt.ArrayLike, pupil_radius_mm: float, *,
    scale: float = 1.0, count: int | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Wavelengths (nm) and weights (each row sums to 1), shape ``(c, n)``, for ``c`` channels.

    Each channel (a row of ``weights``, shape ``(c, 801)`` on :data:`GRID_NM`) gets its own
    :func:`focus_nodes`; all take the same count (so the set is one rectangular array):
    ``count`` if given, else ``ceil(scale · max node_count)`` (``scale`` > 0:
    :func:`vrr.psf_rgb` passes its ``n_wavelengths / 3``, so the default is the calibrated
    count).
    """
    rows = np.atleast_2d(np.asarray(weights, dtype=np.float64))
    if count is None:
        scale = positive(scale, "scale")
        most = max(node_count(row, defocus_dpt, pupil_radius_mm) for row in rows)
        count = math.ceil(scale * most - 1e-9)
    n = min(MAX_NODES, max(1, integer(count, "count", minimum=1)))
    nodes = [_exactly(row, defocus_dpt, pupil_radius_mm, n) for row in rows]
    return np.stack([lam for lam, _ in nodes]), np.stack([w for _, w in nodes])


def eye_nodes(
    eye: Eye, defocus_dpt: float, n_wavelengths: int, channels: int
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """:func:`vrr.psf_rgb`'s ``(channels, n)`` wavelengths and weights through ``eye``.

    ``channels`` 1: the luminance mode's ``V(λ)``; 3: the retinal mode's clipped sRGB
    functions (:func:`vrr.pointspread.spectral.srgb_weights`). Each wavelength's defocus is
    ``defocus_dpt`` plus the eye's chromatic difference from its reference wavelength;
    ``n_wavelengths`` 3 (:func:`vrr.psf_rgb`'s default) gives the calibrated count. Beyond
    :data:`FULL_COUNT_DPT` the count is that at its edge times ``FULL_COUNT_DPT / |Δ|`` (at
    least :data:`MIN_NODES`).
    """
    if channels == 1:
        weight = spectral.cie_xyz(GRID_NM)[1:2]
    else:
        weight = spectral.srgb_weights(GRID_NM)
    shift = chromatic_difference_dpt(GRID_NM, eye.reference_wavelength_nm)
    radius = 0.5 * eye.pupil_diameter_mm
    scale = integer(n_wavelengths, "n_wavelengths", minimum=1) / 3
    count = None
    if abs(defocus_dpt) > FULL_COUNT_DPT:
        edge = math.copysign(FULL_COUNT_DPT, defocus_dpt) + shift
        most = max(node_count(row, edge, radius) for row in weight)
        count = max(MIN_NODES, math.ceil(scale * most * FULL_COUNT_DPT / abs(defocus_dpt)))
    return channel_nodes(weight, defocus_dpt + shift, radius, scale=scale, count=count)


def _exactly(
    weight: np.ndarray, defocus_dpt: npt.ArrayLike, pupil_radius_mm: float, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`focus_nodes` with exactly ``n`` nodes (more cells asked while a narrow lobe or
    rounded cell edges drop some)."""
    for cells in range(n, 4 * n + 1):
        lam, w = focus_nodes(weight, defocus_dpt, pupil_radius_mm, cells)
        if lam.size >= n:
            break
    if lam.size != n:
        raise ValueError(f"cannot place {n} nodes on this weight (got {lam.size})")
    return lam, w


def _checked(weight: npt.ArrayLike, defocus_dpt: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    w = np.asarray(weight, dtype=np.float64)
    d = np.asarray(defocus_dpt, dtype=np.float64)
    if w.shape != GRID_NM.shape or d.shape != GRID_NM.shape:
        raise ValueError(f"weight and defocus_dpt must be sampled on GRID_NM ({GRID_NM.size} "
                         f"values), got shapes {w.shape} and {d.shape}")
    if not (np.all(np.isfinite(w)) and np.all(w >= 0.0) and w.sum() > 0.0):
        raise ValueError("weight must be finite, non-negative and not all zero")
    if not np.all(np.isfinite(d)):
        raise ValueError("defocus_dpt must be finite")
    return w, d


def _integral(values: np.ndarray, grid: np.ndarray = GRID_NM) -> float:
    return float(np.trapezoid(values, grid))


def _moments(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cumulative ``∫ w dλ`` and ``∫ λ w dλ`` from 380 nm to each grid point, exact for the
    piecewise-linear ``w`` (cell ``[g, g + h]``, ``w = w₀ + (w₁ − w₀) t``, ``λ = g + h t``)."""
    g, h = GRID_NM[:-1], np.diff(GRID_NM)
    w0, dw = w[:-1], np.diff(w)
    zeroth = h * (w0 + 0.5 * dw)
    first = h * (g * (w0 + 0.5 * dw) + h * (0.5 * w0 + dw / 3.0))
    return (np.concatenate([[0.0], np.cumsum(zeroth)]),
            np.concatenate([[0.0], np.cumsum(first)]))


def _lobes(w: np.ndarray) -> list[tuple[int, int]]:
    """Grid index ranges ``(a, b)`` of the intervals where the piecewise-linear ``w`` > 0."""
    inside = (w[:-1] > 0.0) | (w[1:] > 0.0)  # grid cells carrying weight
    change = np.flatnonzero(np.diff(np.concatenate([[0], inside.astype(int), [0]])))
    return [(int(a), int(b)) for a, b in zip(change[::2], change[1::2], strict=True)]


def _shares(spreads: np.ndarray, n: int) -> list[int]:
    """``n`` cells shared among lobes by their spread (largest remainder), >= 1 each."""
    ideal = n * spreads / spreads.sum()
    counts = np.maximum(1, np.floor(ideal)).astype(int)
    for k in np.argsort(counts - ideal)[: max(0, n - counts.sum())]:
        counts[k] += 1
    return [int(c) for c in counts]
