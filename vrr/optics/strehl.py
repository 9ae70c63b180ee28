"""The Strehl ratio of a wavefront, from the pupil integral alone (no PSF needed)."""

from __future__ import annotations

import math

import numpy as np

from vrr.optics.pupil import disk_rule, stiles_crawford_amplitude
from vrr.optics.wavefront import Wavefront

__all__ = ["strehl_ratio", "marechal_strehl"]


def marechal_strehl(rms_um: float, wavelength_nm: float) -> float:
    """Maréchal's approximation ``exp(-(2 π σ / λ)^2)`` (good for σ below about λ/14)."""
    phase_rms = 2.0 * math.pi * rms_um * 1e3 / wavelength_nm
    return math.exp(-(phase_rms**2))


def strehl_ratio(
    wavefront: Wavefront,
    *,
    wavelength_nm: float | None = None,
    stiles_crawford_rho: float = 0.0,
    samples: int | None = None,
) -> float:
    """Strehl ratio from the exact pupil integral ``|<A e^{i 2π W/λ}>|^2 / <A>^2``.

    With amplitude ``A`` (Stiles-Crawford ``10^(-ρ r^2 / 2)``), the on-axis intensity relative
    to the same pupil without aberration is ``|∫A e^{iφ}|^2 / (∫A)^2``. Tilt is removed first
    (it moves the peak, it does not lower it). The integral uses Gauss-Legendre in ``rho^2``
    times a uniform azimuthal rule (:func:`vrr.optics.pupil.disk_rule`), with enough nodes to
    resolve the phase: the count grows with the peak-to-valley phase so the result converges.
    """
    wavelength = wavefront.wavelength_nm if wavelength_nm is None else float(wavelength_nm)
    coefficients = wavefront.coefficients_um.copy()
    coefficients[:3] = 0.0
    detilted = Wavefront(coefficients, wavefront.pupil_diameter_mm, wavefront.wavelength_nm)
    if samples is None:
        # ~8 nodes per wave of phase variation across the radius, never fewer than 32
        waves = 2.0 * math.sqrt(2.0) * detilted.rms_um * 1e3 / wavelength
        samples = int(min(2048, max(32, 8 * (waves + detilted.max_order + 2))))
    xs, ys, weights = disk_rule(samples, 2 * samples)
    radius = wavefront.pupil_radius_mm
    x, y = radius * xs, radius * ys
    phase = 2.0 * np.pi * detilted.opd_um(x, y) * 1e3 / wavelength
    amplitude = stiles_crawford_amplitude(x * x + y * y, stiles_crawford_rho)
    field = np.sum(weights * amplitude * np.exp(1j * phase))
    return float(abs(field) ** 2 / np.sum(weights * amplitude) ** 2)
