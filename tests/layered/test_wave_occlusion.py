"""The wave path with occlusion against the exact pupil integral (diffraction included).

A card 1 D nearer than the wall the eye focuses on covers the left half of the frame; both are
textured along the columns only, so the exact image of a row is a sum of line-spread functions
(:func:`vrr.layered.reference.wave_edge_lines`): each wall point's light passes the pupil minus
the card's shadow, with its diffraction. vrr composites wave PSFs (``method="wave"`` and the
default ``"auto"``) with the card's blurred coverage; near the edge that is the approximation
the layered method makes, so it must come close to the exact integral and far closer than the
RAYS sum.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import PITCH_ARCMIN, PUPIL_MM, psnr
from vrr import Eye, Wavefront
from vrr.layered import simulate
from vrr.layered.reference import wave_edge_lines
from vrr.pointspread import psf

CARD_M, WALL_M = 0.5, 1.0
WIDTH, ROWS = 160, 8
EDGE = WIDTH // 2
#: the card's blur radius is 0.5 · 3 mm · 1 D = 5.2′ = 10.3 px: the band holds the edge's reach
BAND = slice(EDGE - 24, EDGE + 24)
#: occlusion + behind against the exact wave integral. The layered method blocks each wall
#: point's light by the blurred card coverage instead of by the shadow on its own pupil, and
#: ignores the diffraction by that shadow's edge: measured 39.6 dB (wave and auto); geometric
#: PSFs, which lack the diffraction, score 28 dB, the RAYS sum 23 dB. 36 dB fails all of those.
WAVE_BEHIND_PSNR_DB = 36.0
#: the RAYS sum spreads the card over the wall without dimming it: far below
SUM_GAP_DB = 8.0


@pytest.fixture(scope="module")
def edge_scene():
    rng = np.random.default_rng(20261215)
    wall = np.repeat(0.2 + 0.6 * rng.random(WIDTH // 4 + 1), 4)[:WIDTH]
    card = np.repeat(0.3 + 0.6 * rng.random(WIDTH // 6 + 1), 6)[:WIDTH]
    on_card = np.arange(WIDTH) < EDGE
    wall_lines, card_line = wave_edge_lines(
        on_card, width=WIDTH, card_m=CARD_M, wall_m=WALL_M, pupil_diameter_mm=PUPIL_MM,
        wavelength_nm=555.0, pitch_arcmin=PITCH_ARCMIN)
    n = card_line.size
    truth = np.zeros(WIDTH + n)
    for col in range(WIDTH):  # place each point's line centred on its column
        truth[col : col + n] += wall[col] * wall_lines[col]
        if on_card[col]:
            truth[col : col + n] += card[col] * card_line
    truth = truth[n // 2 : n // 2 + WIDTH]

    def image(row):
        return np.broadcast_to(row[None, :, None], (ROWS, WIDTH, 3)).astype(np.float32)

    front = image(np.where(on_card, card, wall))
    depth = np.broadcast_to(np.where(on_card, CARD_M, WALL_M), (ROWS, WIDTH)).astype(np.float32)
    behind = [(image(np.where(on_card, wall, 0.0)),
               np.broadcast_to(np.where(on_card, WALL_M, np.inf), (ROWS, WIDTH))
               .astype(np.float32))]
    return front, depth, behind, truth


def scores(edge_scene, method):
    front, depth, behind, truth = edge_scene
    eye = Eye(Wavefront({}, PUPIL_MM), chromatic=False)

    def kernels(d):
        # one wavelength (the reference's 555 nm) serves all three channels
        return np.stack([psf(eye, defocus_dpt=d, method=method)] * 3)

    out = {}
    for name, kwargs in (("sum", dict(compositing="sum")), ("behind", dict(behind=behind))):
        image = simulate(front, depth, eye, focus_distance_m=WALL_M, kernels=kernels, **kwargs)
        out[name] = psnr(image[ROWS // 2, BAND, 1], truth[BAND])
    return out


@pytest.mark.parametrize("method", ["wave", "auto"])
def test_wave_occlusion_matches_the_exact_pupil_integral(edge_scene, method):
    result = scores(edge_scene, method)
    assert result["behind"] > WAVE_BEHIND_PSNR_DB, result
    assert result["behind"] > result["sum"] + SUM_GAP_DB, result


def test_reference_conserves_light_and_knows_the_shadow():
    on_card = np.arange(WIDTH) < EDGE
    wall_lines, card_line = wave_edge_lines(
        on_card, width=WIDTH, card_m=CARD_M, wall_m=WALL_M, pupil_diameter_mm=PUPIL_MM,
        wavelength_nm=555.0, pitch_arcmin=PITCH_ARCMIN)
    assert card_line.sum() == pytest.approx(1.0, abs=1e-3)  # the field holds the defocused card
    through = wall_lines.sum(axis=1)
    # far from the edge a wall point is either fully seen or fully hidden; half at the edge
    assert through[-1] == pytest.approx(1.0, abs=1e-3) and through[0] < 1e-9
    assert through[EDGE - 1] < 0.5 < through[EDGE]
    assert np.all(np.diff(through) >= -1e-12)  # the shadow recedes monotonically
