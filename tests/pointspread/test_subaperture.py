"""Sub-aperture PSFs: they partition the geometric PSF, keep its orientation, and shift with u·Δ."""

from __future__ import annotations

import numpy as np
import pytest

from vrr import Eye, Wavefront, psf
from vrr.pointspread.subaperture import subaperture_psfs

#: L1 distance between the weighted sum of the sub-aperture PSFs and the full geometric PSF:
#: both are ray histograms (~10⁵–10⁶ rays over ~10⁴ pixels), so about 3 % shot noise in L1
PARTITION_L1 = 0.06


@pytest.mark.parametrize("defocus", [2.0, -1.5])
def test_weighted_sum_is_the_full_psf_with_its_orientation(defocus):
    # coma (j = 7, 8) breaks every mirror symmetry: a flipped sub-aperture set would show
    eye = Eye(Wavefront({7: 0.3, 8: -0.2}, 5.0), chromatic=False)
    full = psf(eye, defocus_dpt=defocus, method="geometric")
    weights, psfs = subaperture_psfs(eye, defocus_dpt=defocus, grid=3, size_px=full.shape[0])
    assert weights.sum() == pytest.approx(1.0) and len(weights) == 9
    assert np.allclose(psfs.sum(axis=(1, 2)), 1.0)
    total = np.tensordot(weights, psfs, 1)
    assert np.abs(total - full).sum() < PARTITION_L1
    assert np.abs(total - full[::-1, ::-1]).sum() > 10 * PARTITION_L1


def test_sub_aperture_sits_where_its_rays_land():
    # pure defocus Δ: rays through pupil point u land at angle u·Δ, so a quarter-pupil cell's
    # PSF is a quarter of the blur disk, its centroid 4R/(3π) off centre along each axis, and
    # in the opposite quadrant for −Δ
    eye = Eye(Wavefront({}, 4.0), chromatic=False)
    n = psf(eye, defocus_dpt=2.0, method="geometric").shape[0]
    centroids = []
    for delta in (2.0, -2.0):
        _, psfs = subaperture_psfs(eye, defocus_dpt=delta, grid=2, size_px=n)
        rows, cols = np.indices(psfs[0].shape) - n // 2
        centroids.append(((psfs[0] * rows).sum(), (psfs[0] * cols).sum()))
    (r1, c1), (r2, c2) = centroids
    # a quarter disk's centroid is 4R/(3π) from the centre along each axis: R = 0.5·4 mm·2 D
    radius_px = 0.5 * 4e-3 * 2.0 / (0.5 * np.pi / 180 / 60)
    expected = 4 * radius_px / (3 * np.pi)
    assert abs(abs(r1) - expected) < 1.0 and abs(abs(c1) - expected) < 1.0
    assert r1 == pytest.approx(-r2, abs=0.5) and c1 == pytest.approx(-c2, abs=0.5)


def test_bad_size_is_refused():
    eye = Eye(Wavefront({}, 4.0), chromatic=False)
    with pytest.raises(ValueError, match="size_px"):
        subaperture_psfs(eye, defocus_dpt=1.0, grid=2, size_px=10)
