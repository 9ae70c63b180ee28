"""``vrr bench accuracy``'s own arithmetic: the truth's noise from two halves, its settings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vrr.bench.accuracy import _settings, truth_noise_db
from vrr.io.png import srgb_encode

#: 2 x 96 x 128 x 3 pixel errors: the estimate of a mean square from n samples has relative
#: SD sqrt(2 / n) ~ 2e-3 (Gaussian), i.e. 0.01 dB; 0.1 dB leaves room for the sRGB curve's
#: second-order term at this noise level.
NOISE_DB_TOL = 0.1


@pytest.mark.parametrize("sigma", [1e-3, 3e-3])
def test_noise_of_the_mean_of_two_halves_is_its_true_error(rng, sigma):
    truth = rng.uniform(0.05, 0.9, (96, 128, 3))
    a = truth + sigma * rng.standard_normal(truth.shape)
    b = truth + sigma * rng.standard_normal(truth.shape)
    # the error the mean really has, as displayed, against the noiseless image
    mse = np.mean((srgb_encode(0.5 * (a + b)) - srgb_encode(truth)) ** 2)
    assert truth_noise_db(a, b) == pytest.approx(10 * math.log10(1 / mse), abs=NOISE_DB_TOL)


def test_identical_halves_have_no_noise():
    image = np.full((4, 4, 3), 0.5)
    assert truth_noise_db(image, image) == math.inf


def test_settings_are_checked():
    assert _settings("1, auto,3,default") == ["1", "auto", "3", "default"]
    with pytest.raises(ValueError, match="--subapertures"):
        _settings("1,0")
    with pytest.raises(ValueError, match="--subapertures"):
        _settings("many")


def test_method_psnr_takes_the_truths_independent_noise_out(rng):
    from vrr.bench.accuracy import method_psnr_db

    truth = rng.uniform(0.2, 0.8, 200_000)
    noisy_truth = truth + 0.004 * rng.standard_normal(truth.size)
    test = truth + 0.002 * rng.standard_normal(truth.size)  # the "method's" error
    psnr = -10 * math.log10(np.mean((test - noisy_truth) ** 2))
    noise = -10 * math.log10(np.mean((noisy_truth - truth) ** 2))
    exact = -10 * math.log10(np.mean((test - truth) ** 2))
    assert method_psnr_db(psnr, noise) == pytest.approx(exact, abs=NOISE_DB_TOL)
    assert method_psnr_db(noise, noise) == math.inf


def test_method_ssim_recovers_the_score_against_the_noiseless_truth(rng):
    """A blurred-texture "method" against a truth seen through noise as SSIM is sensitive to it
    (smooth regions, noise ~ 50 dB): the estimate from two halves lands on the score against
    the noiseless truth, much closer than the score against the noisy mean does."""
    from scipy.ndimage import gaussian_filter

    from vrr.bench.accuracy import method_ssim
    from vrr.quality import display_scores

    base = gaussian_filter(rng.uniform(0.1, 0.6, (96, 128, 3)), (3, 3, 0))
    truth = base + 0.02 * np.sin(np.arange(128) / 3.0)[None, :, None]
    test = gaussian_filter(truth, (1.5, 1.5, 0))  # the method's own error
    sigma = 0.005  # each half's noise (linear)
    a = truth + sigma * rng.standard_normal(truth.shape)
    b = truth + sigma * rng.standard_normal(truth.shape)
    exact = display_scores(test, truth)[1]
    measured = display_scores(test, 0.5 * (a + b))[1]
    estimate = method_ssim(test, a, b)
    assert exact - measured > 0.005  # the truth's noise matters here
    assert estimate == pytest.approx(exact, abs=0.1 * (exact - measured))


@pytest.mark.parametrize("layers", [0, 9])
def test_input_layers_are_checked_before_anything_is_rendered(tmp_path, layers):
    import argparse

    from vrr.bench.accuracy import add_arguments, run

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    parser.add_argument("--out", default=str(tmp_path / "out"))
    args = parser.parse_args(["--layers", str(layers), "--scenes", "1"])
    with pytest.raises(ValueError, match="--layers"):
        run(args)
    assert not (tmp_path / "out").exists()
