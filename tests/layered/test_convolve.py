"""Convolution of a plane: true convolution (not correlation), FFT and direct paths agree."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import fftconvolve

from tests.helpers import ROUND_OFF
from vrr.layered.convolve import (
    DIRECT_MAX_PX,
    convolve_pairs,
    convolve_pairs_sets,
    padding_px,
)


class TestConvolve:
    def test_fft_and_direct_agree_and_keep_orientation(self, rng):
        a = rng.random((1, 20, 24)).astype(np.float32)
        kernel = np.zeros((1, DIRECT_MAX_PX, DIRECT_MAX_PX))
        kernel[:, 0, DIRECT_MAX_PX - 1] = 1.0  # all light to the upper right
        (direct,) = convolve_pairs(a, [(0, 0)], kernel)
        big = np.zeros((1, DIRECT_MAX_PX + 2, DIRECT_MAX_PX + 2))
        big[:, 1:-1, 1:-1] = kernel
        (via_fft,) = convolve_pairs(a, [(0, 0)], big)
        np.testing.assert_allclose(direct, via_fft, atol=ROUND_OFF)
        r = DIRECT_MAX_PX // 2
        # a point at (10, 10) lands at (10 - r, 10 + r): convolution, not correlation
        np.testing.assert_allclose(direct[5:15, 5:15], a[0, 5 + r : 15 + r, 5 - r : 15 - r],
                                   atol=ROUND_OFF)

    def test_per_channel_kernels_match_scipy(self, rng):
        a = rng.random((30, 25, 3))
        kernels = rng.random((3, 9, 9))
        out = convolve_pairs(np.moveaxis(a, -1, 0).astype(np.float32), [(c, c) for c in range(3)],
                             kernels)
        for c in range(3):
            ref = fftconvolve(a[..., c], kernels[c], mode="same")
            np.testing.assert_allclose(out[c], ref, atol=ROUND_OFF * ref.max())

    def test_kernel_sets_match_scipy_each(self, rng):
        # several PSF sets against arrays transformed once (the sub-apertures' cells): each
        # set's result is scipy's linear convolution with it; sizes must agree
        arrays = rng.random((2, 21, 26)).astype(np.float32)
        for n in (1, 3, 11):
            sets = [rng.random((2, n, n)) for _ in range(3)]
            pairs = [(0, 1), (1, 0), (1, 1)]
            for out, kernels in zip(convolve_pairs_sets(arrays, pairs, sets), sets, strict=True):
                for p, (i, c) in enumerate(pairs):
                    ref = fftconvolve(arrays[i].astype(np.float64), kernels[c], mode="same")
                    np.testing.assert_allclose(out[p], ref, atol=ROUND_OFF * ref.max())
        with pytest.raises(ValueError, match="kernel_sets"):
            convolve_pairs_sets(arrays, pairs, [np.ones((1, 3, 3)), np.ones((1, 5, 5))])


class TestCyclicPadding:
    """convolve_pairs pads its cyclic transforms only as far as :func:`padding_px` says."""

    @staticmethod
    def _reference(arrays, pairs, kernels):
        return np.stack([fftconvolve(arrays[i].astype(np.float64), kernels[c], mode="same")
                         for i, c in pairs])

    def test_matches_linear_convolution_with_zero_and_spare_margins(self, rng):
        # zero margins of the input (wrapped light lands on zeros) and spare output margins
        # (light may wrap into them): the rest must be the linear 'same' convolution
        for zeros, spare in (((0, 0), ((0, 0), (0, 0))), ((9, 2), ((0, 0), (0, 0))),
                             ((0, 0), ((11, 11), (3, 11))), ((4, 13), ((0, 6), (8, 0)))):
            n = 23
            arrays = np.zeros((2, 41, 37), np.float32)
            arrays[:, zeros[0] : 41 - zeros[1], zeros[0] : 37 - zeros[1]] = rng.random(
                (2, 41 - sum(zeros), 37 - sum(zeros)))
            kernels = rng.random((2, n, n))  # asymmetric: a correlation would fail
            kernels /= kernels.sum(axis=(1, 2), keepdims=True)
            pairs = [(0, 0), (1, 1), (0, 1)]
            out = convolve_pairs(arrays, pairs, kernels, spare=spare)
            ref = self._reference(arrays, pairs, kernels)
            (t, b), (left, right) = spare
            inside = (slice(None), slice(t, 41 - b), slice(left, 37 - right))
            np.testing.assert_allclose(out[inside], ref[inside], atol=ROUND_OFF)

    def test_padding_is_at_most_the_radius(self):
        assert padding_px(100, 10, (0, 0), (0, 0)) == 10  # a full linear convolution needs 20
        assert padding_px(100, 10, (10, 10), (0, 0)) == 0
        assert padding_px(100, 10, (0, 0), (10, 10)) == 0
        assert padding_px(100, 10, (4, 6), (1, 3)) == 3  # zeros and spare margins add

    def test_array_smaller_than_the_psf(self, rng):
        arrays = rng.random((1, 6, 5)).astype(np.float32)
        kernels = rng.random((1, 15, 15))
        out = convolve_pairs(arrays, [(0, 0)], kernels)
        np.testing.assert_allclose(out, self._reference(arrays, [(0, 0)], kernels),
                                   atol=ROUND_OFF * 15 * 15)
