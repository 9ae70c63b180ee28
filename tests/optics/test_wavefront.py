"""Wavefront: validation, evaluation, slopes, prescriptions, rescaling, sign conventions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vrr.optics import zernike as zk
from vrr.optics.pupil import disk_quadrature
from vrr.optics.wavefront import Wavefront, defocus_to_c20_um

SQRT3, SQRT6 = math.sqrt(3.0), math.sqrt(6.0)
# Prescription arithmetic is a handful of float operations: round-off only.
RX_TOL = 1e-10
# The issue's requirement for rescaling vs the least-squares refit.
RESCALE_TOL = 1e-8


def random_wavefront(rng, order=6, pupil=6.0, scale=0.3):
    return Wavefront(rng.normal(0.0, scale, zk.num_terms(order)), pupil)


class TestValidation:
    @pytest.mark.parametrize("pupil", [0.0, -1.0, math.nan, math.inf, "6"])
    def test_bad_pupil(self, pupil):
        with pytest.raises(ValueError, match="pupil_diameter_mm"):
            Wavefront({4: 0.1}, pupil)

    def test_bad_wavelength(self):
        with pytest.raises(ValueError, match="wavelength_nm"):
            Wavefront({4: 0.1}, 6.0, wavelength_nm=-555)

    def test_non_finite_coefficient(self):
        with pytest.raises(ValueError, match=r"coefficients_um\[4\]"):
            Wavefront({4: math.nan}, 6.0)
        with pytest.raises(ValueError, match=r"coefficients_um\[2\]"):
            Wavefront([0, 0, math.inf], 6.0)

    @pytest.mark.parametrize("key", [-1, "x", 2.5])
    def test_bad_index(self, key):
        with pytest.raises(ValueError, match="ANSI"):
            Wavefront({key: 0.1}, 6.0)

    def test_mapping_and_sequence_agree_and_are_read_only(self):
        a = Wavefront({4: 0.5, 12: 0.1}, 6.0)
        b = Wavefront([0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0, 0, 0, 0.1], 6.0)
        assert a == b and hash(a) == hash(b)
        assert a.coefficients_um.size == zk.num_terms(4)
        with pytest.raises(ValueError):
            a.coefficients_um[4] = 1.0
        assert a.coefficient(4, 0) == 0.1 and a.coefficient(8, 0) == 0.0


def test_rms_matches_the_pupil_integral(rng):
    w = random_wavefront(rng)
    xs, ys, ws = disk_quadrature(w.max_order)
    values = w.opd_um(xs * 3.0, ys * 3.0)
    mean = np.sum(ws * values)
    assert w.rms_um == pytest.approx(math.sqrt(np.sum(ws * (values - mean) ** 2)), rel=1e-12)
    assert w.higher_order_rms_um == pytest.approx(np.linalg.norm(w.coefficients_um[6:]))


def test_slopes_match_finite_differences_of_the_opd(rng):
    w = random_wavefront(rng, order=8, pupil=5.0)
    x, y = rng.uniform(-1.7, 1.7, (2, 30))
    h = 1e-6
    sx, sy = w.slopes(x, y)
    fx = (w.opd_um(x + h, y) - w.opd_um(x - h, y)) / (2 * h) * 1e-3  # µm/mm -> rad
    fy = (w.opd_um(x, y + h) - w.opd_um(x, y - h)) / (2 * h) * 1e-3
    assert np.abs(sx - fx).max() < 1e-8 and np.abs(sy - fy).max() < 1e-8


def test_tilt_slope_is_the_issue_example():
    # c(1,1) = +1 µm over a 6 mm pupil: W = 2 x / R µm, slope 2/3 mrad toward +x everywhere
    sx, sy = Wavefront({2: 1.0}, 6.0).slopes(np.array([0.0, 1.0, -2.0]), np.array([0.0, 2.0, 0.5]))
    assert np.allclose(sx, 2.0 / 3.0 * 1e-3) and np.allclose(sy, 0.0)


def test_myopia_is_positive_defocus_and_edges_lead():
    w = Wavefront.from_prescription(-2.0, pupil_diameter_mm=6.0)
    assert w.coefficient(2, 0) == pytest.approx(2.0 * 9.0 / (4 * SQRT3))  # 2.598 µm
    assert w.opd_um(3.0, 0.0) > w.opd_um(0.0, 0.0)  # W positive (leading) at the edge
    assert defocus_to_c20_um(1.0, 6.0) < 0  # a nearer object -> relatively hyperopic


class TestPrescription:
    def test_hand_values_without_vertex(self):
        # -1.00 / -2.00 x 90 over 6 mm: M = -2, J0 = -(-2)/2 cos(180°) = -1, J45 = 0
        w = Wavefront.from_prescription(-1.0, -2.0, 90.0, pupil_diameter_mm=6.0)
        assert w.power_vector() == pytest.approx((-2.0, -1.0, 0.0), abs=RX_TOL)
        assert w.coefficient(2, 0) == pytest.approx(2.0 * 9 / (4 * SQRT3), abs=RX_TOL)
        assert w.coefficient(2, 2) == pytest.approx(1.0 * 9 / (2 * SQRT6), abs=RX_TOL)
        assert w.coefficient(2, -2) == pytest.approx(0.0, abs=RX_TOL)

    def test_oblique_axis(self):
        # 0 / -2 x 45: J45 = -(-2)/2 sin(90°) = +1
        w = Wavefront.from_prescription(0.0, -2.0, 45.0, pupil_diameter_mm=4.0)
        assert w.power_vector() == pytest.approx((-1.0, 0.0, 1.0), abs=RX_TOL)

    def test_hand_values_with_vertex_distance(self):
        # -5.00 DS at 12 mm: F_c = -5 / (1 + 0.06) = -4.716981 D
        w = Wavefront.from_prescription(-5.0, pupil_diameter_mm=6.0, vertex_distance_mm=12.0)
        assert w.power_vector()[0] == pytest.approx(-5.0 / 1.06, abs=RX_TOL)
        # +4.00 / -2.00 x 180 at 13 mm: meridians +4 (180) and +2 (90) ->
        # 4 / 0.948 = 4.219409, 2 / 0.974 = 2.053388; M = 3.136398, J0 = +1.083010
        w = Wavefront.from_prescription(4.0, -2.0, 180.0, pupil_diameter_mm=6.0,
                                        vertex_distance_mm=13.0)
        m_dpt, j0, j45 = w.power_vector()
        assert m_dpt == pytest.approx((4 / 0.948 + 2 / 0.974) / 2, abs=RX_TOL)
        assert j0 == pytest.approx((4 / 0.948 - 2 / 0.974) / 2, abs=RX_TOL)
        assert j45 == pytest.approx(0.0, abs=RX_TOL)

    def test_round_trip_minus_cylinder(self, rng):
        for _ in range(200):
            sphere = rng.uniform(-8, 8)
            cylinder = -rng.uniform(0.05, 4)
            axis = rng.uniform(0.5, 180)
            vertex = rng.choice([0.0, 12.0, 14.0])
            w = Wavefront.from_prescription(sphere, cylinder, axis, pupil_diameter_mm=5.0,
                                            vertex_distance_mm=vertex)
            assert w.to_prescription(vertex) == pytest.approx((sphere, cylinder, axis), abs=1e-9)

    def test_plus_cylinder_transposes(self):
        w = Wavefront.from_prescription(-3.0, +1.5, 30.0, pupil_diameter_mm=6.0,
                                        vertex_distance_mm=12)
        assert w.to_prescription(12.0) == pytest.approx((-1.5, -1.5, 120.0), abs=1e-9)

    def test_spherical_axis_reported_as_180(self):
        w = Wavefront.from_prescription(-2.0, pupil_diameter_mm=6.0)
        assert w.to_prescription()[2] == 180.0

    def test_bad_input(self):
        with pytest.raises(ValueError, match="vertex_distance_mm"):
            Wavefront.from_prescription(-2.0, pupil_diameter_mm=6.0, vertex_distance_mm=-1)
        with pytest.raises(ValueError, match="sphere_dpt"):
            Wavefront.from_prescription(math.nan, pupil_diameter_mm=6.0)


class TestRescaling:
    # 1 mm: the smallest pupil vrr takes
    @pytest.mark.parametrize("order, new_pupil", [(4, 4.0), (6, 3.0), (10, 5.5), (6, 1.0)])
    def test_equals_least_squares_refit_on_the_smaller_disk(self, rng, order, new_pupil):
        w = random_wavefront(rng, order=order)
        small = w.rescaled(new_pupil)
        radius = new_pupil / 2
        r = radius * np.sqrt(rng.uniform(0, 1, 4000))
        t = rng.uniform(0, 2 * np.pi, 4000)
        x, y = r * np.cos(t), r * np.sin(t)
        basis = np.stack([zk.zernike_xy(*zk.ansi_to_nm(j), x / radius, y / radius)
                          for j in range(zk.num_terms(order))], axis=1)
        fit, *_ = np.linalg.lstsq(basis, w.opd_um(x, y), rcond=None)
        assert small.pupil_diameter_mm == new_pupil
        assert np.abs(small.coefficients_um - fit).max() < RESCALE_TOL

    def test_same_surface_pointwise(self, rng):
        w = random_wavefront(rng, order=8)
        small = w.rescaled(4.0)
        x, y = rng.uniform(-1.4, 1.4, (2, 100))
        assert np.abs(small.opd_um(x, y) - w.opd_um(x, y)).max() < 1e-10

    def test_known_scaling_of_the_top_order(self):
        # the highest-order modes scale as (r'/r)^n exactly
        w = Wavefront({7: 0.2, 12: 0.3}, 6.0).rescaled(3.0)
        assert w.coefficient(3, -1) == pytest.approx(0.2 / 8)
        assert w.coefficient(4, 0) == pytest.approx(0.3 / 16)
        # and defocus over a pupil scales as r^2 (same dioptric power)
        rx = Wavefront.from_prescription(-2.0, pupil_diameter_mm=6.0)
        assert rx.rescaled(3.0).power_vector()[0] == pytest.approx(-2.0)

    def test_larger_pupil_refused(self):
        with pytest.raises(ValueError, match="larger than the measured"):
            Wavefront({4: 0.1, 12: 0.05}, 5.0).rescaled(6.0)


def test_no_nan_out_for_non_finite_coordinates():
    w = Wavefront({4: 0.3, 7: 0.1}, 6.0)
    for bad in (np.array([0.0, np.nan]), np.array([np.inf])):
        with pytest.raises(ValueError, match="x_mm must be finite"):
            w.opd_um(bad, 0.0)
        with pytest.raises(ValueError, match="y_mm must be finite"):
            w.slopes(0.0, bad)
        with pytest.raises(ValueError, match="rho must be finite"):
            zk.zernike(4, 0, bad, 0.0)
        with pytest.raises(ValueError, match="x must be finite"):
            zk.gradient(3, 1, bad, 0.0)
