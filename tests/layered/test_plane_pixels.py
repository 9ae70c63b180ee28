"""Each plane's pixel list against the dense weights of the split it was made from."""

from __future__ import annotations

import numpy as np

from vrr.layered.plane_pixels import PlanePixels, bin_values
from vrr.layered.planes import split

#: float32 weights summed in float64 then stored as float32.
WEIGHT_TOL = 1e-6


def _scene(rng):
    planes = np.concatenate([[0.0], 0.3 + 0.25 * np.arange(12), [3.4]])
    vergence = rng.random((48, 64)) * 3.4
    vergence[:10] = 0.0  # sky
    vergence[20:26, 8:30] = planes[5]  # exactly on a plane
    vergence[40:, 50:] = 3.4  # on the nearest plane (t = 1)
    return planes, *split(vergence, planes)


def _dense(lower, t, j):
    """The weights of plane j written from the split's definition (vrr.layered.planes)."""
    w = np.where(lower == j, 1 - t, np.where(lower == j - 1, t, 0.0))
    upper = np.where(lower == j, 1 - t, np.where((lower == j - 1) & (t >= 1), t, 0.0))
    return w, upper


def test_binned_weights_are_the_box_averaged_dense_ones(rng):
    planes, lower, t = _scene(rng)
    pixels = PlanePixels.of_split(lower, t, planes.size)
    for s in (1, 2, 4):
        win = (slice(8, 40), slice(4, 60))  # whole blocks of 4, part of the image
        total = 0.0
        for j in range(planes.size):
            flat, weight, upper, cell, hc, wc = pixels.within(j, win, s)
            binned = bin_values(cell, np.stack([weight, upper]), hc, wc, s)
            w, up = (a[win].reshape(hc, s, wc, s).mean(axis=(1, 3)) for a in _dense(lower, t, j))
            np.testing.assert_allclose(binned[0], w, atol=WEIGHT_TOL)
            np.testing.assert_allclose(binned[1], up, atol=WEIGHT_TOL)
            total = total + binned[0]
        # the planes' weights partition every pixel
        np.testing.assert_allclose(total, 1.0, atol=WEIGHT_TOL)


def test_boxes_bound_each_planes_pixels(rng):
    planes, lower, t = _scene(rng)
    boxes = PlanePixels.of_split(lower, t, planes.size).boxes()
    for j in range(planes.size):
        on = _dense(lower, t, j)[0] > 0
        if not on.any():
            assert boxes[j, 1] == 0
            continue
        rows, cols = np.flatnonzero(on.any(axis=1)), np.flatnonzero(on.any(axis=0))
        assert tuple(boxes[j]) == (rows[0], rows[-1] + 1, cols[0], cols[-1] + 1)
