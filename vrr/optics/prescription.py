"""Spectacle prescriptions and power vectors: the second-order refraction of a wavefront.

A prescription ``(sphere, cylinder, axis)`` is the correcting lens (a myope's sphere is
negative), axis in TABO degrees. Power vectors ``(M, J0, J45)`` (Thibos, Wheeler & Horner 1997)
add and average like vectors; the relation to Zernike coefficients is stated once in
:mod:`vrr.optics.wavefront`. A lens at vertex distance ``d`` in front of the cornea is moved to
the corneal plane meridian by meridian, ``F_c = F_s / (1 - d F_s)`` (and back,
``F_s = F_c / (1 + d F_c)``).
"""

from __future__ import annotations

import math

__all__ = ["prescription_to_power_vector", "power_vector_to_prescription", "move_meridians"]


def prescription_to_power_vector(
    sphere: float, cylinder: float, axis_deg: float
) -> tuple[float, float, float]:
    """``(M, J0, J45)`` in D of a sphero-cylinder ``(sphere, cylinder, axis_deg)``."""
    angle = math.radians(2.0 * axis_deg)
    return (
        sphere + 0.5 * cylinder,
        -0.5 * cylinder * math.cos(angle),
        -0.5 * cylinder * math.sin(angle),
    )


def power_vector_to_prescription(m_dpt: float, j0: float, j45: float) -> tuple[float, float, float]:
    """Minus-cylinder ``(sphere, cylinder, axis_deg)`` of a power vector; axis in (0, 180]."""
    j = math.hypot(j0, j45)
    cylinder = -2.0 * j
    sphere = m_dpt + j
    axis = math.degrees(0.5 * math.atan2(j45, j0)) % 180.0 if j > 0.0 else 180.0
    return sphere, cylinder, (axis if axis > 0.0 else 180.0)


def move_meridians(
    sphere: float, cylinder: float, axis_deg: float, vertex_m: float, *, toward_cornea: bool
) -> tuple[float, float, float]:
    """Move a sphero-cylinder along the axis by ``vertex_m`` meridian by meridian."""
    if vertex_m == 0.0:
        return sphere, cylinder, axis_deg
    # F_c = F_s / (1 - d F_s) moves a lens toward the eye; F_s = F_c / (1 + d F_c) back
    sign = 1.0 if toward_cornea else -1.0
    out = []
    for power in (sphere, sphere + cylinder):
        denominator = 1.0 - sign * vertex_m * power
        if denominator <= 0.0:
            raise ValueError(
                f"a meridian of {power:+.2f} D at vertex distance {vertex_m * 1e3:g} mm has no "
                "finite equivalent (its focal point lies at the other plane)"
            )
        out.append(power / denominator)
    return out[0], out[1] - out[0], axis_deg
