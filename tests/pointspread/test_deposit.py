"""The geometric PSF's ray deposit (vrr.pointspread.geometric, "The deposit"): the Keys cubic
keeps each ray's weight, centroid and second moment (it adds no blur), keeps a ray on a pixel
centre a delta, and gives the kernel whose discrete convolution with a box-filtered image
matches the continuous PSF's: the transfer of a defocus disk's kernel is the disk's analytic
OTF, ``2 J₁(z)/z``, to within the Keys kernel's own passband deficit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import j1

import vrr
from vrr.pointspread import psf
from vrr.pointspread.geometric import (
    DEPOSIT_NEGATIVE_MAX,
    deposit_weights,
    fine_cells,
    fine_factor,
    splat,
)
from vrr.units import ARCMIN_RAD

#: Moments of the deposit against the moved rays', relative: float64 round-off over ~1e4 rays.
MOMENT_TOL = 1e-10
#: Kernel transfer vs the disk's OTF for ν <= 0.2 cycles/px. A box-filtered grating
#: ``cos(2πνx)`` blurred by the kernel ``K`` is ``K̂(ν)`` times itself (the discrete convolution
#: is linear and shift-invariant), while the eye's image is the OTF ``P(ν)`` times it; so
#: ``K̂ − P`` is the image's error per unit contrast. The Keys kernel's transfer is 0.973 at
#: 0.2 (0.998 at 0.1), so its error there is at most ~0.027 plus aliasing (measured 0.018 at a
#: 0.6 px disk, 0.015 at 1.5 px, 0.001 at 3 px). A bilinear deposit's transfer, sinc²(0.2) =
#: 0.875, errs by up to 0.12.
OTF_TOL = 0.03
#: Frequencies of the transfer check, cycles per pixel.
FREQUENCIES = np.linspace(0.025, 0.2, 8)


def _moments(image: np.ndarray) -> np.ndarray:
    n = image.shape[0]
    r, c = np.mgrid[0:n, 0:n].astype(float)
    return np.array([(image * q).sum() for q in (1.0, r, c, r * r, c * c, r * c)])


def _ray_moments(row: np.ndarray, col: np.ndarray, weight: np.ndarray) -> np.ndarray:
    return np.array([(weight * q).sum() for q in (1.0, row, col, row * row, col * col, row * col)])


#: Fields whose deposit uses each fine factor (5, 3, 1: vrr.pointspread.geometric.fine_factor).
FIELDS_PX = (24, 420, 700)


@pytest.mark.parametrize("n", FIELDS_PX)
def test_deposit_is_keys_at_the_fine_cell_centres(n: int, rng: np.random.Generator) -> None:
    """The Keys cubic keeps the weight, centroid and second moment of each ray moved to its fine
    cell's centre (:func:`fine_cells`) exactly; a bilinear splat would add ``f(1 − f)`` px² per
    ray and axis."""
    factor = fine_factor(n)
    row, col = rng.uniform(3.0, n - 4.0, (2, 10_000))
    weight = rng.uniform(0.5, 1.5, row.size)
    out = np.zeros(n * n)
    splat(out, row, col, weight, n)
    moved = [fine_cells(q, factor, axis) / factor for axis, q in enumerate((row, col))]
    np.testing.assert_allclose(_moments(out.reshape(n, n)), _ray_moments(*moved, weight),
                               rtol=MOMENT_TOL)


def test_deposit_keeps_the_moments_of_the_rays_on_average(rng: np.random.Generator) -> None:
    """Against the rays themselves: the weight is exact; the dithered rounding's error
    ``e = ⌊yF + u⌋ / F − y`` has mean 0 and mean square ``1 / (6F²)`` over offsets uniform in a
    cell, so the centroid and the variance agree up to its sampling spread (four standard
    deviations over ``N`` rays: ``4 σ_e / √N``; for the variance ``2 cov(y, e)`` and the spread
    of ``e²`` too)."""
    n = FIELDS_PX[0]
    factor = fine_factor(n)
    row, col = rng.uniform(3.0, n - 4.0, (2, 10_000))
    weight = np.ones(row.size)
    out = np.zeros(n * n)
    splat(out, row, col, weight, n)
    m = _moments(out.reshape(n, n)) / row.size
    sigma_e = 1.0 / (factor * math.sqrt(6.0))
    root_n = math.sqrt(row.size)
    assert m[0] == pytest.approx(1.0, rel=MOMENT_TOL)
    for mean, square, q in ((m[1], m[3], row), (m[2], m[4], col)):
        assert mean == pytest.approx(q.mean(), abs=4.0 * sigma_e / root_n)
        spread = 4.0 * (2.0 * q.std() * sigma_e + sigma_e**2) / root_n
        assert square - mean**2 - q.var() == pytest.approx(sigma_e**2, abs=spread)


@pytest.mark.parametrize("n", FIELDS_PX)
def test_a_pure_shift_keeps_its_centroid(n: int) -> None:
    """Every ray at one position (a tilted, in-focus eye: 2.29 and 4.58 px off centre): the
    dither keeps the centroid to its discrepancy, where rounding to the nearest cell moved it
    with every ray (2.29 → 2.20 px at ``F = 5``)."""
    centre = n // 2
    rays = 100_000
    row = np.full(rays, centre + 2.29)
    col = np.full(rays, centre - 4.58)
    out = np.zeros(n * n)
    splat(out, row, col, np.ones(rays), n)
    m = _moments(out.reshape(n, n)) / rays
    assert m[1] == pytest.approx(centre + 2.29, abs=1e-3)
    assert m[2] == pytest.approx(centre - 4.58, abs=1e-3)


@pytest.mark.parametrize("n", FIELDS_PX)
def test_ray_on_a_pixel_centre_is_a_delta(n: int) -> None:
    out = np.zeros(n * n)
    splat(out, np.array([3.0, 1.0]), np.array([3.0, 5.0]), np.array([2.0, 0.5]), n)
    expected = np.zeros((n, n))
    expected[3, 3], expected[1, 5] = 2.0, 0.5
    np.testing.assert_array_equal(out.reshape(n, n), expected)


def test_negative_lobes_are_bounded(rng: np.random.Generator) -> None:
    f = rng.uniform(0.0, 1.0, (2, 2000))
    per_axis = [np.array(deposit_weights(g)) for g in f]  # (4, rays) each
    taps = per_axis[0][:, None, :] * per_axis[1][None, :, :]
    negative = -np.minimum(taps, 0.0).sum(axis=(0, 1))
    assert negative.max() <= DEPOSIT_NEGATIVE_MAX
    middle = np.array(deposit_weights(np.array([0.5])))[:, 0]
    assert -np.minimum(np.outer(middle, middle), 0.0).sum() == pytest.approx(DEPOSIT_NEGATIVE_MAX)


@pytest.mark.parametrize("radius_px", [0.6, 1.5, 3.0])
def test_defocus_disk_kernel_transfers_as_its_otf(radius_px: float) -> None:
    """Blur radius ``D · ΔD / 2`` rad (D in m): a 3 mm pupil at ``ΔD = 2 R / D``."""
    diameter_mm = 3.0
    radius_rad = radius_px * 0.5 * ARCMIN_RAD
    kernel = psf(vrr.Wavefront({}, diameter_mm), defocus_dpt=2.0 * radius_rad / 1e-3 / diameter_mm,
                 method="geometric")
    n = kernel.shape[0]
    m = np.arange(n) - n // 2
    line = kernel.sum(axis=0)  # K̂(ν, 0) = Σ_m (Σ_rows K)[m] e^{-2πiνm}; the disk is symmetric
    transfer = np.array([(line * np.cos(2.0 * math.pi * nu * m)).sum() for nu in FREQUENCIES])
    z = 2.0 * math.pi * FREQUENCIES * radius_px
    np.testing.assert_allclose(transfer, 2.0 * j1(z) / z, atol=OTF_TOL)
