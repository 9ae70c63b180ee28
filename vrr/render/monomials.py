"""The ray-traced eye's slope field as monomials, in plain numpy (no Mitsuba here).

:func:`slope_monomials` turns a wavefront's slope field into monomial coefficients so the
sensor (:mod:`vrr.render.eye_sensor`) can evaluate ``∇W`` with a few fused multiply-adds per
ray (Horner's rule); :func:`eval_monomials` is the numpy reference of that evaluation.
"""

from __future__ import annotations

import warnings

import numpy as np
import numpy.typing as npt

from vrr.optics.pupil import disk_quadrature
from vrr.optics.wavefront import Wavefront

__all__ = ["slope_monomials", "eval_monomials"]

#: Largest relative misfit of the monomial form accepted silently. The fit is exact algebra
#: (a polynomial of degree n - 1 fitted by a complete monomial basis at >= as many points), so
#: anything above round-off means the monomial basis has become ill-conditioned (very high order).
FIT_RTOL = 1e-9


def slope_monomials(
    wavefront: Wavefront,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Monomial coefficients of ``∂W/∂x`` and ``∂W/∂y`` (radians) in unit-pupil coordinates.

    Returns arrays ``a[p, q]`` with ``∂W/∂x (x_mm, y_mm) = Σ a[p, q] ξ^p η^q``,
    ``ξ = x_mm / R``, ``η = y_mm / R`` (``R`` the pupil radius, mm), for ``p + q <= n - 1``.
    Shape ``(n, n)`` with ``n`` the wavefront's order (``(1, 1)`` zeros for a flat wavefront).

    Notes
    -----
    Least squares on :func:`~vrr.optics.pupil.disk_quadrature` points of the exact slopes
    (:meth:`Wavefront.slopes`); the data are a polynomial in the basis, so the fit is exact to
    round-off (checked against :data:`FIT_RTOL`, with a warning if exceeded).
    """
    order = max(wavefront.max_order, 1)
    xs, ys, _ = disk_quadrature(order)
    radius = wavefront.pupil_radius_mm
    gx, gy = wavefront.slopes(xs * radius, ys * radius)
    terms = [(p, q) for p in range(order) for q in range(order - p)]
    design = np.stack([xs**p * ys**q for p, q in terms], axis=1)
    out = []
    for g in (gx, gy):
        solution, *_ = np.linalg.lstsq(design, g, rcond=None)
        scale = max(float(np.max(np.abs(g))), 1e-300)
        misfit = float(np.max(np.abs(design @ solution - g))) / scale
        if misfit > FIT_RTOL and np.max(np.abs(g)) > 0.0:
            warnings.warn(
                f"monomial form of the wavefront slopes misfits by {misfit:.1e} (relative) at "
                f"order {order}; the ray-traced eye is approximate",
                RuntimeWarning,
                stacklevel=2,
            )
        coefficients = np.zeros((order, order), dtype=np.float64)
        for (p, q), value in zip(terms, solution, strict=True):
            coefficients[p, q] = value
        out.append(coefficients)
    return out[0], out[1]


def eval_monomials(
    coefficients: npt.NDArray[np.float64], xi: npt.ArrayLike, eta: npt.ArrayLike
) -> npt.NDArray[np.float64]:
    """``Σ a[p, q] ξ^p η^q`` by nested Horner (numpy reference of the sensor's evaluation)."""
    xi = np.asarray(xi, dtype=np.float64)
    eta = np.asarray(eta, dtype=np.float64)
    total = np.zeros(np.broadcast(xi, eta).shape)
    for q in range(coefficients.shape[1] - 1, -1, -1):
        inner = np.zeros_like(total)
        for p in range(coefficients.shape[0] - 1, -1, -1):
            inner = inner * xi + coefficients[p, q]
        total = total * eta + inner
    return total
