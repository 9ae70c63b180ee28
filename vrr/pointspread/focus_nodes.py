"""Spectral nodes that follow the PSF: denser where a wavelength comes into focus.

A polychromatic PSF is ``∫ w(λ) PSF_λ dλ`` for a spectral weight ``w`` (the photopic ``V(λ)``
of the luminance mode). Through the chromatic eye each wavelength has its own defocus
``Δ(λ) = Δ + ΔRx(λ)`` (:mod:`vrr.optics.chromatic`), in waves ``ω(λ) = Δ R² / (2 λ)`` (the
peak of ``W₂₀``: ``Δ`` in D, ``R`` in mm, ``λ`` in µm). The PSF changes fastest with ``λ``
where ``ω`` passes through focus: per unit of ``λ`` it changes at the rate

    ρ(λ) = sqrt( (ω′ / sqrt(ω² + ω₀²))² + (1/λ)² ),

(the relative change of the blur, ``ω′ / |ω|``, far from focus; ``ω′ / ω₀`` within
:data:`FOCUS_WAVES` of it; the diffraction scale's ``1/λ`` always). Interpolating the PSF
linearly between nodes errs by ``~ w ρ² h²`` per unit ``λ`` for a node spacing ``h``, so the
nodes are placed at equal steps of ``S(λ) = ∫ (w ρ²)^{1/3} dλ`` (the spacing that minimises the
total error for a given count): ``n`` bands of equal length in ``S``, a node at each band's
middle, weighted by the band's share of ``w`` (the midpoint rule; weights positive, summing to
1, and no node in the far tails). The error falls as ``S_total³ / n²``.

Before issue 21 the luminance mode used 9 nodes of equal ``V(λ)`` weight from 496 nm: at +1 D
the wavelength in focus (~436 nm) had none, and the peak was 31-55 % too low.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from vrr.checks import integer, positive

__all__ = ["focus_nodes", "GRID_NM", "FOCUS_WAVES"]

#: Wavelength grid of the node placement (nm): 380-780 nm every 0.5 nm.
GRID_NM = np.linspace(380.0, 780.0, 801)
GRID_NM.flags.writeable = False
#: ``ω₀``: within this many waves of focus the PSF changes as near focus (slowly: its change
#: is quadratic at focus). 2 waves measured better than 0.5 (L1 0.015 against 0.025 at 7 mm,
#: 0 D, 18 nodes; 0.0037 against 0.0059 at 3 mm, +1 D).
FOCUS_WAVES = 2.0

def _rate(wavelength_nm: np.ndarray, defocus_dpt: np.ndarray, pupil_radius_mm: float) -> np.ndarray:
    """``ρ(λ)`` of the module notes, per nm."""
    waves = defocus_dpt * pupil_radius_mm**2 / (2.0 * wavelength_nm * 1e-3)
    slope = np.gradient(waves, wavelength_nm)
    return np.sqrt((slope / np.hypot(waves, FOCUS_WAVES)) ** 2 + (1.0 / wavelength_nm) ** 2)


def _spread(weight: np.ndarray, defocus_dpt: np.ndarray, pupil_radius_mm: float) -> np.ndarray:
    """``S(λ)`` on :data:`GRID_NM` (cumulative, from 0), with ``weight`` normalised to sum 1."""
    w = weight / np.trapezoid(weight, GRID_NM)
    density = np.cbrt(w * _rate(GRID_NM, defocus_dpt, pupil_radius_mm) ** 2)
    steps = 0.5 * (density[1:] + density[:-1]) * np.diff(GRID_NM)
    return np.concatenate([[0.0], np.cumsum(steps)])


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


def focus_nodes(
    weight: npt.ArrayLike, defocus_dpt: npt.ArrayLike, pupil_radius_mm: float, n: int
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """``n`` wavelengths (nm, ascending) and weights (sum 1) for ``∫ weight(λ) PSF_λ dλ``.

    Parameters
    ----------
    weight : (801,) array_like
        The spectral weight on :data:`GRID_NM` (e.g. ``V(λ)``), >= 0.
    defocus_dpt : (801,) array_like
        Each wavelength's total defocus ``Δ + ΔRx(λ)``, D, on :data:`GRID_NM`.
    pupil_radius_mm : float
        Pupil radius, mm.
    n : int
        Number of nodes.

    Examples
    --------
    >>> from vrr.optics.chromatic import chromatic_difference_dpt
    >>> v = np.exp(-0.5 * ((GRID_NM - 560.0) / 45.0) ** 2)
    >>> lam, w = focus_nodes(v, 1.0 + chromatic_difference_dpt(GRID_NM, 555.0), 1.5, 9)
    >>> bool(np.all(np.diff(lam) > 0)), round(float(w.sum()), 12), bool(lam[0] < 440)
    (True, 1.0, True)
    """
    w, d = _checked(weight, defocus_dpt)
    n = integer(n, "n", minimum=1)
    spread = _spread(w, d, positive(pupil_radius_mm, "pupil_radius_mm"))
    mass = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(GRID_NM))])
    # n bands of equal length in S; each node at its band's middle (in S), weighted by the
    # band's share of the weight (the midpoint rule: no node sits in the far tails)
    steps = np.linspace(0.0, spread[-1], 2 * n + 1)
    edges = np.interp(steps[::2], spread, GRID_NM)
    wavelengths = np.interp(steps[1::2], spread, GRID_NM)
    weights = np.diff(np.interp(edges, GRID_NM, mass))
    return np.round(wavelengths, 3), weights / weights.sum()
