"""Occluding edges, and that what lies behind a surface shows only past its edges.

A continuous surface (a ground spanning many planes) has no occluding edge, so nothing behind it
can be seen through any part of the pupil (:mod:`vrr.layered.edges`): whatever the behind layer
says there must not change the image, with one aperture or with sub-apertures, whose off-axis
cells displace the ground's planes apart by their parallax.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import distance_transform_edt
from scipy.signal import fftconvolve

from tests.helpers import PUPIL_MM, texture
from vrr import Eye, Wavefront
from vrr.layered import simulate
from vrr.layered.edges import (
    EDGE_BLOCK_PX,
    SELF_OCCLUSION_DPT,
    OpenDistance,
    edge_distance_px,
    occluding_edges,
)
from vrr.layered.pipeline import planes_for, sharp_vergence_dpt
from vrr.layered.planes import split
from vrr.pointspread import psf

#: A continuous ground against its plane-by-plane linear blur, normalised: the pyramid levels'
#: error (tolerance 0.02 of a frequency's amplitude) on values <= 1 stays below this; the
#: self-blocking of the ground's own planes that the edge rule removes was 0.02 on this ground.
GROUND_ATOL = 1e-2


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


def test_open_distance_is_a_lower_bound_of_the_euclidean_distance():
    rng = np.random.default_rng(11)
    v = rng.uniform(2.0, 4.0, (61, 83))
    v[rng.random(v.shape) < 0.004] = 0.5  # a few far pixels, where the front hides nothing
    opening = OpenDistance(v)
    for hiding in (1.0, 3.0):
        exact = distance_transform_edt(~(v < hiding))
        blocks = opening.blocks(hiding)
        bound = np.repeat(np.repeat(blocks, EDGE_BLOCK_PX, 0), EDGE_BLOCK_PX, 1)[:61, :83]
        assert np.all(bound <= exact)
        assert np.all(exact - bound <= 2.0 * EDGE_BLOCK_PX * np.sqrt(2.0))
    assert np.all(np.isinf(opening.blocks(0.1)))  # nothing lies farther than 0.1 D


def test_nothing_behind_a_continuous_ground_is_seen():
    # a ground spanning 1 .. 5 D from the top row to the bottom (0.06 D per row, like the
    # bundled road's), focused at 2 m, with "sky" behind it (the depth-peeled second layer)
    rows, cols = 64, 48
    vergence = np.linspace(1.0, 5.0, rows)[:, None] * np.ones((1, cols))
    focus_m = 0.5
    depth = (1.0 / vergence).astype(np.float32)
    ground = texture(np.random.default_rng(3), (rows, cols)).astype(np.float32)
    far = np.full((rows, cols), 1e3, dtype=np.float32)
    eye = Eye(Wavefront({}, PUPIL_MM), chromatic=False)
    view = dict(focus_distance_m=focus_m, method="geometric", progress=False)
    images = {}
    for k in (1, 3):
        for sky in (0.0, 1.0):
            behind = [(np.full_like(ground, sky), far)]
            images[k, sky] = simulate(ground, depth, eye, subapertures=k, behind=behind, **view)
        np.testing.assert_array_equal(images[k, 0.0], images[k, 1.0], err_msg=f"K = {k}")
    # no ray of the pupil meets the ground twice: the image is each plane's share blurred by
    # its PSF, normalised by the blurred shares (the foreshortening through each pupil point)
    truth = _linear_blur(ground, vergence, eye, focus_m)
    inner = np.s_[16:-16, 16:-16]  # (beyond the largest PSF's radius of the frame's edge)
    for k in (1, 3):
        np.testing.assert_allclose(images[k, 0.0][inner], truth[inner], atol=GROUND_ATOL,
                                   err_msg=f"K = {k}")


def test_nothing_behind_a_ground_is_seen_past_the_edge_of_a_card_standing_on_it():
    # the ground above with a card nearer than all of it by more than the self-occlusion
    # tolerance: the card's edges are occluding edges, but of the card, and no ray passes the
    # ground to the sky behind it there (vrr.layered.edges: the ground hides it everywhere)
    rows, cols = 64, 48
    vergence = np.linspace(1.0, 5.0, rows)[:, None] * np.ones((1, cols))
    card = np.s_[20:34, 14:30]
    ground_v = vergence.copy()
    vergence[card] = ground_v.max() + 2.0 * SELF_OCCLUSION_DPT
    depth = (1.0 / vergence).astype(np.float32)
    rng = np.random.default_rng(5)
    front = texture(rng, (rows, cols)).astype(np.float32)
    ground = texture(rng, (rows, cols)).astype(np.float32)
    eye = Eye(Wavefront({}, PUPIL_MM), chromatic=False)
    view = dict(focus_distance_m=0.5, method="geometric", progress=False)
    assert occluding_edges(vergence).any()
    for k in (1, 3):
        images = []
        for sky in (0.0, 1.0):
            # behind the card its ground, behind the ground the sky
            behind_rgb = np.full((rows, cols, 3), sky, dtype=np.float32)
            behind_rgb[card] = ground[card]
            behind_depth = np.full((rows, cols), 1e3, dtype=np.float32)
            behind_depth[card] = (1.0 / ground_v[card]).astype(np.float32)
            behind = [(behind_rgb, behind_depth)]
            images.append(simulate(front, depth, eye, subapertures=k, behind=behind, **view))
        np.testing.assert_array_equal(images[0], images[1], err_msg=f"K = {k}")


def _linear_blur(rgb, vergence, eye, focus_m, pad=40):
    planes = planes_for(eye, focus_m, max_dpt=float(vergence.max()))
    sharp = sharp_vergence_dpt(eye, focus_m)
    lower, t = split(vergence, planes)
    colour, cover = np.zeros(rgb.shape), np.zeros(vergence.shape)
    edge = np.s_[pad:-pad, pad:-pad]
    for j, plane in enumerate(planes):
        share = np.where(lower == j, 1.0 - t, 0.0) + np.where(lower + 1 == j, t, 0.0)
        if not share.any():
            continue
        kernel = psf(eye, defocus_dpt=round(float(plane) - sharp, 9), method="geometric")
        kernel = kernel if kernel.ndim == 2 else kernel[0]
        w = np.pad(share, pad, mode="edge")
        c = np.pad(rgb, ((pad, pad), (pad, pad), (0, 0)), mode="edge")
        for ch in range(3):
            colour[..., ch] += fftconvolve(w * c[..., ch], kernel, mode="same")[edge]
        cover += fftconvolve(w, kernel, mode="same")[edge]
    return colour / cover[..., None]
