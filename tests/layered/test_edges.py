"""Occluding edges, and that what lies behind a surface shows only past its edges.

A continuous surface (a ground spanning many planes) has no occluding edge, so nothing behind it
can be seen through any part of the pupil (:mod:`vrr.layered.edges`): whatever the behind layer
says there must not change the image, with one aperture or with sub-apertures, whose off-axis
cells displace the ground's planes apart by their parallax.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import distance_transform_edt

from tests.helpers import PUPIL_MM, texture
from vrr import Eye, Wavefront
from vrr.layered import simulate
from vrr.layered.edges import EDGE_BLOCK_PX, SELF_OCCLUSION_DPT, edge_distance_px, occluding_edges


def test_edges_are_the_nearer_side_of_jumps_and_not_slopes():
    ramp = np.tile(np.linspace(1.0, 1.0 + 0.4 * SELF_OCCLUSION_DPT * 63, 64), (8, 1))
    assert not occluding_edges(ramp).any()  # 0.4 x the tolerance per pixel: a slope
    step = np.full((8, 64), 1.0)
    step[:, 40:] = 1.0 + SELF_OCCLUSION_DPT  # nearer on the right
    edges = occluding_edges(step)
    assert edges[:, 40].all() and edges.sum() == 8
    assert not occluding_edges(step, jump_dpt=1.01 * SELF_OCCLUSION_DPT).any()


def test_edge_distance_is_a_lower_bound_of_the_euclidean_distance():
    rng = np.random.default_rng(7)
    v = np.ones((61, 83))
    v[rng.random(v.shape) < 0.003] = 5.0  # isolated near pixels: each is an edge
    edges = occluding_edges(v)
    exact = distance_transform_edt(~edges)
    bound = edge_distance_px(v)
    assert np.all(bound <= exact)
    # and tight: within two blocks' diagonal of the exact distance
    assert np.all(exact - bound <= 2.0 * EDGE_BLOCK_PX * np.sqrt(2.0))
    assert np.all(np.isinf(edge_distance_px(np.ones((9, 9)))))


def test_nothing_behind_a_continuous_ground_is_seen():
    # a ground spanning 1 .. 5 D from the top row to the bottom (0.06 D per row, like the
    # bundled road's), focused at 2 m, with "sky" behind it (the depth-peeled second layer)
    rows, cols = 64, 48
    vergence = np.linspace(1.0, 5.0, rows)[:, None] * np.ones((1, cols))
    depth = (1.0 / vergence).astype(np.float32)
    ground = texture(np.random.default_rng(3), (rows, cols)).astype(np.float32)
    far = np.full((rows, cols), 1e3, dtype=np.float32)
    eye = Eye(Wavefront({}, PUPIL_MM), chromatic=False)
    view = dict(focus_distance_m=0.5, method="geometric", progress=False)
    images = {}
    for k in (1, 3):
        for sky in (0.0, 1.0):
            behind = [(np.full_like(ground, sky), far)]
            images[k, sky] = simulate(ground, depth, eye, subapertures=k, behind=behind, **view)
        np.testing.assert_array_equal(images[k, 0.0], images[k, 1.0], err_msg=f"K = {k}")
