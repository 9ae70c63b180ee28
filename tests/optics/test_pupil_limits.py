"""Pupils: a human range; a larger viewing pupil only without higher orders (issue 24: 3, 10)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vrr
from vrr.optics.wavefront import Wavefront
from vrr.optics.zernike import zernike_xy

#: The quadrature projection is exact for the degree present; float64 round-off only.
EXACT = 1e-12


@pytest.mark.parametrize("pupil_mm", [0.1, 0.99, 10.5, 50.0])
def test_a_pupil_outside_the_human_range_is_refused(pupil_mm):
    with pytest.raises(ValueError, match=r"pupil_diameter_mm must be a human pupil diameter "
                                         r"in \[1, 10\] mm"):
        Wavefront({4: 0.1}, pupil_mm)
    with pytest.raises(ValueError, match=r"in \[1, 10\] mm"):
        vrr.load_eye("emmetrope", pupil_diameter_mm=pupil_mm)


def test_an_eye_file_with_a_50_mm_pupil_is_refused_naming_it(tmp_path):
    path = tmp_path / "wide.toml"
    path.write_text("[wavefront]\npupil_diameter_mm = 50\n", encoding="utf-8")
    with pytest.raises(ValueError, match=r"wide.toml: wavefront.pupil_diameter_mm must be a "
                                         r"human pupil diameter in \[1, 10\] mm, got 50"):
        vrr.load_eye(path)


@pytest.mark.parametrize("sphere, cylinder, axis", [(-2.0, 0.0, 0.0), (1.5, -0.75, 30.0)])
def test_a_sphero_cylinder_opens_to_a_larger_pupil_at_the_same_powers(sphere, cylinder, axis):
    # independent truth: the same prescription written directly over the larger pupil
    small = Wavefront.from_prescription(sphere, cylinder, axis, pupil_diameter_mm=4.0)
    direct = Wavefront.from_prescription(sphere, cylinder, axis, pupil_diameter_mm=7.0)
    wide = small.rescaled(7.0)
    n = min(wide.coefficients_um.size, direct.coefficients_um.size)
    np.testing.assert_allclose(wide.coefficients_um[1:n], direct.coefficients_um[1:n],
                               atol=EXACT)
    assert np.all(wide.coefficients_um[n:] == 0) and np.all(direct.coefficients_um[n:] == 0)
    # and the surface is the same quadric: W at a point inside the small pupil is unchanged
    # (up to piston, which the surface's zero over a different disk moves)
    x, y = np.array([0.3, -1.1]), np.array([0.9, 0.4])
    diff = wide.opd_um(x, y) - small.opd_um(x, y)
    assert np.ptp(diff) < EXACT


def test_the_readme_sweep_pupils_are_taken_and_an_aberrated_eye_is_not():
    # issue 24, 3: the README's sweep views the 4 mm emmetrope and myope-2d at 5 mm
    for name in ("emmetrope", "myope-2d"):
        eye = vrr.load_eye(name, pupil_diameter_mm=5.0)
        assert eye.pupil_diameter_mm == 5.0
        assert eye.viewing_wavefront.higher_order_rms_um == 0.0
    myope = vrr.load_eye("myope-2d", pupil_diameter_mm=5.0)
    measured = vrr.load_eye("myope-2d")
    assert myope.viewing_wavefront.power_vector()[0] == pytest.approx(
        measured.viewing_wavefront.power_vector()[0], abs=EXACT)
    assert vrr.load_eye("emmetrope", pupil_diameter_mm=9.0).pupil_diameter_mm == 9.0
    with pytest.raises(ValueError, match=r"pupil_diameter_mm 7 is larger than the measured "
                                         r"pupil 6 mm; higher-order aberrations"):
        vrr.load_eye("typical-6mm", pupil_diameter_mm=7.0)


def test_zernike_defocus_scales_with_the_radius_squared():
    # the physics the rule rests on, checked on the polynomial itself: c20 Z20(r/R) over R and
    # c20 (R'/R)^2 Z20(r/R') over R' differ by a constant (piston) at every r
    c20, r_small, r_wide = 0.4, 2.0, 3.5
    r = np.linspace(0.0, r_small, 7)
    zero = np.zeros_like(r)
    a = c20 * zernike_xy(2, 0, r / r_small, zero)
    b = c20 * (r_wide / r_small) ** 2 * zernike_xy(2, 0, r / r_wide, zero)
    assert np.ptp(a - b) < EXACT and not math.isclose(float(a[0]), float(b[0]))
