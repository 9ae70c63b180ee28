"""PSNR and SSIM against analytic values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vrr.quality import display_scores, psnr_db


def test_psnr_of_a_known_error():
    reference = np.zeros((10, 10))
    test = np.full((10, 10), 0.1)  # MSE 0.01 with peak 1: 20 dB exactly
    assert psnr_db(reference, test, peak=1.0) == pytest.approx(20.0, abs=1e-12)
    reference[0, 0] = 2.0  # the default peak is the reference's maximum
    mse = float(np.mean((reference - test) ** 2))
    assert psnr_db(reference, test) == pytest.approx(10 * math.log10(4.0 / mse), abs=1e-12)


def test_identical_images_and_shape_mismatch():
    image = np.random.default_rng(1).random((4, 5, 3))
    assert psnr_db(image, image.copy()) == math.inf
    with pytest.raises(ValueError, match="shape"):
        psnr_db(image, image[:3])


def test_display_scores_clip_to_white_before_comparing():
    truth = np.full((16, 16, 3), 0.5)
    psnr, ssim = display_scores(truth, truth)
    assert psnr == math.inf and ssim == pytest.approx(1.0)
    bright = np.full((16, 16, 3), 3.0)
    assert display_scores(bright, np.full((16, 16, 3), 1.0))[0] == math.inf  # both white
    assert display_scores(truth * 0.5, truth)[1] < 1.0
