"""The sub-apertures' correction computed on crops around partial occlusions
(:mod:`vrr.layered.crops`) against the same correction over the whole frame.

The scene: a textured wall at 1 m, a card 1 D nearer over a strip at its left, the wall behind
the card as the behind layer; an eye with coma and astigmatism focused on the wall, so the wall
seen past the blurred card's edge varies across the pupil and ``"auto"`` takes the cells. With
a caller's own PSFs (analytic disks) the cells' correction is added to the full pupil's
composite both ways, so the crops change only where the correction is computed.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import PITCH_ARCMIN, PUPIL_MM, disk_kernels
from vrr import Eye, Wavefront
from vrr.layered import simulate, subapertures
from vrr.layered.crops import bracket_crops
from vrr.layered.pipeline import planes_for, sharp_vergence_dpt
from vrr.layered.subapertures import hidden_reach_px, plane_spreads_px

CARD_M, WALL_M = 0.5, 1.0
HEIGHT, WIDTH = 64, 224
#: the card covers the columns left of this
CARD_COLUMNS = 24
#: On a level twice as coarse the correction keeps at least this share of its energy right
#: (rms of its error against the fine level's over rms of the fine correction): its band is as
#: wide as the card's blur, 0.5 · 3 mm · 1 D = 10 px, so sampled every 2 px it loses little of
#: its envelope but some of the wall's 4-px texture that it carries; measured 0.09 (a zero or
#: misplaced correction scores 1 or more).
COARSE_SHARE = 0.5
#: Composites of values <= 1 in float32, 9 cells summed: a few float32 ulps of 1 (as
#: test_subapertures).
FLOAT32_ATOL = 1e-5


def _eye() -> Eye:
    return Eye(Wavefront({7: 0.6, 3: 0.3}, PUPIL_MM), chromatic=False)


@pytest.fixture(scope="module")
def strip():
    rng = np.random.default_rng(20261222)
    wall = (0.1 + 0.8 * np.kron(rng.random((HEIGHT // 4, WIDTH // 4, 3)),
                                np.ones((4, 4, 1)))).astype(np.float32)
    card = (0.3 + 0.6 * np.kron(rng.random((HEIGHT // 8, WIDTH // 8, 3)),
                                np.ones((8, 8, 1)))).astype(np.float32)
    on_card = np.zeros((HEIGHT, WIDTH), dtype=bool)
    on_card[:, :CARD_COLUMNS] = True
    front = np.where(on_card[..., None], card, wall)
    depth = np.where(on_card, CARD_M, WALL_M).astype(np.float32)
    behind = [(np.where(on_card[..., None], wall, 0).astype(np.float32),
               np.where(on_card, WALL_M, np.inf).astype(np.float32))]
    return front, depth, behind


def _interiors(depth) -> np.ndarray:
    eye = _eye()
    sharp = sharp_vergence_dpt(eye, WALL_M)
    planes = planes_for(eye, WALL_M)
    spread, radius = plane_spreads_px(eye, planes, sharp, pitch_arcmin=PITCH_ARCMIN)
    crops = bracket_crops(1.0 / depth.astype(np.float64), planes, radius,
                          hidden_reach_px(planes, spread, radius))
    inside = np.zeros(depth.shape, dtype=bool)
    for _, (r0, r1, c0, c1) in crops:
        inside[r0:r1, c0:c1] = True
    return inside


def test_the_correction_on_crops_is_the_whole_frames(strip, monkeypatch):
    monkeypatch.setattr(subapertures, "AUTO_LEVEL", 0)  # (the coarse level: the next test)
    front, depth, behind = strip
    view = dict(focus_distance_m=WALL_M, behind=behind, kernels=disk_kernels,
                pitch_arcmin=PITCH_ARCMIN, progress=False)
    eye = _eye()
    inside = _interiors(depth)
    # the crops hold the card's edge and leave out the wall beyond the blur's reach of it
    assert inside[:, CARD_COLUMNS - 1].all() and inside[:, CARD_COLUMNS].all()
    assert not inside[:, -1].any()
    local = simulate(front, depth, eye, subapertures="auto", **view)
    whole = simulate(front, depth, eye, subapertures=subapertures.AUTO_GRID, **view)
    one = simulate(front, depth, eye, subapertures=1, **view)
    assert np.max(np.abs(whole - one)) > 100 * FLOAT32_ATOL  # (the cells change the edge)
    np.testing.assert_allclose(local, whole, atol=FLOAT32_ATOL)
    # outside the crops the correction is not computed: the one-aperture image, to the bit
    np.testing.assert_array_equal(local[~inside], one[~inside])


def test_with_nothing_to_occlude_auto_is_one_aperture_to_the_bit(strip):
    front, _, _ = strip
    ramp = np.linspace(0.8, 1.25, WIDTH, dtype=np.float32)[None, :]
    tilted = np.broadcast_to(ramp, (HEIGHT, WIDTH)).copy()  # one surface spanning planes
    view = dict(focus_distance_m=WALL_M, method="geometric", progress=False)
    np.testing.assert_array_equal(simulate(front, tilted, _eye(), subapertures="auto", **view),
                                  simulate(front, tilted, _eye(), subapertures=1, **view))


def test_on_a_coarser_level_the_correction_stays_close(strip, monkeypatch):
    front, depth, behind = strip
    view = dict(focus_distance_m=WALL_M, behind=behind, kernels=disk_kernels,
                pitch_arcmin=PITCH_ARCMIN, progress=False)
    eye = _eye()
    one = simulate(front, depth, eye, subapertures=1, **view)
    by_level = {}
    for level in (0, 1):
        monkeypatch.setattr(subapertures, "AUTO_LEVEL", level)
        by_level[level] = simulate(front, depth, eye, subapertures="auto", **view)
    fine = by_level[0] - one
    error = by_level[1] - by_level[0]
    assert np.sqrt(np.mean(error**2)) < (1.0 - COARSE_SHARE) * np.sqrt(np.mean(fine**2))
