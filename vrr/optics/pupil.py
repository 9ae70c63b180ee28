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
