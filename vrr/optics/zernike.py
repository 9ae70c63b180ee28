"""Zernike polynomials in the OSA/ANSI Z80.28 convention.

Conventions
-----------
* Single index ``j`` from 0: ``j = (n (n + 2) + m) / 2`` (ANSI Z80.28, Thibos et al. 2002).
  Noll's index (from 1) is offered for reading other software's files only.
* Unit-RMS normalisation over the unit disk, so a coefficient is the RMS contribution of its
  mode: ``Z_n^m = N_n^m R_n^|m|(rho) cos(m theta)`` for ``m >= 0`` and
  ``-N_n^m R_n^|m|(rho) sin(m theta)`` for ``m < 0`` (that is, ``sin(|m| theta)``), with
  ``N_n^m = sqrt(2 (n + 1) / (1 + delta_m0))``.
* ``theta`` is measured counter-clockwise from +x in the pupil frame (see
  :mod:`vrr.optics.wavefront` for which way x points).

Numerics
--------
The radial polynomial is evaluated through the Jacobi form
``R_n^m(rho) = rho^m P_k^(0, m)(2 rho^2 - 1)``, ``k = (n - m) / 2``, with the three-term
recurrence of the Jacobi polynomials. This is stable to high order (n = 50 and beyond), unlike the
explicit factorial sum, which cancels catastrophically (about 1e-2 absolute error at n = 40 in
float64).

Gradients use the complex form ``rho^m e^{i m theta} = (x + i y)^m``:
``Z = N Re|Im[(x + i y)^m] Q(s)``, ``s = x^2 + y^2``, ``Q(s) = P_k^(0, m)(2 s - 1)``, so
``dZ/dx = N Re|Im[m (x + i y)^(m-1) Q + (x + i y)^m 2 x Q'(s)]`` and likewise for y: a polynomial,
with no 1/rho singularity and exact at the origin.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from vrr.checks import integer

__all__ = [
    "ansi_to_nm",
    "nm_to_ansi",
    "noll_to_nm",
    "num_terms",
    "radial",
    "zernike",
    "zernike_xy",
    "gradient",
    "normalisation",
]


def _check_int(value: object, name: str) -> int:
    return integer(value, name)


def _check_nm(n: object, m: object) -> tuple[int, int]:
    n = _check_int(n, "n")
    m = _check_int(m, "m")
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    if abs(m) > n or (n - m) % 2:
        raise ValueError(
            f"(n, m) = ({n}, {m}) is not a Zernike mode: need |m| <= n and n - m even"
        )
    return n, m


def ansi_to_nm(j: int) -> tuple[int, int]:
    """OSA/ANSI single index ``j`` (from 0) to radial order ``n`` and azimuthal frequency ``m``.

    Examples
    --------
    >>> ansi_to_nm(4)
    (2, 0)
    >>> ansi_to_nm(7)
    (3, -1)
    """
    j = _check_int(j, "j")
    if j < 0:
        raise ValueError(f"ANSI index j must be >= 0, got {j}")
    n = int(math.ceil((-3.0 + math.sqrt(9.0 + 8.0 * j)) / 2.0))
    # guard the float sqrt at exact triangular numbers
    while n * (n + 3) // 2 < j:
        n += 1
    while n > 0 and (n - 1) * (n + 2) // 2 >= j:
        n -= 1
    m = 2 * j - n * (n + 2)
    return n, m


def nm_to_ansi(n: int, m: int) -> int:
    """Radial order ``n`` and azimuthal frequency ``m`` to the OSA/ANSI index ``j`` (from 0)."""
    n, m = _check_nm(n, m)
    return (n * (n + 2) + m) // 2


def noll_to_nm(j: int) -> tuple[int, int]:
    """Noll's index ``j`` (from 1) to ``(n, m)``, with m's sign giving cos (+) or sin (-).

    Noll (1976) orders modes within an order by ``|m|`` and gives even ``j`` the cosine term.
    """
    j = _check_int(j, "j")
    if j < 1:
        raise ValueError(f"Noll index j must be >= 1, got {j}")
    n = 0
    while (n + 1) * (n + 2) // 2 < j:
        n += 1
    first = n * (n + 1) // 2 + 1  # Noll index of the first mode of order n
    # modes of order n in Noll order: |m| ascending (n % 2 first), each |m| > 0 taking two slots
    abs_ms = [m for m in range(n % 2, n + 1, 2) for _ in range(1 if m == 0 else 2)]
    abs_m = abs_ms[j - first]
    if abs_m == 0:
        return n, 0
    return n, (abs_m if j % 2 == 0 else -abs_m)


def num_terms(max_order: int) -> int:
    """Number of Zernike modes with ``n <= max_order``: ``(N + 1)(N + 2) / 2``."""
    max_order = _check_int(max_order, "max_order")
    if max_order < 0:
        raise ValueError(f"max_order must be >= 0, got {max_order}")
    return (max_order + 1) * (max_order + 2) // 2


def normalisation(n: int, m: int) -> float:
    """Unit-RMS normalisation ``N_n^m = sqrt(2 (n + 1) / (1 + delta_m0))``."""
    n, m = _check_nm(n, m)
    return math.sqrt((2.0 if m else 1.0) * (n + 1))


def _jacobi(k: int, alpha: int, beta: int, x: np.ndarray) -> np.ndarray:
    """Jacobi polynomial ``P_k^(alpha, beta)(x)`` by its three-term recurrence (DLMF 18.9.1)."""
    if k < 0:
        return np.zeros_like(x)
    p_prev = np.ones_like(x)
    if k == 0:
        return p_prev
    ab = alpha + beta
    p = (alpha + 1) + (ab + 2) * (x - 1.0) / 2.0
    for i in range(2, k + 1):
        c = 2 * i + ab
        a1 = 2 * i * (i + ab) * (c - 2)
        a2 = (c - 1) * (alpha * alpha - beta * beta)
        a3 = (c - 1) * c * (c - 2)
        a4 = 2 * (i + alpha - 1) * (i + beta - 1) * c
        p_prev, p = p, ((a2 + a3 * x) * p - a4 * p_prev) / a1
    return p


def radial(n: int, m: int, rho: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Radial polynomial ``R_n^|m|(rho)`` (not normalised; ``R(1) = 1``)."""
    n, m = _check_nm(n, m)
    m = abs(m)
    (rho,) = _coordinates(rho, names=("rho",))
    return rho**m * _jacobi((n - m) // 2, 0, m, 2.0 * rho * rho - 1.0)


def zernike(
    n: int, m: int, rho: npt.ArrayLike, theta: npt.ArrayLike
) -> npt.NDArray[np.float64]:
    """Unit-RMS Zernike polynomial ``Z_n^m(rho, theta)`` in the OSA/ANSI convention.

    Parameters
    ----------
    n, m : int
        Radial order and signed azimuthal frequency (cos for ``m >= 0``, sin for ``m < 0``).
    rho : array_like
        Normalised radius (1 at the pupil edge). Values beyond 1 evaluate the polynomial.
    theta : array_like
        Azimuth in radians, counter-clockwise from +x. Broadcast against ``rho``.

    Returns
    -------
    ndarray of float64
        ``Z_n^m`` with ``mean(Z^2) = 1`` over the unit disk (for ``n > 0``).
    """
    n, m = _check_nm(n, m)
    rho, theta = _coordinates(rho, theta, names=("rho", "theta"))
    angular = np.cos(m * theta) if m >= 0 else np.sin(-m * theta)
    return normalisation(n, m) * radial(n, m, rho) * angular


def _coordinates(*arrays: npt.ArrayLike, names: tuple[str, ...]) -> list[np.ndarray]:
    """Broadcast float64 coordinate arrays; refuse NaN/inf so no NaN can come out."""
    out = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in arrays))
    for array, name in zip(out, names, strict=True):
        if not np.all(np.isfinite(array)):
            raise ValueError(f"{name} must be finite (no NaN or inf)")
    return out


