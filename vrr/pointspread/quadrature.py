"""An independent reference PSF: the Fraunhofer pupil integral by Gauss–Legendre quadrature.

Nothing here is shared with the engine (:mod:`vrr.pointspread.wave`): no grid, no FFT, no cell
averaging, its own Zernike evaluation. The PSF of pixel ``(p, q)`` is the mean over the pixel
of the far-field intensity

    I(s) = |∫_disk A(u) exp(i 2π W(u) / λ) exp(−i 2π s·u / λ) d²u|²,

with ``u`` in mm over the pupil of radius ``R``, ``s`` in radians (OSA axes), ``W`` in µm and
``λ`` in mm (Goodman, *Introduction to Fourier Optics*, eq. 4-25; the same sign chain as
:mod:`vrr.pointspread`: the light lands at ``s = +∇W``).

Quadrature
----------
* Pupil: rows ``y = R sin θ`` at the Gauss–Legendre nodes of ``θ ∈ [−π/2, π/2]`` (π/2 times
  as many as along a chord: the phase runs that much faster in ``θ``), and along each row its
  chord ``x = R cos θ · t`` at the Gauss–Legendre nodes of ``t ∈ [−1, 1]``. The
  rim is exact (each chord ends on the circle) and the integrand, weighted by
  ``dx dy = R² cos² θ dθ dt``, is analytic in ``(θ, t)``: the rule converges exponentially once
  it resolves the phase's oscillation (:func:`pupil_nodes`).
* Pixels: the intensity is band limited (its spectrum, the OTF, vanishes beyond ``D / λ``
  cycles per radian), so its mean over a pixel is an integral of an entire function; the
  Gauss–Legendre nodes of each pixel's two axes converge exponentially (:func:`pixel_nodes`).
* Evaluation: the phasor of a row factorises, ``exp(−i k s_y y) · Σ_t exp(−i k s_x x_t) c_t``,
  and ``exp(−i k s_x x)`` factorises again over the pixel centre and the node's offset, so the
  work is two matrix products over exponentials of small outer products (``k = 2π/λ``).

Everything is float64/complex128. The result is normalised to sum 1 over the requested field
(the engine normalises over its own field the same way), and is returned in the patient's view
(both axes flipped, :mod:`vrr.pointspread`).
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.special import roots_legendre

from vrr.checks import integer, non_negative, positive
from vrr.optics.wavefront import Wavefront
from vrr.units import ARCMIN_RAD

__all__ = [
    "reference_psf",
    "pixel_intensity",
    "zernike_sum",
    "pupil_nodes",
    "pixel_nodes",
    "MAX_REFERENCE_ORDER",
]

#: Highest radial order the explicit factorial sum evaluates (its terms alternate and grow as
#: ``2^n``; at order 20 they reach ~1e5, so the sum still holds ~1e-11 relative in float64).
MAX_REFERENCE_ORDER = 20
#: Extra Gauss–Legendre nodes beyond half the phase's swing in radians (:func:`pupil_nodes`).
#: A rule of ``n`` nodes is exact to degree ``2n − 1``, and the Chebyshev series of
#: ``exp(i ω t)`` on [−1, 1] falls below 1e-12 a few tens of terms past degree ``ω``.
PUPIL_NODE_MARGIN = 24
#: ... and the same for a pixel's axis, whose band-limited intensity swings far less.
PIXEL_NODE_MARGIN = 8
#: Samples per axis of the grid on which :func:`pupil_nodes` bounds the wavefront's slope.
_SLOPE_GRID = 161
#: Rows of the pupil evaluated per block (bounds the working arrays, ~tens of MB).
_ROW_BLOCK = 32


@lru_cache(maxsize=64)
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on [−1, 1] (scipy's, O(n²); numpy's companion-matrix
    eigenvalues cost O(n³), seconds at the ~500 nodes a wide field needs). Read-only."""
    nodes, weights = roots_legendre(n)
    nodes.flags.writeable = False
    weights.flags.writeable = False
    return nodes, weights


