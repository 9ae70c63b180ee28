"""Peeled layers that found nothing behind an opaque backdrop: no environment leaks past edges."""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from vrr.layered.escaped import colour_escaped, near_environment
from vrr.optics.eye import Eye
from vrr.optics.wavefront import Wavefront

#: Two behind layers that differ only where no ray of the eye can see (behind the opaque
#: backdrop) must give the same frame: float32 round-off, relative to the frame's mean.
SAME_TOL = 1e-5


def _scene(rng, size=96):
    """A card at 0.5 m over a backdrop at 3 m; the peel finds the backdrop behind the card and
    nothing (the black environment) behind the backdrop."""
    front = rng.random((size, size, 3)).astype(np.float32)
    depth = np.full((size, size), 3.0, dtype=np.float32)
    depth[30:66, 28:70] = 0.5
    backdrop = rng.random((size, size, 3)).astype(np.float32)
    under = depth < 1.0
    behind_rgb = np.where(under[..., None], backdrop, 0.0).astype(np.float32)
    behind_depth = np.where(under, 3.0, np.inf).astype(np.float32)
    return front, depth, behind_rgb, behind_depth


def test_an_escaped_layer_takes_the_surfaces_colour_unless_the_sky_is_near(rng):
    front, depth, b_rgb, b_depth = _scene(rng)
    before = b_rgb.copy()
    rgb = colour_escaped(front, depth, b_rgb, b_depth, near_environment(depth, 10.0))
    escaped = ~np.isfinite(b_depth)
    assert np.array_equal(rgb[escaped], front[escaped])
    assert np.array_equal(rgb[~escaped], b_rgb[~escaped])  # the peeled surfaces are kept
    assert np.array_equal(b_rgb, before)  # the input is not changed
    # a strip of sky in the front layer: escaped pixels within reach of it keep the sky's
    # colour (black here), those farther take the surface's
    depth[:, :6] = np.inf
    b_depth[:, :6] = np.inf
    rgb = colour_escaped(front, depth, b_rgb, b_depth, near_environment(depth, 10.0))
    rows = slice(0, 30)  # above the card: the backdrop in front, nothing behind it
    assert (rgb[rows, 6:16] == 0).all() and np.array_equal(rgb[rows, 17:28], front[rows, 17:28])
    assert (rgb[:, :6] == 0).all()  # behind the sky itself there is nothing to colour


@pytest.mark.parametrize("focus_m, subapertures", [(3.0, "auto"), (3.0, 1), (0.5, "auto")])
def test_what_lies_behind_an_opaque_backdrop_does_not_show(rng, focus_m, subapertures):
    # without the escaped pixels' colour the black environment leaked past the blurred card's
    # edge through the sub-apertures' correction: 1.05e-3 of the mean with the backdrop in
    # focus (3.6e-7 with one aperture, none focused on the card; measured)
    front, depth, b_rgb, b_depth = _scene(rng)
    eye = Eye(Wavefront({7: 0.1, 12: 0.05}, 5.0), chromatic="none")
    options = dict(focus_distance_m=focus_m, method="geometric", overscan_px=16,
                   progress=False, subapertures=subapertures)
    black = vrr.simulate(front, depth, eye, behind=[(b_rgb, b_depth)], **options)
    # the same, with the backdrop's own colour (instead of black) behind the backdrop
    continued = [(np.where(np.isinf(b_depth)[..., None], front, b_rgb), b_depth)]
    same = vrr.simulate(front, depth, eye, behind=continued, **options)
    assert np.abs(black - same).max() < SAME_TOL * float(same.mean())


def test_a_deeper_layer_tells_the_sky_by_the_visible_layer(rng):
    # a third layer: the card at 0.5 m, the backdrop found behind it, and nothing behind the
    # backdrop. The second behind layer escaped everywhere behind the backdrop; with no sky in
    # view it takes the first behind layer's colour there, though that layer is itself
    # infinite (escaped) all around the card
    front, depth, b_rgb, b_depth = _scene(rng)
    deeper_rgb = np.zeros_like(b_rgb)
    deeper_depth = np.full(depth.shape, np.inf, dtype=np.float32)
    reach = 30.0  # more than half the card's side
    rgb = colour_escaped(b_rgb, b_depth, deeper_rgb, deeper_depth,
                         near_environment(depth, reach))
    under = np.isfinite(b_depth)
    assert np.array_equal(rgb[under], b_rgb[under])
    # judged by the layer in front of it, its infinite pixels all around look like sky
    alone = colour_escaped(b_rgb, b_depth, deeper_rgb, deeper_depth,
                           near_environment(b_depth, reach))
    assert (alone[under] == 0).all()
