"""``vrr.simulate(view_shift_arcmin=)``: an input rendered along a shifted view, seen as before."""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from vrr.optics.eye import Eye
from vrr.optics.wavefront import Wavefront

#: A whole-pixel shift of the input and the PSFs' shift back cancel exactly (the rays move
#: by whole pixels, the wave PSF's phase by a linear term); what is left is float32
#: rounding and the wave PSF's sampling of the steeper phase (tests/optics/
#: test_line_of_sight.py), relative to the frame's mean.
SHIFT_TOL = 1e-3


@pytest.mark.parametrize("method", ["geometric", "wave"])
def test_an_input_rendered_along_a_shifted_view_is_seen_the_same(method, rng):
    size, margin = 96, 16
    rgb = rng.random((size, size, 3)).astype(np.float32)
    depth = np.full((size, size), 2.0, dtype=np.float32)
    depth[30:60, 25:70] = 0.6  # a nearer, blurred box, with the background behind it
    # (without it the hidden background is filled by pull-push, whose pyramid sees a 1 px
    # shift as half a coarse pixel: not shift-invariant)
    behind = [(rng.random((size, size, 3)).astype(np.float32),
               np.full((size, size), 2.0, dtype=np.float32))]
    eye = Eye(Wavefront({7: 0.12, 8: -0.08, 12: 0.05}, 4.0), chromatic="none")
    # every plane at full resolution: a coarse pyramid level would see 1 px as half its pixel
    options = dict(focus_distance_m=2.0, method=method, overscan_px=margin, progress=False,
                   subapertures=1, level_tolerance=0.0)
    plain = vrr.simulate(rgb, depth, eye, behind=behind, **options)
    # the input rendered 1' right and 0.5' up (2 columns right, 1 row up)
    def roll(a):
        return np.roll(a, (-1, 2), axis=(0, 1))

    moved_in = [roll(rgb), roll(depth)]
    moved_behind = [(roll(c), roll(d)) for c, d in behind]
    moved = vrr.simulate(*moved_in, eye, view_shift_arcmin=(1.0, -0.5), behind=moved_behind,
                         **options)
    inner = (slice(12, -12), slice(12, -12))  # away from the rolled-in border
    # what the eye sees does not depend on how the input was rendered
    assert np.abs(moved - plain)[inner].max() < SHIFT_TOL * float(plain.mean())
    # without view_shift_arcmin the frame is the shifted input blurred: moved by 2 px
    unshifted = vrr.simulate(*moved_in, eye, behind=moved_behind, **options)
    assert np.abs(unshifted - plain)[inner].max() > 0.1 * float(plain.mean())


def test_a_bad_view_shift_is_refused_by_name():
    rgb = np.zeros((16, 16, 3), dtype=np.float32)
    depth = np.ones((16, 16), dtype=np.float32)
    eye = Eye(Wavefront({}, 4.0))
    with pytest.raises(ValueError, match="view_shift_arcmin"):
        vrr.simulate(rgb, depth, eye, focus_distance_m=1.0, view_shift_arcmin=(1.0,))
