"""Hartmann-Shack slope fitting: lenslet averages, round trips, refusals, the fit report."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vrr.optics import zernike as zk
from vrr.optics.wavefront import Wavefront
from vrr.shack_hartmann import MAX_CONDITION, fit_slopes, lenslet_grid, slope_matrix

PUPIL_MM = 6.0
PITCH_MM = 0.4
ORDER = 6

#: Two exact quadratures of the same polynomial integral agree to round-off: values are
#: O(1e-3 rad) and sums run over a few dozen terms, so 1e-12 relative is far above float64
#: round-off (1e-16) and far below any modelling error (1e-4 relative for point vs average).
QUADRATURE_RTOL = 1e-12
#: Noise-free round trip: the issue asks for ~1e-6 µm; the linear solve of a well-conditioned
#: (cond ~ 2) system loses only a few digits, so 1e-9 µm still leaves a wide margin.
ROUND_TRIP_TOL_UM = 1e-9


def random_wavefront(rng: np.random.Generator, order: int = ORDER) -> Wavefront:
    """A 6th-order wavefront with eye-like coefficients (0.1 µm scale, falling with order)."""
    n = np.array([zk.ansi_to_nm(j)[0] for j in range(zk.num_terms(order))])
    coefficients = rng.normal(0.0, 0.2, n.size) / np.maximum(n, 1)
    coefficients[0] = 0.0
    return Wavefront(coefficients, PUPIL_MM)


def averaged_slopes_by_area(wavefront: Wavefront, x_mm, y_mm, pitch_mm):
    """Lenslet-averaged slopes by a 2-D Gauss-Legendre area rule over the analytic gradient
    (independent of the boundary-integral code; exact for a degree <= 2k-1 polynomial)."""
    nodes, weights = np.polynomial.legendre.leggauss(wavefront.max_order // 2 + 2)
    u = 0.5 * pitch_mm * nodes
    w = np.outer(weights, weights) / 4.0  # weights average over [-1, 1]^2
    sx = np.empty(len(x_mm))
    sy = np.empty(len(x_mm))
    for i, (x0, y0) in enumerate(zip(x_mm, y_mm, strict=True)):
        gx, gy = wavefront.slopes(x0 + u[None, :], y0 + u[:, None])
        sx[i], sy[i] = np.sum(w * gx), np.sum(w * gy)
    return sx, sy


@pytest.fixture
def grid():
    return lenslet_grid(PUPIL_MM, PITCH_MM)


class TestSlopeMatrix:
    def test_grid_is_the_lenslets_fully_inside_the_pupil(self, grid):
        x, y = grid
        corner = np.hypot(np.abs(x) + PITCH_MM / 2, np.abs(y) + PITCH_MM / 2)
        assert np.all(corner <= PUPIL_MM / 2)
        # the next ring out would cross the edge: every lenslet of a centred 0.4 mm grid with
        # its square inside a 3 mm radius, counted by brute force
        k = np.arange(-10, 11) * PITCH_MM
        gx, gy = np.meshgrid(k, k)
        expected = np.count_nonzero(
            np.hypot(np.abs(gx) + PITCH_MM / 2, np.abs(gy) + PITCH_MM / 2) <= PUPIL_MM / 2
        )
        assert x.size == expected

    def test_green_theorem_average_matches_area_quadrature(self, grid, rng):
        x, y = grid
        wavefront = random_wavefront(rng)
        matrix = slope_matrix(x, y, pupil_diameter_mm=PUPIL_MM, max_order=ORDER,
                              lenslet_pitch_mm=PITCH_MM)
        s = matrix @ wavefront.coefficients_um
        sx, sy = averaged_slopes_by_area(wavefront, x, y, PITCH_MM)
        scale = np.abs(np.concatenate([sx, sy])).max()
        np.testing.assert_allclose(s[: x.size], sx, rtol=0, atol=QUADRATURE_RTOL * scale)
        np.testing.assert_allclose(s[x.size :], sy, rtol=0, atol=QUADRATURE_RTOL * scale)

    def test_average_of_coma_gradient_is_the_analytic_square_mean(self):
        # Z_3^1 = sqrt(8) (3 (x^2 + y^2) x - 2 x) on the unit disk, so dZ/dx = sqrt(8) (9x^2 +
        # 3y^2 - 2), whose mean over a square of half-width h is sqrt(8) (9x0^2 + 3y0^2 - 2
        # + 4h^2) (the mean of x^2 is x0^2 + h^2 / 3). dZ/dy = 6 sqrt(8) x y averages to its
        # centre value.
        x0, y0, pitch = np.array([0.7, -1.3]), np.array([-0.2, 1.9]), 0.5
        radius, h = PUPIL_MM / 2, 0.5 * 0.5 / (PUPIL_MM / 2)
        matrix = slope_matrix(x0, y0, pupil_diameter_mm=PUPIL_MM, max_order=3,
                              lenslet_pitch_mm=pitch)
        u, v = x0 / radius, y0 / radius
        scale = 1e-3 / radius
        j = zk.nm_to_ansi(3, 1)
        np.testing.assert_allclose(
            matrix[:2, j], math.sqrt(8) * (9 * u**2 + 3 * v**2 - 2 + 4 * h**2) * scale,
            rtol=QUADRATURE_RTOL,
        )
        np.testing.assert_allclose(matrix[2:, j], 6 * math.sqrt(8) * u * v * scale,
                                   rtol=QUADRATURE_RTOL)

    def test_point_model_is_the_wavefront_gradient(self, grid, rng):
        x, y = grid
        wavefront = random_wavefront(rng)
        matrix = slope_matrix(x, y, pupil_diameter_mm=PUPIL_MM, max_order=ORDER)
        s = matrix @ wavefront.coefficients_um
        sx, sy = wavefront.slopes(x, y)
        np.testing.assert_allclose(np.concatenate([sx, sy]), s, rtol=QUADRATURE_RTOL, atol=1e-18)


class TestRoundTrip:
    def test_recovers_every_coefficient_from_averaged_slopes(self, grid, rng):
        x, y = grid
        truth = random_wavefront(rng)
        sx, sy = averaged_slopes_by_area(truth, x, y, PITCH_MM)
        fitted, report = fit_slopes(x, y, sx, sy, pupil_diameter_mm=PUPIL_MM, max_order=ORDER,
                                    lenslet_pitch_mm=PITCH_MM, return_report=True)
        np.testing.assert_allclose(fitted.coefficients_um, truth.coefficients_um, rtol=0,
                                   atol=ROUND_TRIP_TOL_UM)
        assert report.n_lenslets == x.size and report.n_missing == 0 and report.n_partial == 0
        assert report.n_modes == zk.num_terms(ORDER) - 1
        assert fitted.pupil_diameter_mm == PUPIL_MM

    def test_point_model_is_biased_on_averaged_slopes(self, grid, rng):
        # the averaging matters: ignoring it misreads 6th-order data by ~1e-3 µm or more (a
        # 0.4 mm lenslet averages the curvature of high orders), a million times the
        # noise-free tolerance, and a tenth of the 0.01 µm image budget
        x, y = grid
        truth = random_wavefront(rng)
        sx, sy = averaged_slopes_by_area(truth, x, y, PITCH_MM)
        point = fit_slopes(x, y, sx, sy, pupil_diameter_mm=PUPIL_MM, max_order=ORDER)
        assert np.abs(point.coefficients_um - truth.coefficients_um).max() > 1e-3

    def test_twenty_percent_missing_still_fits(self, grid, rng):
        x, y = grid
        truth = random_wavefront(rng)
        sx, sy = averaged_slopes_by_area(truth, x, y, PITCH_MM)
        keep = np.ones(x.size, dtype=bool)
        keep[rng.choice(x.size, round(0.2 * x.size), replace=False)] = False
        fitted, report = fit_slopes(x[keep], y[keep], sx[keep], sy[keep],
                                    pupil_diameter_mm=PUPIL_MM, lenslet_pitch_mm=PITCH_MM,
                                    n_missing=int(np.count_nonzero(~keep)), return_report=True)
        np.testing.assert_allclose(fitted.coefficients_um, truth.coefficients_um, rtol=0,
                                   atol=ROUND_TRIP_TOL_UM)
        assert report.n_missing == x.size - report.n_lenslets == round(0.2 * x.size)
        assert report.condition_number < MAX_CONDITION

    def test_zero_weight_lenslet_is_ignored(self, grid, rng):
        x, y = grid
        truth = random_wavefront(rng)
        sx, sy = averaged_slopes_by_area(truth, x, y, PITCH_MM)
        sx[0] += 1.0  # a wild outlier
        weights = np.ones(x.size)
        weights[0] = 0.0
        fitted = fit_slopes(x, y, sx, sy, pupil_diameter_mm=PUPIL_MM, lenslet_pitch_mm=PITCH_MM,
                            weights=weights)
        np.testing.assert_allclose(fitted.coefficients_um, truth.coefficients_um, rtol=0,
                                   atol=ROUND_TRIP_TOL_UM)


class TestReport:
    def test_condition_number_matches_numpy(self, grid):
        # independent: the column-normalised point-gradient design built from Wavefront.slopes
        x, y = grid
        columns = []
        for j in range(1, zk.num_terms(ORDER)):
            e = np.zeros(j + 1)
            e[j] = 1.0
            columns.append(np.concatenate(Wavefront(e, PUPIL_MM).slopes(x, y)))
        design = np.array(columns).T
        expected = np.linalg.cond(design / np.linalg.norm(design, axis=0))
        _, report = fit_slopes(x, y, 0 * x, 0 * y, pupil_diameter_mm=PUPIL_MM, return_report=True)
        assert report.condition_number == pytest.approx(expected, rel=1e-9)
        assert 1.0 <= report.condition_number < 10.0  # a well-sampled pupil (see MAX_CONDITION)

    def test_residual_measures_slope_noise(self, grid, rng):
        # white slope noise of sigma leaves a residual of sigma sqrt(1 - modes / equations)
        x, y = grid
        truth = random_wavefront(rng)
        sx, sy = averaged_slopes_by_area(truth, x, y, PITCH_MM)
        sigma = 1e-5
        noisy_x = sx + rng.normal(0, sigma, x.size)
        noisy_y = sy + rng.normal(0, sigma, x.size)
        _, report = fit_slopes(x, y, noisy_x, noisy_y, pupil_diameter_mm=PUPIL_MM,
                               lenslet_pitch_mm=PITCH_MM, return_report=True)
        expected = sigma * math.sqrt(1 - report.n_modes / (2 * x.size))
        # 290 residuals: the sample RMS has a relative spread of 1/sqrt(2 * 263) ~ 4.4 %,
        # so 15 % is over 3 standard deviations
        assert report.residual_rms_rad == pytest.approx(expected, rel=0.15)
        assert report.residual_rms_um == pytest.approx(report.residual_rms_rad * PITCH_MM * 1e3)
        assert "condition number" in str(report)


class TestRefusals:
    def test_too_many_modes_for_the_lenslets(self):
        x, y = lenslet_grid(PUPIL_MM, 1.2)  # a 3 x 3 array: 9 lenslets, 18 equations
        with pytest.raises(ValueError, match=r"27 modes but 9 lenslets give only 18 slope"):
            fit_slopes(x, y, 0 * x, 0 * y, pupil_diameter_mm=PUPIL_MM, max_order=6,
                       lenslet_pitch_mm=1.2)

    def test_rank_deficient_design(self, grid):
        # 290 equations for 119 modes, but 0.4 mm lenslets cannot tell order-14 modes apart
        x, y = grid
        with pytest.raises(ValueError, match="rank-deficient"):
            fit_slopes(x, y, 0 * x, 0 * y, pupil_diameter_mm=PUPIL_MM, max_order=14,
                       lenslet_pitch_mm=PITCH_MM)

    def test_ill_conditioned_design(self, grid):
        # lenslets on one side of the pupil only: 5th order extrapolates across the other side
        x, y = grid
        side = x > 0.5
        with pytest.raises(ValueError, match=r"ill-conditioned .*condition number .* > 1000"):
            fit_slopes(x[side], y[side], 0 * x[side], 0 * y[side], pupil_diameter_mm=PUPIL_MM,
                       max_order=5, lenslet_pitch_mm=PITCH_MM)

    def test_bad_inputs(self, grid):
        x, y = grid
        kw = dict(pupil_diameter_mm=PUPIL_MM)
        with pytest.raises(ValueError, match="same length"):
            fit_slopes(x, y[:-1], 0 * x, 0 * x, **kw)
        with pytest.raises(ValueError, match="outside the 6 mm pupil"):
            fit_slopes(x + 1.0, y, 0 * x, 0 * x, **kw)
        with pytest.raises(ValueError, match=r"slope_x\[3\] must be finite"):
            bad = 0 * x
            bad[3] = np.nan
            fit_slopes(x, y, bad, 0 * x, **kw)
        with pytest.raises(ValueError, match="weights must be >= 0"):
            fit_slopes(x, y, 0 * x, 0 * x, weights=-np.ones(x.size), **kw)
        with pytest.raises(ValueError, match=r"max_order must be an integer in \[1, 60\]"):
            fit_slopes(x, y, 0 * x, 0 * x, max_order=0, **kw)
        with pytest.raises(ValueError, match="pupil_diameter_mm must be"):
            fit_slopes(x, y, 0 * x, 0 * x, pupil_diameter_mm=-6)