def _ansi_to_nm(j: int) -> tuple[int, int]:
    """OSA/ANSI single index → (n, m): ``j = (n (n + 2) + m) / 2``."""
    n = math.ceil((-3.0 + math.sqrt(9.0 + 8.0 * j)) / 2.0 - 1e-12)
    return n, 2 * j - n * (n + 2)


def _radial(n: int, m: int, rho: np.ndarray) -> np.ndarray:
    """``R_n^|m|(ρ)`` by its explicit factorial sum (Born & Wolf 9.2.1, eq. 9)."""
    m = abs(m)
    out = np.zeros_like(rho)
    for k in range((n - m) // 2 + 1):
        c = (-1) ** k * math.factorial(n - k) // (
            math.factorial(k) * math.factorial((n + m) // 2 - k) * math.factorial((n - m) // 2 - k)
        )
        out += float(c) * rho ** (n - 2 * k)
    return out


def zernike_sum(wavefront: Wavefront, x_mm: npt.ArrayLike, y_mm: npt.ArrayLike) -> np.ndarray:
    """The wavefront ``W`` (µm) at pupil points ``(x, y)`` (mm, OSA axes), term by term.

    Unit-RMS OSA/ANSI Zernikes (Thibos et al. 2002): ``N R_n^|m|(ρ) cos(mθ)`` for ``m >= 0``,
    ``N R_n^|m|(ρ) sin(|m|θ)`` for ``m < 0``, ``N = sqrt(2 (n + 1))`` (``sqrt(n + 1)`` when
    ``m = 0``), ``ρ = r / R``, ``θ`` counter-clockwise from +x. Written out here rather than
    taken from :mod:`vrr.optics.zernike` so that the reference shares no code with the engine.
    """
    x = np.asarray(x_mm, dtype=np.float64) / wavefront.pupil_radius_mm
    y = np.asarray(y_mm, dtype=np.float64) / wavefront.pupil_radius_mm
    rho = np.hypot(x, y)
    theta = np.arctan2(y, x)
    out = np.zeros(np.broadcast(x, y).shape)
    for j, c in enumerate(np.asarray(wavefront.coefficients_um, dtype=np.float64)):
        if c == 0.0 or j == 0:
            continue
        n, m = _ansi_to_nm(j)
        if n > MAX_REFERENCE_ORDER:
            raise ValueError(
                f"the quadrature reference evaluates Zernike orders up to "
                f"{MAX_REFERENCE_ORDER}, got a coefficient of order {n} (j = {j})"
            )
        norm = math.sqrt(n + 1.0) if m == 0 else math.sqrt(2.0 * (n + 1.0))
        angular = np.cos(m * theta) if m >= 0 else np.sin(-m * theta)
        out += c * norm * _radial(n, m, rho) * angular
    return out


def _max_slope_rad(wavefront: Wavefront) -> float:
    """``max |∇W|`` over the pupil (radians), by central differences on a fine grid."""
    r = wavefront.pupil_radius_mm
    u = np.linspace(-r, r, _SLOPE_GRID)
    w = zernike_sum(wavefront, u[None, :], u[:, None])
    gy, gx = np.gradient(w, u, u)
    inside = np.hypot(u[None, :], u[:, None]) <= r
    return float(np.max(np.hypot(gx, gy)[inside])) * 1e-3  # µm/mm -> rad


def pupil_nodes(wavefront: Wavefront, field_halfwidth_rad: float) -> int:
    """Gauss–Legendre nodes per pupil axis that resolve the integrand's phase.

    Along a chord the phase ``k (W − s·u)`` changes at most at ``k (max|∇W| + |s|)`` radians per
    mm, so over ``t ∈ [−1, 1]`` (and likewise ``θ``) it swings by at most ``ω = k R (max|∇W| +
    √2 s_max)``. ``ω / 2 + ω^{1/3}·4`` nodes resolve it (degree ``2n − 1 ≥ ω + ...``), plus
    :data:`PUPIL_NODE_MARGIN`; ``tests/pointspread/test_quadrature.py`` shows the convergence.
    """
    k = 2.0 * math.pi / (wavefront.wavelength_nm * 1e-6)
    omega = k * wavefront.pupil_radius_mm * (
        _max_slope_rad(wavefront) + math.sqrt(2.0) * field_halfwidth_rad
    )
    return math.ceil(0.5 * omega + 4.0 * omega ** (1.0 / 3.0)) + PUPIL_NODE_MARGIN


def pixel_nodes(pupil_diameter_mm: float, pitch_rad: float, wavelength_nm: float) -> int:
    """Gauss–Legendre nodes per pixel axis: the intensity's band limit ``D/λ`` over a pixel.

    Over a half pixel (``τ ∈ [−1, 1]``) the intensity's highest frequency is
    ``ω = π D pitch / λ`` radians; ``ω / 2`` nodes plus :data:`PIXEL_NODE_MARGIN`.
    """
    omega = math.pi * pupil_diameter_mm * pitch_rad / (wavelength_nm * 1e-6)
    return math.ceil(0.5 * omega) + PIXEL_NODE_MARGIN


def _pupil_rule(
    wavefront: Wavefront, n: int, rho_per_mm2: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows ``y`` (n,), chord nodes ``x`` (n, n) and complex weights ``c`` (n, n)."""
    r = wavefront.pupil_radius_mm
    t, t_weights = _gauss_legendre(n)
    nodes, weights = _gauss_legendre(_row_count(n))
    theta = 0.5 * math.pi * nodes
    y = r * np.sin(theta)
    half = r * np.cos(theta)
    x = half[:, None] * t[None, :]
    weight = (0.5 * math.pi * weights * half * half)[:, None] * t_weights[None, :]
    waves = zernike_sum(wavefront, x, y[:, None]) * (1e3 / wavefront.wavelength_nm)
    amplitude = weight
    if rho_per_mm2 > 0.0:  # Stiles–Crawford amplitude 10^(−ρ r² / 2)
        amplitude = weight * 10.0 ** (-0.5 * rho_per_mm2 * (x * x + y[:, None] ** 2))
    return y, x, amplitude * np.exp(2j * math.pi * waves)


def pixel_intensity(
    wavefront: Wavefront,
    *,
    pitch_arcmin: float,
    size_px: int,
    stiles_crawford_rho: float = 0.0,
    n_pupil: int | None = None,
    n_pixel: int | None = None,
) -> tuple[npt.NDArray[np.float64], float]:
    """Pixel-mean intensity ``[s_y, s_x]`` (OSA axes, unnormalised, mm⁴) and the pupil's energy.

    Pixel ``k`` of each axis is centred at ``s = (k − size_px // 2) · pitch``. The second value
    is the Parseval total ``∫ I d²s = λ² ∫ |A|² d²u``, so
    ``pitch² · sum(I) / total`` is the fraction of the light inside the field.

    ``stiles_crawford_rho`` is the Stiles–Crawford ρ, mm⁻² (amplitude ``10^(−ρ r²/2)``,
    :mod:`vrr.optics.pupil`); ``n_pupil`` and ``n_pixel`` the Gauss–Legendre nodes per pupil
    chord (the rows get π/2 times as many) and per pixel axis, by default :func:`pupil_nodes`
    and :func:`pixel_nodes` (converged to ~1e-9 in L1).
    """
    pitch = positive(pitch_arcmin, "pitch_arcmin") * ARCMIN_RAD
    size = integer(size_px, "size_px", minimum=1, odd=True)
    rho = non_negative(stiles_crawford_rho, "stiles_crawford_rho")
    lam = wavefront.wavelength_nm * 1e-6
    k = 2.0 * math.pi / lam
    if n_pupil is None:
        n_pupil = pupil_nodes(wavefront, (size // 2 + 0.5) * pitch)
    if n_pixel is None:
        n_pixel = pixel_nodes(wavefront.pupil_diameter_mm, pitch, wavefront.wavelength_nm)
    n_pupil = integer(n_pupil, "n_pupil", minimum=2)
    n_pixel = integer(n_pixel, "n_pixel", minimum=1)
    offsets, offset_weights = _gauss_legendre(n_pixel)
    offsets = 0.5 * pitch * offsets
    centres = (np.arange(size) - size // 2) * pitch
    y, x, c = _pupil_rule(wavefront, n_pupil, rho)
    rows_n = y.size
    # G[row, pixel, node] = Σ_t exp(−i k s_x x[row, t]) c[row, t], s_x = centre + offset
    g = np.empty((rows_n, size, n_pixel), dtype=np.complex128)
    for lo in range(0, rows_n, _ROW_BLOCK):
        xs, cs = x[lo : lo + _ROW_BLOCK], c[lo : lo + _ROW_BLOCK]
        by_centre = np.exp(-1j * k * centres[None, :, None] * xs[:, None, :])
        by_offset = np.exp(-1j * k * offsets[None, :, None] * xs[:, None, :]) * cs[:, None, :]
        # einsum's own loop: a stack of small complex products, where BLAS's per-call
        # threading cost 300x more on a loaded 2-core machine
        g[lo : lo + _ROW_BLOCK] = np.einsum("rpt,rit->rpi", by_centre, by_offset)
    s = (centres[:, None] + offsets[None, :]).ravel()
    rows = np.exp(-1j * k * np.outer(s, y))  # [s_y node, row]
    field = rows @ g.reshape(rows_n, size * n_pixel)  # [s_y node, s_x node]
    intensity = (field.real**2 + field.imag**2).reshape(size, n_pixel, size, n_pixel)
    w = 0.5 * offset_weights
    pixels = np.einsum("aibj,i,j->ab", intensity, w, w)
    energy = lam * lam * float(np.sum(np.abs(c) ** 2 / _area_weights(wavefront, n_pupil)))
    return pixels, energy


def _area_weights(wavefront: Wavefront, n: int) -> np.ndarray:
    """The real quadrature weights ``dx dy`` of :func:`_pupil_rule` (for ``∫ |A|²``)."""
    r = wavefront.pupil_radius_mm
    _, t_weights = _gauss_legendre(n)
    nodes, weights = _gauss_legendre(_row_count(n))
    half = r * np.cos(0.5 * math.pi * nodes)
    return (0.5 * math.pi * weights * half * half)[:, None] * t_weights[None, :]


def _row_count(n: int) -> int:
    """Rows for ``n`` nodes per chord: the phase ``k s_y R sin θ`` runs π/2 times faster in
    the row rule's variable (``θ = π/2 · node``) than a chord's phase in ``t``."""
    return math.ceil(0.5 * math.pi * n)


def reference_psf(
    wavefront: Wavefront, *, pitch_arcmin: float, size_px: int, **quadrature: Any
) -> npt.NDArray[np.float64]:
    """The quadrature reference PSF: ``(size_px, size_px)`` float64, patient's view, sum 1.

    Parameters
    ----------
    wavefront : Wavefront
        The total wavefront (defocus and chromatic shift included, e.g. a
        :class:`~vrr.pointspread.request.PSFRequest`'s), at its ``wavelength_nm``.
    pitch_arcmin : float
        Pixel pitch, arcmin.
    size_px : int
        Odd field side, pixels; the PSF is normalised over this field.
    **quadrature
        ``stiles_crawford_rho`` (mm⁻², default 0), ``n_pupil`` and ``n_pixel``, as for
        :func:`pixel_intensity`.

    Returns
    -------
    ndarray, shape (size_px, size_px), float64
        Odd, centred, non-negative, summing to 1; columns increase to the patient's right.

    Raises
    ------
    ValueError
        For a bad argument, or a Zernike order above :data:`MAX_REFERENCE_ORDER`.

    Examples
    --------
    >>> import vrr
    >>> ref = reference_psf(vrr.Wavefront({}, 3.0, 555.0), pitch_arcmin=0.5, size_px=9)
    >>> ref.shape, round(float(ref.sum()), 12), bool(ref[4, 4] == ref.max())
    ((9, 9), 1.0, True)
    """
    if not isinstance(wavefront, Wavefront):
        raise ValueError(f"wavefront must be a vrr.Wavefront, got {type(wavefront).__name__}")
    pixels, _ = pixel_intensity(wavefront, pitch_arcmin=pitch_arcmin, size_px=size_px,
                                **quadrature)
    pixels = pixels[::-1, ::-1]  # OSA [s_y, s_x] -> patient's view
    return np.ascontiguousarray(pixels / np.sum(pixels))
