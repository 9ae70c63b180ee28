"""The pupil function sampled for the wave PSF: each sample the average over its grid cell.

Each sample is ``∫_cell A exp(i 2π W / λ) / du²``: the exact fraction of the cell inside the
rim (:func:`vrr.optics.pupil.disk_cell_coverage`), times the Stiles-Crawford amplitude, times
the phasor at the cell's centre, times ``sinc(∂W/∂x du/λ) sinc(∂W/∂y du/λ)``, the cell average
of a locally linear phase. The samples are those of the pupil convolved with one cell, whose
transform :func:`vrr.pointspread.wave.wave_intensity` divides back out
(:mod:`vrr.pointspread.wave` explains the sampling). :func:`pupil_rows` writes them straight
into the zero-padded buffer of the row transforms; :func:`pupil_field` gives the plain square.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from vrr.optics.pupil import disk_cell_coverage_rim, stiles_crawford_amplitude
from vrr.pointspread.polynomial import TensorPolynomial

__all__ = [
    "pupil_field", "pupil_rows", "pupil_block", "covered_phasor", "padded_coordinates", "sinc32",
]

#: How a cell the rim crosses is sampled: ``"covered"``, its exact coverage times the mean of
#: the locally linear phasor over the covered part (:func:`covered_phasor`); ``"centre"``, the
#: full cell's centre phasor and sinc (vrr before issue 21, kept for ``vrr bench psf``). The
#: centre of a rim cell often lies outside the pupil, where the phase is the polynomial's
#: extrapolation: against the quadrature reference (:mod:`vrr.pointspread.quadrature`) that
#: cost L1 3e-3 to 1.2e-2 on aberrated 3-6 mm pupils.
RIM_PHASE = "covered"
#: Gauss–Legendre nodes per smooth piece across a rim cell (:func:`covered_phasor`; the chord
#: along each node is integrated in closed form).
RIM_NODES = 6


def pupil_field(
    poly: TensorPolynomial,
    u_mm: np.ndarray,
    *,
    wavelength_nm: float,
    rho_per_mm2: float,
) -> tuple[np.ndarray, float]:
    """The pupil function averaged over each cell of the square grid ``u_mm`` ([iy, ix]).

    Returns the samples and the light through them; see :func:`pupil_block`.
    """
    field = np.empty((u_mm.size, u_mm.size), dtype=np.complex128)
    energy = pupil_block(poly, padded_coordinates(u_mm), u_mm, field, wavelength_nm=wavelength_nm,
                          rho_per_mm2=rho_per_mm2)
    return field, energy


def pupil_rows(
    poly: TensorPolynomial,
    u_mm: np.ndarray,
    n: int,
    *,
    wavelength_nm: float,
    rho_per_mm2: float,
) -> tuple[np.ndarray, float]:
    """The pupil samples zero-padded to ``n`` columns, ``x`` wrapped (``u >= 0`` first).

    The two column blocks are written in place (no padded copy of the pupil), each evaluated
    with one neighbouring column on either side so that the slopes stay central differences.
    """
    m = u_mm.size
    half = m // 2
    rows = np.zeros((m, n), dtype=np.complex64)
    options = dict(wavelength_nm=wavelength_nm, rho_per_mm2=rho_per_mm2)
    step = float(u_mm[1] - u_mm[0])
    energy = pupil_block(poly, padded_coordinates(u_mm[half:], step), u_mm,
                         rows[:, : m - half], **options)
    energy += pupil_block(poly, padded_coordinates(u_mm[:half], step), u_mm,
                          rows[:, n - half :], **options)
    return rows, energy


def padded_coordinates(u_mm: np.ndarray, step: float | None = None) -> np.ndarray:
    """``u_mm`` with one more equally spaced coordinate at each end."""
    step = float(u_mm[1] - u_mm[0]) if step is None else step
    return np.concatenate([[u_mm[0] - step], u_mm, [u_mm[-1] + step]])


def pupil_block(
    poly: TensorPolynomial,
    x_mm: np.ndarray,
    y_mm: np.ndarray,
    out: np.ndarray,
    *,
    wavelength_nm: float,
    rho_per_mm2: float,
) -> float:
    """Write the cell-averaged pupil function on ``x_mm[1:-1] × y_mm`` into ``out`` ([iy, ix]).

    Each sample is ``∫_cell A exp(i 2π W / λ) / du²``: the exact fraction of the cell inside
    the rim (:func:`vrr.optics.pupil.disk_cell_coverage`) times the phasor at the centre times
    ``sinc(∂W/∂x du/λ) sinc(∂W/∂y du/λ)``, the cell average of a locally linear phase. The
    samples are then those of the pupil convolved with one cell, whose transform
    :func:`wave_intensity` divides back out. ``x_mm`` carries one neighbouring column at each
    end (for the slopes), which is not written. Returns the light through the written cells.
    """
    radius = poly.radius_mm
    x_in = x_mm[1:-1]
    amplitude, partial = disk_cell_coverage_rim(x_in, y_mm, radius)  # partial: the rim's cells
    rim = partial if RIM_PHASE == "covered" else None
    if rho_per_mm2 > 0.0:
        # the Stiles-Crawford amplitude, as Eye.pupil_amplitude: 10^(-ρ r²/2) is the outer
        # product of its two axes' factors (rim cells use the rim value rather than 0, so that
        # the coverage weight alone shapes the edge: the amplitude falls with r², so clamping
        # r² at R² is taking the larger of the two; a fully covered cell's centre is inside,
        # so only the rim cells are clamped)
        along_x = stiles_crawford_amplitude(x_in * x_in, rho_per_mm2)
        along_y = stiles_crawford_amplitude(y_mm * y_mm, rho_per_mm2)
        coverage = amplitude[partial]
        unclamped = along_y[partial[0]] * along_x[partial[1]]
        clamped = np.maximum(unclamped, stiles_crawford_amplitude(radius * radius, rho_per_mm2))
        # the light, Σ coverage T²: a matrix-vector product, corrected at the clamped cells
        # (einsum's loop, not BLAS's threads: vrr.pointspread.polynomial.outer_sum)
        energy = float(np.square(along_y) @ np.einsum("ij,j->i", amplitude, np.square(along_x)))
        energy += float(np.sum(coverage * (clamped * clamped - unclamped * unclamped)))
        amplitude *= along_y[:, None]
        amplitude *= along_x
        amplitude[partial] = coverage * clamped
    else:
        energy = float(np.sum(amplitude))
    rim_amplitude = amplitude[rim] if rim is not None else None
    waves = poly.grid(x_mm, y_mm)
    waves *= 1e3 / wavelength_nm
    # the phase step across a cell, ∂W/∂x du / λ in waves: the central difference of W on the
    # grid (exact for a quadratic W; the rest errs by du² times W's third derivative over 6,
    # far below 1e-6 waves)
    step = np.subtract(waves[:, 2:], waves[:, :-2])
    step *= 0.5
    rim_x = step[rim] if rim is not None else None
    factor = sinc32(step)  # float32 scratch, reused below (in place: no temporaries)
    amplitude *= factor
    waves = waves[:, 1:-1]
    # along y the same central difference (one-sided on the first and last rows, which lie
    # outside the rim), into the same buffer
    np.subtract(waves[2:], waves[:-2], out=step[1:-1])
    step[1:-1] *= 0.5
    np.subtract(waves[1], waves[0], out=step[0])
    np.subtract(waves[-1], waves[-2], out=step[-1])
    rim_y = step[rim] if rim is not None else None
    amplitude *= sinc32(step, out=factor)
    # the phase reduced to [-1/2, 1/2] waves in float64 (no precision lost however many waves W
    # holds); the phasor then in float32, whose SIMD sin/cos are ~20x faster than float64's,
    # at a phasor error near 1e-7 (the transform and the PSF stay float64)
    waves -= np.rint(waves, out=step)
    angle = np.multiply(waves, 2.0 * np.pi, out=np.empty_like(factor), casting="same_kind")
    del waves, step
    np.multiply(np.cos(angle, out=factor), amplitude, out=out.real, casting="same_kind")
    np.multiply(np.sin(angle, out=factor), amplitude, out=out.imag, casting="same_kind")
    if rim is not None and rim[0].size:
        # a cell the rim crosses: its exact coverage times the average of the locally linear
        # phase over the covered part only (the full cell's sinc and centre phase describe
        # light partly outside the pupil; issue 21's diagnosis)
        step = float(x_mm[1] - x_mm[0])
        average = covered_phasor(x_in[rim[1]], y_mm[rim[0]], step, radius, rim_x, rim_y)
        out[rim] = rim_amplitude * np.exp(1j * angle[rim].astype(np.float64)) * average
    return energy


def covered_phasor(
    x_mm: np.ndarray,
    y_mm: np.ndarray,
    step_mm: float,
    radius_mm: float,
    slope_x_waves: np.ndarray,
    slope_y_waves: np.ndarray,
) -> np.ndarray:
    """Mean of ``exp(i 2π (g_x ξ + g_y η))`` over the part of each cell inside the disk.

    Cells centred at ``(x_mm, y_mm)`` (1-D arrays, one entry per cell) of side ``step_mm``;
    ``ξ, η = (u − centre) / step`` and ``g`` the phase step across the cell in waves. Along
    ``y`` the covered chord of each ``x`` is integrated in closed form; across ``x`` the chord's
    length is smooth between the points where the rim meets the cell's top or bottom edge (or
    the disk's extreme ``x = ±R``), so the cell is split there and each piece gets
    :data:`RIM_NODES` Gauss–Legendre nodes. Normalised by the same rule's area, so the result
    has modulus <= 1 and is 1 for a flat phase.
    """
    r2 = radius_mm * radius_mm
    x0 = x_mm - 0.5 * step_mm
    x1 = x_mm + 0.5 * step_mm
    y0 = y_mm - 0.5 * step_mm
    y1 = y_mm + 0.5 * step_mm
    kinks = [np.sqrt(np.maximum(r2 - y * y, 0.0)) for y in (y0, y1)] + [np.full_like(x0, radius_mm)]
    cuts = np.sort(np.clip(np.stack([x0, x1, *kinks, *(-k for k in kinks)], axis=1),
                           x0[:, None], x1[:, None]), axis=1)  # [cell, 8]
    t, w = _gauss_legendre(RIM_NODES)
    half = 0.5 * (cuts[:, 1:] - cuts[:, :-1])  # [cell, piece]
    # most of a cell's 7 pieces are empty (the cuts outside it are clipped onto its sides):
    # only the others are integrated, as a flat list of pieces with their cell's index
    cell, piece = np.nonzero(half > 0.0)
    half = half[cell, piece][:, None]
    x = 0.5 * (cuts[cell, piece + 1] + cuts[cell, piece])[:, None] + half * t  # [piece, node]
    weight = (half * w) / step_mm  # dξ
    h = np.sqrt(np.maximum(r2 - x * x, 0.0))
    lo = np.maximum(y0[cell, None], -h)
    hi = np.minimum(y1[cell, None], h)
    length = np.maximum(hi - lo, 0.0) / step_mm  # covered chord, in cells
    mid = (0.5 * (lo + hi) - y_mm[cell, None]) / step_mm
    xi = (x - x_mm[cell, None]) / step_mm
    gx = np.asarray(slope_x_waves, dtype=np.float64)[cell, None]
    gy = np.asarray(slope_y_waves, dtype=np.float64)[cell, None]
    # ∫ exp(i 2π g_y η) dη over the chord [mid ± length / 2]:
    # length · exp(i 2π g_y mid) · sinc(g_y length)
    chord = np.sum(length * np.sinc(gy * length) * np.exp(2j * np.pi * (gx * xi + gy * mid))
                   * weight, axis=1)
    cells = x_mm.size
    area = np.bincount(cell, np.sum(length * weight, axis=1), minlength=cells)
    total = (np.bincount(cell, chord.real, minlength=cells)
             + 1j * np.bincount(cell, chord.imag, minlength=cells))
    return np.where(area > 0.0, total / np.where(area > 0.0, area, 1.0), 1.0)


@lru_cache(maxsize=8)
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``n``-point Gauss–Legendre nodes and weights on [-1, 1], read-only; memoised (numpy
    solves an eigenproblem for them: 6 % of a small pupil's PSF when asked per call)."""
    t, w = np.polynomial.legendre.leggauss(n)
    t.flags.writeable = False
    w.flags.writeable = False
    return t, w


def sinc32(x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``sin(πx) / (πx)`` in float32 (1 at 0); ``x`` float64 in, a float32 array out (``out``,
    of ``x``'s shape, or a new one)."""
    y = np.multiply(x, np.pi, out=np.empty(x.shape, np.float32), casting="same_kind")
    # sinc is even, and below 1e-30 sin(y) / y is 1 in float32: so |y| raised to 1e-30 gives
    # the limit at 0 without a masked division
    np.abs(y, out=y)
    np.maximum(y, np.float32(1e-30), out=y)
    out = np.sin(y, out=out)
    out /= y
    return out
