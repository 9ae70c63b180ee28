"""The occlusion corpus: reproducible, in range, loadable by Mitsuba, and really overlapping."""

from __future__ import annotations

import numpy as np
import pytest

from vrr.bench.corpus import (
    DEVELOPMENT_SEED,
    FARTHEST_M,
    NEAREST_M,
    REPORT_SEED,
    SHAPES,
    corpus,
    corpus_scene,
)
from vrr.bench.corpus_xml import scene_xml

#: Scenes drawn (no rendering) for the range and coverage checks: enough that each of the 5
#: shapes, 3 textures, 3 eye kinds and 3 focus modes shows up (each has p >= 0.2 per draw).
DRAWN = 40
#: Targets are measured by Mitsuba from float32 bounding boxes, and the XML holds 6 digits.
DEPTH_RTOL = 1e-4
#: The rendered check: the corpus's 128' x 96' field at 4' per pixel (cheap, same geometry).
SMALL = dict(width=32, height=24, pitch_arcmin=4.0)


def test_a_scene_depends_only_on_its_seed_and_index():
    assert corpus_scene(DEVELOPMENT_SEED, 3) == corpus_scene(DEVELOPMENT_SEED, 3)
    assert corpus(5, seed=DEVELOPMENT_SEED)[3] == corpus(2 + 2, seed=DEVELOPMENT_SEED)[3]
    assert scene_xml(corpus_scene(7, 1)) == scene_xml(corpus_scene(7, 1))
    assert corpus_scene(DEVELOPMENT_SEED, 3) != corpus_scene(REPORT_SEED, 3)
    assert corpus_scene(DEVELOPMENT_SEED, 3) != corpus_scene(DEVELOPMENT_SEED, 4)
    assert DEVELOPMENT_SEED != REPORT_SEED


def test_scenes_are_in_the_issue_ranges_and_cover_every_kind():
    scenes = corpus(DRAWN, seed=DEVELOPMENT_SEED)
    shapes, textures, eyes, focus = set(), set(), set(), set()
    for scene in scenes:
        assert scene.width >= 256 and scene.height >= 192 and scene.pitch_arcmin == 0.5
        depths = [o.depth_m for o in scene.objects]
        assert NEAREST_M <= min(depths) and scene.backdrop.depth_m <= FARTHEST_M
        assert max(depths) < scene.backdrop.depth_m
        assert min(depths) <= scene.focus_distance_m <= scene.backdrop.depth_m
        assert 3.0 <= scene.eye_spec.pupil_diameter_mm <= 7.0
        eye = scene.eye_spec.eye()
        assert eye.pupil_diameter_mm == pytest.approx(scene.eye_spec.pupil_diameter_mm)
        assert eye.chromatic == "none" and eye.focusing == "ideal"
        shapes |= {o.shape for o in scene.objects}
        textures |= {o.texture.kind for o in scene.objects}
        eyes.add(scene.eye_spec.kind)
        focus.add(scene.focus)
    assert shapes == set(SHAPES)
    assert textures == {"checker", "noise", "text"}
    assert eyes == {"preset", "population", "synthetic"}
    assert focus == {"near", "far", "between"}


@pytest.mark.parametrize("index", [0, 1, 2])
def test_xml_loads_places_fronts_at_their_depths_and_shows_occlusion(index, variant, tmp_path):
    from vrr.render import render_scene, targets

    scene = corpus_scene(DEVELOPMENT_SEED, index)
    path = scene.write(tmp_path)
    # Mitsuba's own bounding boxes (optimize=False keeps one shape per object): the nearest
    # z of each is the depth the generator meant for that object's front
    found = targets(path, variant=variant)
    for obj in (scene.backdrop, *scene.objects):
        assert found[obj.name] == pytest.approx(obj.depth_m, rel=DEPTH_RTOL), obj
    result = render_scene(str(path), spp=1, layers=2, variant=variant, progress=False, **SMALL)
    (rgb, first), (_, second) = result.layers
    assert np.all(np.isfinite(rgb)) and np.all(rgb >= 0.0)
    backdrop = scene.backdrop.depth_m * (1 - DEPTH_RTOL)
    assert np.all(np.isfinite(first)) and np.all(first <= scene.backdrop.depth_m * 1.01)
    # an object in front of another object, and several distinct surfaces in view
    over_object = (first < backdrop) & (second < backdrop)
    assert over_object.any()
    assert len({round(float(d), 2) for d in first[first < backdrop]}) >= 2
