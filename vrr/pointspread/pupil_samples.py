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

import numpy as np

from vrr.optics.pupil import disk_cell_coverage, stiles_crawford_amplitude
from vrr.pointspread.polynomial import TensorPolynomial

__all__ = ["pupil_field", "pupil_rows", "pupil_block", "padded_coordinates", "sinc32"]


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
    amplitude = disk_cell_coverage(x_in, y_mm, radius)
    if rho_per_mm2 > 0.0:
        # the Stiles-Crawford amplitude, as Eye.pupil_amplitude: 10^(-ρ r²/2) is the outer
        # product of its two axes' factors (rim cells use the rim value rather than 0, so that
        # the coverage weight alone shapes the edge: the amplitude falls with r², so clamping
        # r² at R² is taking the larger of the two)
        along_x = stiles_crawford_amplitude(x_in * x_in, rho_per_mm2)
        along_y = stiles_crawford_amplitude(y_mm * y_mm, rho_per_mm2)
        transmission = np.multiply.outer(along_y, along_x)
        np.maximum(transmission, stiles_crawford_amplitude(radius * radius, rho_per_mm2),
                   out=transmission)
        amplitude *= transmission
        energy = float(np.vdot(amplitude.ravel(), transmission.ravel()))
        del transmission
    else:
        energy = float(np.sum(amplitude))
    waves = poly.grid(x_mm, y_mm)
    waves *= 1e3 / wavelength_nm
    # the phase step across a cell, ∂W/∂x du / λ in waves: the central difference of W on the
    # grid (exact for a quadratic W; the rest errs by du² times W's third derivative over 6,
    # far below 1e-6 waves)
    amplitude *= sinc32(0.5 * (waves[:, 2:] - waves[:, :-2]))
    waves = waves[:, 1:-1]
    amplitude *= sinc32(np.gradient(waves, axis=0))
    # the phase reduced to [-1/2, 1/2] waves in float64 (no precision lost however many waves W
    # holds); the phasor then in float32, whose SIMD sin/cos are ~20x faster than float64's,
    # at a phasor error near 1e-7 (the transform and the PSF stay float64)
    waves -= np.rint(waves)
    angle = (2.0 * np.pi * waves).astype(np.float32)
    del waves
    out.real = np.cos(angle) * amplitude
    out.imag = np.sin(angle) * amplitude
    return energy


def sinc32(x: np.ndarray) -> np.ndarray:
    """``sin(πx) / (πx)`` in float32 (1 at 0); ``x`` float64 in, a new float32 array out."""
    y = (np.pi * x).astype(np.float32)
    # sinc is even, and below 1e-30 sin(y) / y is 1 in float32: so |y| raised to 1e-30 gives
    # the limit at 0 without a masked division
    np.abs(y, out=y)
    np.maximum(y, np.float32(1e-30), out=y)
    out = np.sin(y)
    out /= y
    return out
