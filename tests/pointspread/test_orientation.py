"""The sign chain of vrr.pointspread.api: tilt and coma land where the slopes say, in the
patient's view.

OSA +x (the patient's LEFT) appears on the image's left, +y up; columns increase to the patient's
right, rows downward. ``c(1,1) = +1 µm`` over 6 mm tilts the wavefront by 2/3 mrad = 2.29′, which
is 4.58 px at 0.5′: the point moves 4.58 px LEFT (column decreases). ``c(1,-1)`` moves it UP.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter

import vrr
from vrr.pointspread import psf

ARCMIN = math.pi / (180 * 60)
#: Expected tilt shift: slope 2 c / R = 2/3 mrad at 0.5′ per pixel.
TILT_SHIFT_PX = (2.0 / 3.0 * 1e-3) / (0.5 * ARCMIN)
#: Geometric centroid: the ray deposit rounds each ray to a fine cell with a dither, unbiased
#: over the rays (vrr.pointspread.geometric.fine_cells); a pure tilt puts every ray at one
#: position, and the dither's discrepancy over ~10⁶ rays leaves well under 1e-3 px.
GEOMETRIC_CENTROID_TOL_PX = 1e-3
#: Wave centroid: box-integrated pixels sampled below the OTF's cut-off alias, which biases the
#: discrete centroid by a few hundredths of a pixel (0.04 px measured at 6 mm); a wrong sign or
#: a wrong scale would be off by whole pixels.
WAVE_CENTROID_TOL_PX = 0.1
#: Centroid across the tilt, pixels: zero by symmetry but for round-off; the complex64
#: transform keeps ~1e-7 of the peak (vrr.pointspread.wave), measured 3e-9 px.
CROSS_CENTROID_TOL_PX = 1e-7
#: Wave vs geometric after a 1-px Gaussian low-pass, L1 (0..2): for aberrations of ~30 waves
#: the geometric PSF misses only the Fresnel ringing of the blur's edge (bench: ~0.7/sqrt(waves)
#: before the low-pass, 0.09 measured after it); a mirrored or mis-scaled PSF is at ~1.
AGREEMENT_L1_TOL = 0.15
#: The mirrored geometric PSF must be at least this much further from the wave PSF (L1).
MIRROR_MARGIN_L1 = 0.3


def _centroid(image: np.ndarray) -> tuple[float, float]:
    n = image.shape[0]
    yy, xx = np.mgrid[:n, :n]
    return float((image * xx).sum() - n // 2), float((image * yy).sum() - n // 2)


@pytest.mark.parametrize("method", ["wave", "geometric"])
def test_x_tilt_moves_the_point_to_the_patients_left(method: str) -> None:
    image = psf(vrr.Wavefront({2: 1.0}, 6.0), method=method)
    dx, dy = _centroid(image)
    tol = WAVE_CENTROID_TOL_PX if method == "wave" else GEOMETRIC_CENTROID_TOL_PX
    assert dx == pytest.approx(-TILT_SHIFT_PX, abs=tol)
    assert TILT_SHIFT_PX == pytest.approx(4.58, abs=0.01)
    assert dy == pytest.approx(0.0, abs=CROSS_CENTROID_TOL_PX)


@pytest.mark.parametrize("method", ["wave", "geometric"])
def test_y_tilt_moves_the_point_up(method: str) -> None:
    image = psf(vrr.Wavefront({1: 1.0}, 6.0), method=method)
    dx, dy = _centroid(image)
    tol = WAVE_CENTROID_TOL_PX if method == "wave" else GEOMETRIC_CENTROID_TOL_PX
    assert dy == pytest.approx(-TILT_SHIFT_PX, abs=tol)
    assert dx == pytest.approx(0.0, abs=CROSS_CENTROID_TOL_PX)


def _third_moment(image: np.ndarray, axis: int) -> float:
    n = image.shape[0]
    coordinate = np.mgrid[:n, :n][axis].astype(float)
    mean = (image * coordinate).sum()
    return float((image * (coordinate - mean) ** 3).sum())


@pytest.mark.parametrize("j, axis", [(8, 1), (7, 0)])
def test_geometric_coma_skew_matches_the_pupil_integral(j: int, axis: int) -> None:
    """Third central moment of the ray histogram = pupil mean of (slope - mean)³, sign flipped.

    The Keys deposit keeps moments up to the second exactly; its third-moment error per ray,
    ``Σ_t w_t (t − f)³``, is odd about ``f = 1/2`` (the kernel is symmetric), so it averages
    out over the rays' sub-pixel positions, and the moment is kept; the flip is the patient's
    view (column = centre - s_x/pitch, row = centre - s_y/pitch).
    """
    wf = vrr.Wavefront({j: 0.5}, 6.0)
    image = psf(wf, method="geometric")
    nodes, weights = np.polynomial.legendre.leggauss(40)
    r = np.sqrt(0.5 * (nodes + 1.0)) * 3.0
    theta = np.linspace(0, 2 * np.pi, 80, endpoint=False)
    gx, gy = wf.slopes(r[:, None] * np.cos(theta), r[:, None] * np.sin(theta))
    g = (gx if axis == 1 else gy) / (0.5 * ARCMIN)
    w = np.repeat(0.5 * weights[:, None] / theta.size, theta.size, axis=1)
    mean = np.sum(w * g)
    expected = -np.sum(w * (g - mean) ** 3)
    # 1e6 stratified rays: relative sampling error of a third moment ~1e-3
    assert _third_moment(image, axis) == pytest.approx(expected, rel=0.01)
    assert abs(expected) > 1.0  # a real skew, in px³


@pytest.mark.parametrize(
    "coefficients, flip_axis",
    [({8: 2.5, 4: -1.0}, 1), ({7: 2.5, 4: 1.0}, 0), ({2: 10.0, 4: 10.0}, 1),
     ({1: -10.0, 4: -10.0}, 0)],
)
def test_wave_and_geometric_agree_for_large_aberrations(
    coefficients: dict[int, float], flip_axis: int
) -> None:
    """Large coma, or tilt with defocus (5-25 waves RMS): same shape and same direction."""
    wf = vrr.Wavefront(coefficients, 7.0)
    geometric = psf(wf, method="geometric")
    wave = psf(wf, method="wave", size_px=geometric.shape[0])
    smooth_wave = gaussian_filter(wave, 1.0)
    distance = np.abs(gaussian_filter(geometric, 1.0) - smooth_wave).sum()
    mirrored = np.abs(gaussian_filter(np.flip(geometric, flip_axis), 1.0) - smooth_wave).sum()
    assert distance < AGREEMENT_L1_TOL
    assert mirrored > distance + MIRROR_MARGIN_L1
