"""Sub-apertures for any PSF and the automatic choice, against the ray gather's true occlusion.

The scene is test_occlusion's: a textured card at 0.5 m over the left half of a wall at 1 m,
with the wall behind the card as the behind layer; the truth is
:func:`vrr.layered.reference.ray_gather` (pupil rays against the two textured planes).
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import PITCH_ARCMIN, PUPIL_MM, psnr
from tests.layered.test_occlusion import (  # noqa: F401
    BAND,
    BETWEEN_M,
    CARD_M,
    WALL_M,
    partial_occlusion_truth,
    scene,
)
from vrr import Eye, Wavefront
from vrr.layered import simulate, subapertures
from vrr.layered.pipeline import planes_for, sharp_vergence_dpt
from vrr.layered.reference import ray_gather
from vrr.layered.subapertures import (
    AUTO_GRID,
    VARYING_PX,
    auto_grid,
    cell_spread_px,
    correction_levels,
    hideable_planes,
)

#: Composites of values <= 1 summed in float32 (9 cells): a few float32 ulps of 1.
FLOAT32_ATOL = 1e-5
#: Geometric cells sum to the engine's full geometric PSF only within their ray grids'
#: difference (L1 1e-3 .. 2e-2 of the PSF, measured): an image value <= 1 moves by less.
GEOMETRIC_ATOL = 2e-3
#: Focused between card and wall with wave PSFs, the 3 x 3 cells must gain at least this in
#: the band over one aperture. The truth is geometric (the ray gather): the wave PSFs'
#: diffraction (and the luminance mode's chromatic blur) already differ from it (one
#: aperture: geometric 34.9 dB, wave 32.6, luminance 30.4), which bounds the gain; measured
#: wave 32.6 -> 34.7 dB, luminance 30.4 -> 31.5 (geometric 34.9 -> 40.5). No correction, or
#: one of the wrong sign, gains nothing or loses.
WAVE_GAIN_DB = 0.5
#: The coarse pupil grid's samples in a cell reach 0.86-0.92 of the cell's own extent (their
#: centres lie half a sample inside it), so a plane's level is checked this far either side of
#: where the analytic cell PSF's radius is one level-pixel.
LEVEL_MARGIN = 1.25
#: With spherical aberration whose cells' centroids spread 0.76 px, focused on a wall of 2-px
#: texture behind a card 1 D nearer, "auto" must gain at least this over one aperture in the
#: band against the aberrated ray gather (512 rays): measured +4.8 dB (+4.9 with the whole
#: correction at full resolution). With a 1 px spread threshold (before) "auto" took no cells
#: and gained nothing; with the wall on a level twice as coarse because the full pupil blurs
#: it over 6 px (a cell under 2), +1.7 dB (1024 rays).
ABERRATED_GAIN_DB = 3.0


def _eye(**kw):
    return Eye(Wavefront({}, PUPIL_MM), chromatic=kw.pop("chromatic", False), **kw)


def test_with_nothing_to_occlude_subapertures_change_nothing(scene):  # noqa: F811
    # a single surface (the wall alone, tilted in depth so it spans planes): every composite
    # is linear in its PSFs, so the cells' correction vanishes and wave PSFs come back as they
    # are, to float32 round-off
    front, depth, _, _ = scene
    ramp = np.linspace(0.8, 1.25, depth.shape[1], dtype=np.float32)[None, :]
    tilted = np.broadcast_to(ramp, depth.shape).copy()
    for eye, method, atol in ((_eye(chromatic="luminance"), "wave", FLOAT32_ATOL),
                              (_eye(), "geometric", GEOMETRIC_ATOL)):
        view = dict(focus_distance_m=BETWEEN_M, method=method)
        one = simulate(front, tilted, eye, subapertures=1, **view)
        three = simulate(front, tilted, eye, subapertures=3, **view)
        np.testing.assert_allclose(three, one, atol=atol, err_msg=method)


def test_cells_spread_by_the_aberrations_not_by_defocus():
    # an aberration-free pupil of radius R, defocus D: rays land at D u, radius D R (rad);
    # that is all parallax of a focus change, which the spread leaves out; astigmatism moves
    # the cells apart
    eye = _eye()
    pitch = PITCH_ARCMIN * np.pi / 10800
    spread, radius = cell_spread_px(eye, 1.0, pitch_arcmin=PITCH_ARCMIN)
    assert radius == pytest.approx(1.0 * PUPIL_MM / 2 * 1e-3 / pitch, rel=0.05)
    assert spread < 1e-9
    astigmatic = Eye(Wavefront({3: 0.5}, PUPIL_MM), chromatic=False)
    assert cell_spread_px(astigmatic, 0.0, pitch_arcmin=PITCH_ARCMIN)[0] > 3 * VARYING_PX


def test_auto_chooses_subapertures_only_where_they_are_needed(scene):  # noqa: F811
    front, depth, _, _ = scene
    vergence = 1.0 / depth.astype(np.float64)
    coma = Eye(Wavefront({7: 0.6, 3: 0.3}, PUPIL_MM), chromatic=False)
    for eye, focus, expected in ((coma, WALL_M, AUTO_GRID), (coma, BETWEEN_M, AUTO_GRID),
                                 (_eye(), CARD_M, 1), (_eye(), WALL_M, 1), (_eye(), BETWEEN_M, 1)):
        # the aberration-free eye sees the hidden wall alike through every cell but for the
        # parallax of defocus (module notes); focused on the card that card is sharp besides
        planes = planes_for(eye, focus)
        assert auto_grid(eye, vergence, planes, sharp_vergence_dpt(eye, focus),
                         pitch_arcmin=PITCH_ARCMIN) == expected, (eye.wavefront, focus)
    flat = np.full_like(vergence, 1.0 / WALL_M)
    assert auto_grid(coma, flat, planes_for(coma, WALL_M), sharp_vergence_dpt(coma, WALL_M)) == 1


def test_auto_is_the_grid_it_chooses(scene, monkeypatch):  # noqa: F811
    # (on full resolution; its coarser level is checked in tests/layered/test_crops.py)
    monkeypatch.setattr(subapertures, "AUTO_LEVEL", 0)
    front, depth, behind, _ = scene
    coma = Eye(Wavefront({7: 0.6, 3: 0.3}, PUPIL_MM), chromatic=False)
    view = dict(focus_distance_m=WALL_M, method="geometric", behind=behind)
    # "auto" adds the cells' correction to the full pupil's composite on crops around the
    # card's edge (tests/layered/test_crops.py): the full geometric PSF is the cells' sum
    # within their ray grids' difference
    np.testing.assert_allclose(simulate(front, depth, coma, subapertures="auto", **view),
                               simulate(front, depth, coma, subapertures=AUTO_GRID, **view),
                               atol=GEOMETRIC_ATOL)
    plain = _eye()
    np.testing.assert_array_equal(simulate(front, depth, plain, subapertures="auto", **view),
                                  simulate(front, depth, plain, subapertures=1, **view))
    # the default is auto
    np.testing.assert_array_equal(simulate(front, depth, coma, **view),
                                  simulate(front, depth, coma, subapertures="auto", **view))


def test_wave_and_luminance_psfs_gain_from_subapertures_too(scene):  # noqa: F811
    front, depth, behind, _ = scene
    truth = partial_occlusion_truth(front, depth, behind)
    for eye in (_eye(), _eye(chromatic="luminance")):
        scores = {}
        for grid in (1, 3):
            out = simulate(front, depth, eye, focus_distance_m=BETWEEN_M, method="wave",
                           subapertures=grid, behind=behind)
            assert np.all(np.isfinite(out))
            scores[grid] = psnr(out[BAND], truth[BAND])
        assert scores[3] > scores[1] + WAVE_GAIN_DB, (eye.chromatic, scores)


def test_cells_share_one_plane_loop_to_the_bit(scene, monkeypatch):  # noqa: F811
    # the cells (and their summed PSFs' composite, for "auto") are blurred in one plane loop
    # that makes each plane's arrays, pull-push fill and forward transforms once; against one
    # loop per cell (what a plane-set mismatch falls back to) nothing may change
    from vrr.layered import compositing

    front, depth, behind, _ = scene
    coma = Eye(Wavefront({7: 0.6, 3: 0.3}, PUPIL_MM), chromatic=False)
    views = [dict(focus_distance_m=WALL_M, method="geometric", behind=behind, subapertures=3),
             dict(focus_distance_m=WALL_M, method="wave", behind=behind, subapertures="auto")]
    shared = [simulate(front, depth, coma, **view) for view in views]
    apart = iter(range(10**6))
    monkeypatch.setattr(compositing, "_shape_of", lambda blurs: next(apart))
    for view, image in zip(views, shared, strict=True):
        np.testing.assert_array_equal(simulate(front, depth, coma, **view), image)


def test_the_correction_keeps_planes_a_cell_blurs_less_than_a_coarse_pixel_on_their_level():
    # aberration-free pupil of radius R: the centre cell of 3 x 3 is a square of side 2R/3,
    # whose rays land over a square of side 2R/3 |D| (rad): radius sqrt(2) R/3 |D|, and no
    # cell of 3 x 3 is sharper (on finer grids the cells the pupil's rim cuts are). A plane
    # blurred over less than one pixel of level L (2**L px) keeps the level its MTF allows
    pitch = PITCH_ARCMIN * np.pi / 10800
    radius_px_per_dpt = np.sqrt(2.0) * PUPIL_MM / 2 * 1e-3 / 3 / pitch
    for level in (1, 2):
        edge_dpt = 2**level / radius_px_per_dpt
        defocus = [0.0, edge_dpt / LEVEL_MARGIN, LEVEL_MARGIN * edge_dpt, -LEVEL_MARGIN * edge_dpt]
        assert list(correction_levels(_eye(), defocus, level, grid=3,
                                      pitch_arcmin=PITCH_ARCMIN)) == [0, 0, level, level]
    # spherical aberration near its focus: the full pupil's PSF is 6 px across the radius but
    # a cell's is under 2 px, so the sharp wall is not convolved on a coarser level
    aberrated = Eye(Wavefront({12: 0.05}, PUPIL_MM), chromatic=False)
    assert cell_spread_px(aberrated, 0.0, grid=3, pitch_arcmin=PITCH_ARCMIN)[1] > 2 * 2
    assert list(correction_levels(aberrated, [0.0, 1.0], 1, grid=3,
                                  pitch_arcmin=PITCH_ARCMIN)) == [0, 1]


def _ray_angles(eye):
    """``ray_gather``'s ``ray_angles`` for ``eye``: its wavefront's slopes at each pupil point
    with the layer's defocus, signed as the thin lens's ``u · defocus``."""
    from vrr.pointspread.polynomial import TensorPolynomial
    from vrr.pointspread.request import PSFRequest

    def slopes(points_m, defocus_dpt):
        poly = TensorPolynomial(PSFRequest.from_optics(
            eye, defocus_dpt=defocus_dpt, pitch_arcmin=PITCH_ARCMIN, method="geometric").wavefront)
        return np.stack(poly.point_slopes(points_m[:, 0] * 1e3, points_m[:, 1] * 1e3), axis=-1)

    probe = np.array([[1e-3, 0.0]])
    sign = np.sign((slopes(probe, 1.0) - slopes(probe, 0.0))[0, 0])  # per D, vs u = 1 mm
    return lambda points_m, defocus_dpt: sign * slopes(points_m, defocus_dpt)


def test_auto_takes_the_cells_for_a_sharp_surface_an_aberrated_pupil_sees_partly():
    # a card 1 D in front of a finely textured wall, focused on the wall, through a pupil with
    # a little spherical aberration (3 x 3 cells see the wall 0.76 px apart, rotationally
    # symmetric, so the pupil's axes need no convention): the truth is the ray gather with the
    # eye's own ray slopes
    height, width = 64, 96
    rng = np.random.default_rng(20261222)
    wall = (0.1 + 0.8 * np.kron(rng.random((height // 2, width // 2, 3)),
                                np.ones((2, 2, 1)))).astype(np.float32)
    card = (0.4 + 0.5 * np.kron(rng.random((height // 8, width // 8, 3)),
                                np.ones((8, 8, 1)))).astype(np.float32)
    coverage = np.zeros((height, width))
    coverage[:, : width // 2] = 1.0
    on_card = coverage[..., None] > 0
    front = np.where(on_card, card, wall)
    depth = np.where(coverage > 0, CARD_M, WALL_M).astype(np.float32)
    behind = [(np.where(on_card, wall, 0).astype(np.float32),
               np.where(coverage > 0, WALL_M, np.inf).astype(np.float32))]
    eye = Eye(Wavefront({12: 0.05}, PUPIL_MM), chromatic=False)
    # (a little: 3 x 3 cells see the wall under a pixel apart, the default grid's more)
    assert VARYING_PX <= cell_spread_px(eye, 0.0, grid=3, pitch_arcmin=PITCH_ARCMIN)[0] < 1.0
    assert cell_spread_px(eye, 0.0, pitch_arcmin=PITCH_ARCMIN)[0] >= VARYING_PX
    truth = ray_gather([(CARD_M, card, coverage), (WALL_M, wall, np.ones_like(coverage))],
                       pupil_diameter_mm=PUPIL_MM, sharp_dpt=1 / WALL_M,
                       pitch_arcmin=PITCH_ARCMIN, samples=512, ray_angles=_ray_angles(eye))
    band = (slice(16, height - 16), slice(width // 2 - 16, width // 2 + 16))
    view = dict(focus_distance_m=WALL_M, method="geometric", behind=behind, progress=False)
    scores = {grid: psnr(simulate(front, depth, eye, subapertures=grid, **view)[band],
                         truth[band]) for grid in (1, "auto")}
    assert scores["auto"] > scores[1] + ABERRATED_GAIN_DB, scores


def test_only_what_a_blurred_edge_can_hide_needs_the_correction_at_full_resolution(scene):  # noqa: F811
    # the card (2 D) over the wall (1 D): the wall's planes lie 1 D behind the card's edge; the
    # card's own plane and those within 0.5 D of it do not. A sharp card hides nothing blurred
    _, depth, _, _ = scene
    vergence = 1.0 / depth.astype(np.float64)
    planes = np.arange(0.0, 2.51, 0.25)
    blurred = np.full(planes.size, 10.0)
    expected = planes <= 1.0 / CARD_M - 0.5
    np.testing.assert_array_equal(hideable_planes(vergence, planes, blurred), expected)
    sharp = np.where(planes >= 1.0 / CARD_M, 1.0, 10.0)
    assert not hideable_planes(vergence, planes, sharp).any()
