"""Fast exact evaluation of a wavefront on tensor grids, for the PSF engine.

:meth:`Wavefront.opd_um` and :meth:`Wavefront.slopes` sum the Zernike modes one by one, which
costs about 2 s per million points for a 6th-order eye and ten times that at order 20. The PSF
engine needs ``W`` on pupil grids of up to ~3000² samples and slopes at ≥ 10⁶ ray positions, so
it re-expresses the same polynomial in a tensor Chebyshev basis once:

    W(x, y) = Σ_pq C_pq T_p(y / R) T_q(x / R),   p, q ≤ N (the wavefront's radial order).

A Zernike polynomial of order ``N`` is a polynomial of total degree ``N`` in (x, y), so it is
exactly representable with per-axis degree ``N``. ``C`` is found by interpolation at the
(N + 1)² tensor Chebyshev nodes on [-1, 1]² (well conditioned; the nodes outside the disk
merely evaluate the same polynomial there), using the foundation's own Zernike polynomials;
as ``C`` is linear in the coefficients, each mode is interpolated once per degree and a
wavefront's ``C`` is their weighted sum (a set's wavelengths and planes each differ in their
defocus, so each is a new wavefront). On a
tensor grid the evaluation is two small matrix products, ``T_y C T_x^T``; slopes use the
Chebyshev derivative of ``C``. The result equals the foundation's to round-off (tested).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import numpy.typing as npt
from numpy.polynomial import chebyshev as cheb

from vrr.optics import zernike as zk
from vrr.optics.wavefront import Wavefront

__all__ = ["TensorPolynomial", "tensor_polynomial", "outer_sum"]


class TensorPolynomial:
    """A wavefront ``W`` (µm) as a tensor Chebyshev series over the pupil square.

    Parameters
    ----------
    wavefront : Wavefront
        Evaluated over its own pupil (radius ``R`` mm).
    """

    def __init__(self, wavefront: Wavefront) -> None:
        self.radius_mm = wavefront.pupil_radius_mm
        degree = max(wavefront.max_order, 2)
        # C is linear in the Zernike coefficients, and each mode's C depends only on the degree
        # (the nodes are on the unit square): a weighted sum of the modes' (memoised) tensors
        weights = wavefront.coefficients_um
        coeffs = np.tensordot(weights, _mode_tensors(degree)[: weights.size], axes=1)
        self.degree = degree
        self.coeffs = coeffs  # [p (y degree), q (x degree)]
        self.dx = cheb.chebder(coeffs, axis=1)  # d/d(x/R)
        self.dy = cheb.chebder(coeffs, axis=0)
        for array in (self.coeffs, self.dx, self.dy):
            array.flags.writeable = False
        self._max_slope: dict[int, float] = {}
        self._slopes: dict[int, np.ndarray] = {}

    def _vander(self, u_mm: npt.ArrayLike, degree: int) -> np.ndarray:
        return cheb.chebvander(np.asarray(u_mm, dtype=np.float64) / self.radius_mm, degree)

    def grid(self, x_mm: npt.ArrayLike, y_mm: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``W`` in µm on the tensor grid ``[iy, ix]`` of 1-D coordinates (mm)."""
        tx = self._vander(x_mm, self.degree)
        ty = self._vander(y_mm, self.degree)
        return outer_sum(ty @ self.coeffs, tx)

    def grid_slopes(
        self, x_mm: npt.ArrayLike, y_mm: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """``(∂W/∂x, ∂W/∂y)`` in radians on the tensor grid ``[iy, ix]``."""
        scale = 1e-3 / self.radius_mm  # µm per unit-square coordinate -> rad
        tx = self._vander(x_mm, self.degree)
        ty = self._vander(y_mm, self.degree)
        tx1 = self._vander(x_mm, self.degree - 1)
        ty1 = self._vander(y_mm, self.degree - 1)
        gx = outer_sum(ty @ self.dx, tx1)
        gy = outer_sum(ty1 @ self.dy, tx)
        return gx * scale, gy * scale

    def point_slopes(
        self, x_mm: npt.ArrayLike, y_mm: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """``(∂W/∂x, ∂W/∂y)`` in radians at scattered points (1-D arrays of equal length)."""
        scale = 1e-3 / self.radius_mm
        tx = self._vander(x_mm, self.degree)
        ty = self._vander(y_mm, self.degree)
        tx1 = self._vander(x_mm, self.degree - 1)
        ty1 = self._vander(y_mm, self.degree - 1)
        gx = np.einsum("ip,pq,iq->i", ty, self.dx, tx1)
        gy = np.einsum("ip,pq,iq->i", ty1, self.dy, tx)
        return gx * scale, gy * scale

    def _disk_slopes(self, samples: int) -> np.ndarray:
        """``|∇W|`` (rad) at the points of a ``samples``² grid over the pupil square that lie
        in the disk; memoised (a pure function of the read-only coefficients), as the field
        planning asks for both its quantile and its maximum."""
        if samples not in self._slopes:
            r = self.radius_mm
            u = np.linspace(-r, r, samples)
            gx, gy = self.grid_slopes(u, u)
            inside = (u[None, :] ** 2 + u[:, None] ** 2) <= r * r
            magnitude = np.hypot(gx, gy)[inside]
            magnitude.flags.writeable = False
            self._slopes[samples] = magnitude
        return self._slopes[samples]

    def slope_quantile_rad(self, fraction: float, samples: int = 129) -> float:
        """Radius (rad) of ``|∇W|`` that a ``fraction`` of the (uniformly weighted) pupil stays
        within."""
        return float(np.quantile(self._disk_slopes(samples), fraction))

    def max_slope_rad(self, samples: int = 129) -> float:
        """Largest ``|∇W|`` over the pupil disk (rad), from a grid plus the rim.

        The maximum of a smooth polynomial over the disk lies inside or on the rim; a
        ``samples``² grid plus 4 ``samples`` rim points finds it to well under a pixel for the
        orders an eye has (it only sizes fields and pupil sampling, with margins on top).
        """
        if samples in self._max_slope:  # a pure function of the (read-only) coefficients
            return self._max_slope[samples]
        r = self.radius_mm
        best = float(np.max(self._disk_slopes(samples)))
        theta = np.linspace(0.0, 2.0 * np.pi, 4 * samples, endpoint=False)
        rx, ry = self.point_slopes(r * np.cos(theta), r * np.sin(theta))
        self._max_slope[samples] = max(best, float(np.sqrt(np.max(rx * rx + ry * ry))))
        return self._max_slope[samples]


def outer_sum(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b.T`` for two tall, thin matrices (``(m, k)`` and ``(n, k)``, ``k`` a polynomial's
    degree + 1) by einsum's own loop rather than BLAS.

    The product is an ``m × n`` grid of the pupil (up to ~3000²) from ``k`` ≤ 21 terms, which
    BLAS splits over its threads; on a loaded 2-core machine, with the PSF sets already
    computed in worker threads, those threads stall: the road's cold PSFs spent 8 of 77 s in
    this product (~10 ms per grid, against 0.2-0.4 ms in einsum's loop). Equal to round-off.
    """
    return np.einsum("ip,jp->ij", a, b)


@lru_cache(maxsize=32)
def _mode_tensors(degree: int) -> np.ndarray:
    """``(terms, degree + 1, degree + 1)``: the tensor Chebyshev coefficients of each ANSI
    Zernike mode of order ``<= degree`` (1 µm over the unit pupil), by interpolation at the
    ``(degree + 1)²`` tensor Chebyshev nodes (module notes). Read-only."""
    nodes = np.cos(np.pi * (np.arange(degree + 1) + 0.5) / (degree + 1))
    vander = cheb.chebvander(nodes, degree)
    tensors = np.empty((zk.num_terms(degree), degree + 1, degree + 1))
    for j in range(tensors.shape[0]):
        n, m = zk.ansi_to_nm(j)
        # [iy, ix]
        values = zk.zernike_xy(n, m, *np.broadcast_arrays(nodes[None, :], nodes[:, None]))
        # values = V C V^T  ->  C = V^-1 values V^-T
        c = np.linalg.solve(vander, values)
        tensors[j] = np.linalg.solve(vander, c.T).T
    tensors.flags.writeable = False
    return tensors


@lru_cache(maxsize=256)
def tensor_polynomial(wavefront: Wavefront) -> TensorPolynomial:
    """The :class:`TensorPolynomial` of ``wavefront``, memoised.

    A pure function of the (immutable, hashable) wavefront whose result is read-only, so the
    field planning and the kernel of one PSF, and the planes that share a wavefront, fit it
    once.
    """
    return TensorPolynomial(wavefront)