def _complex_power(x: np.ndarray, y: np.ndarray, power: int) -> np.ndarray:
    if power < 0:
        return np.zeros(x.shape, dtype=np.complex128)
    z = x + 1j * y
    return z**power if power else np.ones(x.shape, dtype=np.complex128)


def _pick(values: np.ndarray, m: int) -> np.ndarray:
    return values.real if m >= 0 else values.imag


def zernike_xy(n: int, m: int, x: npt.ArrayLike, y: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """``Z_n^m`` at unit-disk Cartesian coordinates ``(x, y)`` (broadcast)."""
    n, m = _check_nm(n, m)
    x, y = _coordinates(x, y, names=("x", "y"))
    am = abs(m)
    q = _jacobi((n - am) // 2, 0, am, 2.0 * (x * x + y * y) - 1.0)
    return normalisation(n, m) * _pick(_complex_power(x, y, am), m) * q


def gradient(
    n: int, m: int, x: npt.ArrayLike, y: npt.ArrayLike
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Analytic gradient ``(dZ/dx, dZ/dy)`` of ``Z_n^m`` on unit-disk Cartesian coordinates.

    Computed as a polynomial (see the module notes), so it is exact at the origin and has no
    ``1/rho`` singularity. Divide by the pupil radius to get slopes per unit length.
    """
    n, m = _check_nm(n, m)
    x, y = _coordinates(x, y, names=("x", "y"))
    am = abs(m)
    k = (n - am) // 2
    t = 2.0 * (x * x + y * y) - 1.0
    q = _jacobi(k, 0, am, t)
    # dQ/ds = 2 dP/dt, and dP_k^(a,b)/dt = (k + a + b + 1)/2 P_{k-1}^(a+1, b+1)  (DLMF 18.9.15)
    dq_ds = (k + am + 1) * _jacobi(k - 1, 1, am + 1, t)
    zm = _complex_power(x, y, am)
    dzm = am * _complex_power(x, y, am - 1)
    common = zm * dq_ds * 2.0
    norm = normalisation(n, m)
    gx = norm * _pick(dzm * q + common * x, m)
    gy = norm * _pick(1j * dzm * q + common * y, m)
    return gx, gy
