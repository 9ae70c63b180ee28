"""Convolution of a plane: true convolution (not correlation), FFT and direct paths agree."""

from __future__ import annotations

import numpy as np
from scipy.signal import fftconvolve

from tests.helpers import ROUND_OFF
from vrr.layered.convolve import DIRECT_MAX_PX, convolve_rgb


class TestConvolve:
    def test_fft_and_direct_agree_and_keep_orientation(self, rng):
        a = rng.random((20, 24))
        kernel = np.zeros((3, DIRECT_MAX_PX, DIRECT_MAX_PX))
        kernel[:, 0, DIRECT_MAX_PX - 1] = 1.0  # all light to the upper right
        (direct,), _ = convolve_rgb([a], None, kernel)
        big = np.zeros((3, DIRECT_MAX_PX + 2, DIRECT_MAX_PX + 2))
        big[:, 1:-1, 1:-1] = kernel
        (via_fft,), _ = convolve_rgb([a], None, big)
        np.testing.assert_allclose(direct, via_fft, atol=ROUND_OFF)
        r = DIRECT_MAX_PX // 2
        # a point at (10, 10) lands at (10 - r, 10 + r): convolution, not correlation
        np.testing.assert_allclose(direct[5:15, 5:15, 0], a[5 + r : 15 + r, 5 - r : 15 - r],
                                   atol=ROUND_OFF)

    def test_per_channel_kernels_match_scipy(self, rng):
        a = rng.random((30, 25, 3))
        kernels = rng.random((3, 9, 9))
        _, out = convolve_rgb([], a, kernels)
        for c in range(3):
            ref = fftconvolve(a[..., c], kernels[c], mode="same")
            np.testing.assert_allclose(out[..., c], ref, atol=ROUND_OFF * ref.max())
