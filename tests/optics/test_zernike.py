"""Zernike polynomials: indexing, orthonormality, exact high-order values, gradients."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from vrr.optics import zernike as zk
from vrr.optics.pupil import disk_quadrature

# Exact quadrature reproduces inner products to round-off; 1e-12 leaves room for ~1e3 terms.
ORTHONORMALITY_TOL = 1e-12
# The requirement for n >= 40 against exact rational arithmetic.
HIGH_ORDER_TOL = 1e-10
# Central differences of a smooth polynomial with h = 1e-6: truncation ~h^2 * Z''' ~ 1e-9,
# round-off ~eps * Z / h ~ 1e-9 for the orders tested.
FINITE_DIFFERENCE_TOL = 1e-6


def test_ansi_table():
    expected = [(0, 0), (1, -1), (1, 1), (2, -2), (2, 0), (2, 2), (3, -3), (3, -1), (3, 1), (3, 3)]
    assert [zk.ansi_to_nm(j) for j in range(10)] == expected
    assert zk.ansi_to_nm(12) == (4, 0) and zk.ansi_to_nm(24) == (6, 0)


def test_ansi_round_trip_is_a_bijection():
    seen = set()
    for j in range(5000):
        n, m = zk.ansi_to_nm(j)
        assert zk.nm_to_ansi(n, m) == j
        seen.add((n, m))
    assert len(seen) == 5000


def test_noll_table():
    # Noll (1976) Table 1: j -> (n, m) with even j cosine, odd j sine
    expected = {1: (0, 0), 2: (1, 1), 3: (1, -1), 4: (2, 0), 5: (2, -2), 6: (2, 2), 7: (3, -1),
                8: (3, 1), 9: (3, -3), 10: (3, 3), 11: (4, 0), 12: (4, 2), 13: (4, -2),
                14: (4, 4), 15: (4, -4), 22: (6, 0)}
    for j, nm in expected.items():
        assert zk.noll_to_nm(j) == nm


@pytest.mark.parametrize("bad", [(-1, 1), (2, 1), (3, 5), (2.0, 0)])
def test_invalid_modes_rejected(bad):
    with pytest.raises(ValueError, match="n|m"):
        zk.nm_to_ansi(*bad)


@pytest.mark.parametrize("j", [-1, 1.5, True])
def test_invalid_index_rejected(j):
    with pytest.raises(ValueError, match="j"):
        zk.ansi_to_nm(j)


def test_orthonormal_over_the_disk():
    order = 10
    xs, ys, ws = disk_quadrature(order)
    basis = np.array([zk.zernike_xy(*zk.ansi_to_nm(j), xs, ys) for j in range(zk.num_terms(order))])
    gram = (basis * ws) @ basis.T
    assert np.abs(gram - np.eye(len(basis))).max() < ORTHONORMALITY_TOL


def test_orthonormal_on_an_independent_polar_grid():
    # midpoint rule in rho and theta, independent of disk_quadrature
    rho = (np.arange(2000) + 0.5) / 2000
    theta = (np.arange(256) + 0.5) * 2 * np.pi / 256
    r, t = np.meshgrid(rho, theta, indexing="ij")
    weight = r / np.sum(r)
    pairs = [((4, 2), (4, 2)), ((4, 2), (6, 2)), ((5, -3), (5, -3)), ((3, 1), (3, -1))]
    for (n1, m1), (n2, m2) in pairs:
        value = np.sum(weight * zk.zernike(n1, m1, r, t) * zk.zernike(n2, m2, r, t))
        assert value == pytest.approx(1.0 if (n1, m1) == (n2, m2) else 0.0, abs=1e-5)


def _radial_exact(n: int, m: int, rho: Fraction) -> Fraction:
    """Exact rational factorial sum for R_n^m (the form that fails in floating point)."""
    m = abs(m)
    total = Fraction(0)
    for s in range((n - m) // 2 + 1):
        coefficient = (-1) ** s * math.factorial(n - s) // (
            math.factorial(s) * math.factorial((n + m) // 2 - s) * math.factorial((n - m) // 2 - s)
        )
        total += coefficient * rho ** (n - 2 * s)
    return total


@pytest.mark.parametrize(
    "n, m", [(40, 0), (40, 2), (41, 7), (44, -4), (50, 0), (50, 10), (51, 1), (60, 0)])
def test_high_order_against_exact_rationals(n, m):
    rhos = [Fraction(k, 37) for k in range(0, 38, 3)] + [Fraction(999, 1000), Fraction(1)]
    exact = np.array([float(_radial_exact(n, m, r)) for r in rhos])
    values = zk.radial(n, m, np.array([float(r) for r in rhos]))
    assert np.abs(values - exact).max() < HIGH_ORDER_TOL


def test_radial_is_one_at_the_edge():
    for n in range(0, 40):
        for m in range(-n, n + 1, 2):
            assert zk.radial(n, m, 1.0) == pytest.approx(1.0, abs=1e-12)


def test_known_low_order_forms():
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-0.7, 0.7, (2, 50))
    r2 = x * x + y * y
    assert np.allclose(zk.zernike_xy(2, 0, x, y), math.sqrt(3) * (2 * r2 - 1))
    assert np.allclose(zk.zernike_xy(2, 2, x, y), math.sqrt(6) * (x * x - y * y))
    assert np.allclose(zk.zernike_xy(2, -2, x, y), math.sqrt(6) * 2 * x * y)
    assert np.allclose(zk.zernike_xy(3, -1, x, y), math.sqrt(8) * (3 * r2 - 2) * y)
    assert np.allclose(zk.zernike_xy(4, 0, x, y), math.sqrt(5) * (6 * r2 * r2 - 6 * r2 + 1))


@pytest.mark.parametrize(
    "n, m", [(1, 1), (2, -2), (3, -1), (4, 2), (5, -5), (6, 0), (8, 4), (11, -3), (20, 2)])
def test_gradient_matches_finite_differences(n, m, rng):
    x, y = rng.uniform(-0.7, 0.7, (2, 40))
    h = 1e-6
    gx, gy = zk.gradient(n, m, x, y)
    fx = (zk.zernike_xy(n, m, x + h, y) - zk.zernike_xy(n, m, x - h, y)) / (2 * h)
    fy = (zk.zernike_xy(n, m, x, y + h) - zk.zernike_xy(n, m, x, y - h)) / (2 * h)
    scale = max(1.0, np.abs(fx).max(), np.abs(fy).max())
    assert np.abs(gx - fx).max() < FINITE_DIFFERENCE_TOL * scale
    assert np.abs(gy - fy).max() < FINITE_DIFFERENCE_TOL * scale


def test_gradient_exact_at_the_origin():
    for n in range(0, 16):
        for m in range(-n, n + 1, 2):
            gx, gy = zk.gradient(n, m, 0.0, 0.0)
            assert np.isfinite(gx) and np.isfinite(gy)
            if abs(m) != 1:
                assert gx == 0.0 and gy == 0.0
            else:
                # R_n^1(rho) = rho P_k^(0,1)(2 rho^2 - 1) and P_k^(0,1)(-1) = (-1)^k (k + 1)
                k = (n - 1) // 2
                slope = zk.normalisation(n, m) * (-1) ** k * (k + 1)
                expected = (slope, 0.0) if m == 1 else (0.0, slope)
                assert (float(gx), float(gy)) == pytest.approx(expected, abs=1e-12)
