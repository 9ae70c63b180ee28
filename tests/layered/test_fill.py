"""Pull-push fill: known pixels kept, constants filled exactly, fills between neighbours."""

from __future__ import annotations

import numpy as np

from vrr.layered.fill import pull_push


class TestPullPush:
    def test_known_pixels_unchanged_and_constant_filled_exactly(self, rng):
        values = np.full((40, 50, 4), 0.7)
        known = rng.random((40, 50)) > 0.6
        known[10:30, 10:40] = False
        filled = pull_push(values, known)
        np.testing.assert_allclose(filled, 0.7, atol=1e-12)
        noisy = rng.random((40, 50, 2))
        np.testing.assert_array_equal(pull_push(noisy, known)[known], noisy[known])

    def test_fill_is_between_its_neighbours(self):
        values = np.zeros((32, 32, 1))
        values[:, 16:] = 1.0
        known = np.ones((32, 32), bool)
        known[8:24, 12:20] = False
        filled = pull_push(values, known)[..., 0]
        assert filled.min() >= 0.0 and filled.max() <= 1.0
        row = filled[16, 12:20]
        assert np.all(np.diff(row) >= -1e-12)  # monotone from the dark side to the bright side
