"""An eye's line of sight: the PSF's centroid from the pupil average, and the eye moved back."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vrr.optics.eye import Eye
from vrr.optics.line_of_sight import (
    eye_for_shifted_view,
    line_of_sight_arcmin,
    mean_slope_rad,
    view_shift_pair,
)
from vrr.optics.population import sample_population
from vrr.optics.wavefront import Wavefront
from vrr.pointspread import psf
from vrr.units import ARCMIN_RAD

#: The pupil average is a quadrature exact for the slopes of these polynomials: round-off.
EXACT_TOL = 1e-12
#: The geometric PSF's centroid against the pupil average: the ray deposit keeps a ray's
#: centroid exactly and its dither to ~1e-4 px over 10^6 rays (tests/pointspread/
#: test_deposit.py); the rays' stratified sampling of the pupil adds as much again.
CENTROID_TOL_PX = 2e-3
#: A whole-pixel shift of the wave PSF against the PSF rolled, relative to its peak: the
#: wave kernel samples the steeper phase over its pupil cells and normalises over a field
#: that holds slightly different light (measured 1.1e-4); the other direction differs by
#: most of the peak.
WAVE_SHIFT_TOL = 1e-3


def _centroid_px(kernel: np.ndarray) -> tuple[float, float]:
    """(right, down) of a PSF's centroid from its centre, px."""
    n = kernel.shape[-1]
    rows, cols = np.mgrid[0:n, 0:n]
    total = kernel.sum()
    return (float((kernel * cols).sum() / total) - n // 2,
            float((kernel * rows).sum() / total) - n // 2)


def test_tilt_and_coma_move_the_image_by_their_analytic_slopes():
    # c(1,1) = +1 µm over 6 mm: slope 2/3 mrad toward OSA +x, the patient's left
    right, down = line_of_sight_arcmin(Eye(Wavefront({2: 1.0}, 6.0)))
    assert right == pytest.approx(-(2.0 / 3.0) * 1e-3 / ARCMIN_RAD, abs=EXACT_TOL)
    assert down == pytest.approx(0.0, abs=EXACT_TOL)
    # vertical coma c(3,-1): the mean of ∂Z/∂y over the disk is 2√2 (the rim integral of
    # Z(ρ = 1) sin θ), though Zernike coma has no least-squares tilt; OSA +y is up
    c, radius = 0.3, 2.5
    right, down = line_of_sight_arcmin(Eye(Wavefront({7: c}, 2.0 * radius)))
    assert right == pytest.approx(0.0, abs=EXACT_TOL)
    assert down == pytest.approx(-2.0 * math.sqrt(2.0) * c * 1e-3 / radius / ARCMIN_RAD,
                                 rel=EXACT_TOL)
    # defocus, astigmatism, spherical aberration, trefoil: no mean slope
    even = Eye(Wavefront({3: 0.4, 4: 1.2, 5: -0.7, 6: 0.2, 9: 0.3, 12: 0.25}, 5.0))
    assert mean_slope_rad(even) == pytest.approx((0.0, 0.0), abs=EXACT_TOL)


@pytest.mark.parametrize("rho", [0.0, 0.12])
def test_line_of_sight_is_the_geometric_psfs_centroid_at_every_defocus(rho):
    # an independent route: the ray histogram's first moment, with Stiles-Crawford weights
    eye = Eye(sample_population(1, seed=7)[0], pupil_diameter_mm=4.2, stiles_crawford_rho=rho,
              chromatic="none")
    right, down = line_of_sight_arcmin(eye)
    assert math.hypot(right, down) > 0.1  # a real shift, a fifth of a pixel or more
    for defocus in (0.0, 0.6):
        kernel = psf(eye, defocus_dpt=defocus, pitch_arcmin=0.5, method="geometric")
        assert _centroid_px(kernel) == pytest.approx((right / 0.5, down / 0.5),
                                                     abs=CENTROID_TOL_PX)
    centred = eye_for_shifted_view(eye, (right, down))
    assert line_of_sight_arcmin(centred) == pytest.approx((0.0, 0.0), abs=1e-9)
    kernel = psf(centred, defocus_dpt=0.6, pitch_arcmin=0.5, method="geometric")
    assert _centroid_px(kernel) == pytest.approx((0.0, 0.0), abs=CENTROID_TOL_PX)


def test_a_view_shift_moves_the_wave_psf_back_by_whole_pixels():
    # a linear phase is an exact shift: (1', -0.5') at 0.5' is 2 px right and 1 px up, so
    # the eye for that input has its PSF 2 px left and 1 px down
    eye = Eye(Wavefront({7: 0.15, 8: -0.1, 5: 0.2, 12: 0.05}, 4.0), chromatic="none")
    size = 65
    plain = psf(eye, defocus_dpt=0.3, pitch_arcmin=0.5, method="wave", size_px=size)
    moved = psf(eye_for_shifted_view(eye, (1.0, -0.5)), defocus_dpt=0.3, pitch_arcmin=0.5,
                method="wave", size_px=size)
    inner = (slice(4, -4), slice(4, -4))  # away from the rolled-in edge
    error = np.abs(moved - np.roll(plain, (1, -2), axis=(0, 1)))[inner].max()
    assert error < WAVE_SHIFT_TOL * plain.max()
    wrong = np.abs(moved - np.roll(plain, (-1, 2), axis=(0, 1)))[inner].max()
    assert wrong > 0.3 * plain.max()  # the other way is a different PSF


def test_the_shifted_eye_is_otherwise_the_same_eye():
    eye = Eye(Wavefront({2: 0.1, 4: 0.5, 7: 0.2}, 6.0), pupil_diameter_mm=4.0,
              focusing="natural", age_years=45, stiles_crawford_rho=0.05, chromatic="retinal")
    moved = eye_for_shifted_view(eye, (0.3, -0.2))
    for name in ("pupil_diameter_mm", "focusing", "age_years", "stiles_crawford_rho",
                 "chromatic", "refraction_dpt"):
        assert getattr(moved, name) == pytest.approx(getattr(eye, name)), name
    before = eye.viewing_wavefront.coefficients_um
    after = moved.viewing_wavefront.coefficients_um
    assert np.array_equal(np.delete(before, [1, 2]), np.delete(after, [1, 2]))
    assert eye_for_shifted_view(eye, (0.0, 0.0)) is eye


@pytest.mark.parametrize("value", [None, 1.0, (1.0,), (1.0, 2.0, 3.0), (math.nan, 0.0),
                                   (0.0, math.inf), "ab"])
def test_bad_view_shifts_are_refused_by_name(value):
    with pytest.raises(ValueError, match="view_shift_arcmin"):
        view_shift_pair(value)
