"""Occlusion-aware compositing against ray-traced eyes, on a card in front of a wall.

The eye focuses on the wall; the card, 1 D nearer, is blurred. Near the card's edge the RAYS
sum spreads the card over the wall without dimming it and loses the wall hidden behind it;
"over" compositing fixes the first, a ``behind`` layer (the wall behind the card) the second.

Ground truths: :func:`vrr.layered.reference.ray_gather` (pupil rays against the two textured
planes, true partial occlusion; fast, numpy) and, when Mitsuba and the renderer are there, the
``vrr_eye`` sensor at high spp.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import PITCH_ARCMIN, PUPIL_MM, disk_kernels, psnr
from vrr import Eye, Wavefront
from vrr.layered import simulate
from vrr.layered.reference import ray_gather

CARD_M, WALL_M = 0.5, 1.0
SIZE = 96
#: columns within this many pixels of the card edge form the band where occlusion matters
#: (the card's blur radius is 0.5 · 3 mm · 1 D = 5.2′ = 10.3 px)
BAND_PX = 14
#: "several dB": occlusion compositing must beat the sum by at least this in the band
OCCLUSION_GAIN_DB = 5.0
#: with the true background behind the card the layered result matches the ray-traced eye up
#: to the disk PSF's pixel binning vs the gather's bilinear lookup
BEHIND_PSNR_DB = 40.0


def blocks(rng, scale):
    coarse = rng.random((SIZE // scale + 1, SIZE // scale + 1, 3))
    return np.kron(coarse, np.ones((scale, scale, 1)))[:SIZE, :SIZE].astype(np.float32)


@pytest.fixture(scope="module")
def scene():
    rng = np.random.default_rng(20261213)
    wall = 0.1 + 0.8 * blocks(rng, 4)
    card = 0.4 + 0.5 * blocks(rng, 6)
    coverage = np.zeros((SIZE, SIZE))
    coverage[:, : SIZE // 2] = 1.0
    on_card = coverage[..., None] > 0
    front = np.where(on_card, card, wall).astype(np.float32)
    depth = np.where(coverage > 0, CARD_M, WALL_M).astype(np.float32)
    behind = [(np.where(on_card, wall, 0).astype(np.float32),
               np.where(coverage > 0, WALL_M, np.inf).astype(np.float32))]
    truth = ray_gather([(CARD_M, card, coverage), (WALL_M, wall, np.ones((SIZE, SIZE)))],
                       pupil_diameter_mm=PUPIL_MM, sharp_dpt=1 / WALL_M, pitch_arcmin=PITCH_ARCMIN,
                       samples=1024)
    return front, depth, behind, truth


BAND = (slice(BAND_PX, SIZE - BAND_PX), slice(SIZE // 2 - BAND_PX, SIZE // 2 + BAND_PX))


def run_modes(scene, kernels, eye, step_dpt=0.25):
    front, depth, behind, truth = scene
    scores = {}
    for name, kwargs in (("sum", dict(compositing="sum")), ("occlusion", {}),
                         ("behind", dict(behind=behind))):
        out = simulate(front, depth, eye, focus_distance_m=WALL_M, kernels=kernels,
                       step_dpt=step_dpt, **kwargs)
        scores[name] = psnr(out[BAND], truth[BAND])
    return scores


@pytest.mark.parametrize("step_dpt", [0.25, 0.125])
def test_occlusion_beats_sum_and_behind_matches_ray_gather(scene, step_dpt):
    eye = Eye(Wavefront({}, PUPIL_MM), chromatic=False)
    scores = run_modes(scene, disk_kernels, eye, step_dpt)
    assert scores["occlusion"] > scores["sum"] + OCCLUSION_GAIN_DB, scores
    assert scores["behind"] > BEHIND_PSNR_DB, scores


def test_same_with_the_psf_engine_geometric(scene):
    from vrr import pointspread as psf_module
    eye = Eye(Wavefront({}, PUPIL_MM), chromatic=False)

    def kernels(d):
        # one wavelength suffices: this eye has no chromatic aberration
        return np.stack([psf_module.psf(eye, defocus_dpt=d, method="geometric")] * 3)

    scores = run_modes(scene, kernels, eye)
    assert scores["occlusion"] > scores["sum"] + OCCLUSION_GAIN_DB, scores
    assert scores["behind"] > BEHIND_PSNR_DB, scores


#: Mitsuba truth: the vrr_eye render is Monte Carlo (pupil and pixel-filter sampling), so the
#: best reachable PSNR is its noise floor (~45 dB at these spp); 40 dB leaves room for it.
MITSUBA_BEHIND_PSNR_DB = 40.0
MARGIN_PX = 16  # overscan: the card's blur near the frame sees the real card beyond it


def mitsuba_card_scene(mi):
    transform = mi.ScalarTransform4f

    def checker(c0, c1, periods):
        return {"type": "checkerboard", "color0": {"type": "rgb", "value": c0},
                "color1": {"type": "rgb", "value": c1},
                "to_uv": transform().scale([periods, periods, 1])}

    black = {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.0}}
    # emissive, non-reflecting planes: exact radiance, no lighting noise; about 4 px squares
    # on the wall at 1 m and 6 px squares on the card at 0.5 m
    return {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 1},
        "sensor": {"type": "perspective", "fov": 10.0,
                   "to_world": transform().look_at(origin=[0, 0, 0], target=[0, 0, 1],
                                                   up=[0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": SIZE, "height": SIZE}},
        "wall": {"type": "rectangle", "bsdf": black,
                 "to_world": transform().translate([0, 0, WALL_M]).rotate([0, 1, 0], 180)
                 .scale(0.05),
                 "emitter": {"type": "area",
                             "radiance": checker([0.9, 0.2, 0.1], [0.1, 0.5, 0.9], 83)}},
        "card": {"type": "rectangle", "bsdf": black,
                 "to_world": transform().translate([0.01, 0, CARD_M]).rotate([0, 1, 0], 180)
                 .scale(0.01),
                 "emitter": {"type": "area",
                             "radiance": checker([0.9, 0.9, 0.9], [0.3, 0.3, 0.2], 23)}},
    }


@pytest.fixture(scope="module")
def mitsuba_renders():
    import warnings

    import mitsuba as mi

    from vrr import render

    previous = mi.variant()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a machine without usable LLVM
        variant = render.use_variant("auto")
    scene = mitsuba_card_scene(mi)
    layered = render.render_scene(scene, width=SIZE, height=SIZE, spp=1024, layers=2,
                                  overscan_px=MARGIN_PX, variant=variant)
    eye_view = render.render_scene(scene, width=SIZE, height=SIZE, spp=4096, variant=variant,
                                   pupil_diameter_mm=PUPIL_MM, focus_distance_m=WALL_M)
    yield layered.layers, eye_view.layers[0][0]
    if previous is not None and mi.variant() != previous:
        mi.set_variant(previous)


def test_against_the_ray_traced_vrr_eye(mitsuba_renders):
    (front, depth), (behind_rgb, behind_depth) = mitsuba_renders[0]
    truth = mitsuba_renders[1]
    crop = (slice(MARGIN_PX, MARGIN_PX + SIZE),) * 2
    card_cols = np.flatnonzero((depth[crop] < 0.75).any(axis=0))
    assert card_cols[0] == 0 and 0.3 * SIZE < card_cols[-1] < 0.7 * SIZE
    edge = card_cols[-1] + 1
    band = (slice(BAND_PX, SIZE - BAND_PX), slice(edge - BAND_PX, edge + BAND_PX))
    eye = Eye(Wavefront({}, PUPIL_MM), chromatic=False)
    scores = {}
    for name, kwargs in (("sum", dict(compositing="sum")), ("occlusion", {}),
                         ("behind", dict(behind=[(behind_rgb, behind_depth)]))):
        out = simulate(front, depth, eye, focus_distance_m=WALL_M, kernels=disk_kernels, **kwargs)
        scores[name] = psnr(out[crop][band], truth[band])
    assert scores["occlusion"] > scores["sum"] + OCCLUSION_GAIN_DB, scores
    assert scores["behind"] > MITSUBA_BEHIND_PSNR_DB, scores


#: Focused between card and wall both are blurred, and blocking by the card's blurred coverage
#: treats what hides a wall point as independent of where in the pupil the ray passes; 3 × 3
#: sub-apertures let the visibility follow the ray: measured 34.9 (1) → 39.1 (2 × 2) → 40.5 dB
#: (3 × 3) in the band. (Focused on the wall the blurred-coverage composite is already exact.)
SUBAPERTURE_GAIN_DB = 3.0
BETWEEN_M = 0.7


def partial_occlusion_truth(front, depth, behind):
    """The card over the wall seen by the ray-gather eye focused between them (exact partial
    occlusion: every pupil ray sees the card or, past its edge, the wall behind it)."""
    card = np.where(depth[..., None] < WALL_M, front, 0.0)
    wall = np.where(depth[..., None] < WALL_M, behind[0][0], front)
    coverage = (depth < WALL_M).astype(float)
    return ray_gather([(CARD_M, card, coverage), (WALL_M, wall, np.ones_like(coverage))],
                      pupil_diameter_mm=PUPIL_MM, sharp_dpt=1 / BETWEEN_M,
                      pitch_arcmin=PITCH_ARCMIN, samples=1024)


def test_subapertures_approach_exact_partial_occlusion(scene):
    front, depth, behind, _ = scene
    truth = partial_occlusion_truth(front, depth, behind)
    eye = Eye(Wavefront({}, PUPIL_MM), chromatic=False)
    scores = {}
    for grid in (1, 3):
        out = simulate(front, depth, eye, focus_distance_m=BETWEEN_M, method="geometric",
                       subapertures=grid, behind=behind)
        scores[grid] = psnr(out[BAND], truth[BAND])
    assert scores[3] > scores[1] + SUBAPERTURE_GAIN_DB, scores


def test_subapertures_refuse_bad_values(scene):
    front, depth, _, _ = scene
    for bad in ("many", 0, 1.5):
        with pytest.raises(ValueError, match="subapertures"):
            simulate(front, depth, Eye(Wavefront({}, PUPIL_MM), chromatic=False),
                     focus_distance_m=WALL_M, method="geometric", subapertures=bad)
