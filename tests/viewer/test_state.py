"""The viewer's requests, cancellation, focus reports and previews, without a browser."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vrr
from tests.viewer.conftest import PITCH_ARCMIN, scene_arrays
from vrr.viewer.source import downsampled
from vrr.viewer.state import FULL_STEP_DPT, Cancelled, Channels, ViewRequest, focus_report


def test_the_full_frame_is_vrr_simulate_s(viewer):
    rgb, depth = scene_arrays()
    eye = vrr.load_eye("myope-2d", pupil_diameter_mm=3.0, chromatic="retinal")
    request = ViewRequest(eye="preset:myope-2d", focus_distance_m=0.5, pupil_diameter_mm=3.0,
                          chromatic="retinal", compositing="occlusion")
    direct = vrr.simulate(rgb, depth, eye, focus_distance_m=0.5, pitch_arcmin=PITCH_ARCMIN,
                          step_dpt=FULL_STEP_DPT, compositing="occlusion", progress=False)
    np.testing.assert_array_equal(viewer.image(request), direct)


def test_a_newer_request_overtakes_an_older_one():
    channels = Channels()
    first = channels.begin("tab", "a", 1, "one")
    assert not first.stale()
    second = channels.begin("tab", "a", 2, "two")
    assert first.stale() and not second.stale()
    with pytest.raises(Cancelled):
        first.check()
    # another tab or image is not affected; a late, lower number is stale at once
    assert not channels.begin("other", "a", 1, "x").stale()
    assert not channels.begin("tab", "b", 1, "x").stale()
    assert channels.begin("tab", "a", 1, "late").stale()


def test_a_request_overtaken_while_computing_stops(viewer, monkeypatch):
    import vrr.pointspread

    original = vrr.pointspread.psf_rgb_planes
    ticket = viewer.channels.begin("stopping", "a", 1, "old")
    calls = []

    def newer_click_arrives(*args, **kwargs):
        calls.append(viewer.channels.status("stopping"))  # what the page's status line polls
        viewer.channels.begin("stopping", "a", 2, "new")  # as a click would, mid-computation
        return original(*args, **kwargs)

    monkeypatch.setattr(vrr.pointspread, "psf_rgb_planes", newer_click_arrives)
    # a pupil no other test uses: its PSFs are not computed yet
    request = ViewRequest(eye="preset:emmetrope", focus_distance_m=0.7, pupil_diameter_mm=3.3)
    with pytest.raises(Cancelled):
        viewer.image(request, ticket)
    assert len(calls) == 1  # stopped at the next check, not after every batch
    (progress,) = calls[0]
    assert progress["what"] == "old" and progress["stage"] == "PSFs"
    assert progress["done"] == 0 and progress["total"] >= 1
    monkeypatch.setattr(vrr.pointspread, "psf_rgb_planes", original)
    assert viewer.image(request).shape == (96, 128, 3)  # the lock was given back


def test_focus_reports_follow_the_eye_s_optics():
    myope = vrr.load_eye("myope-2d")
    # -2 D spectacles at 12 mm vertex: ocular refraction -2 / (1 + 0.012 * 2) D, far point 1/|F|
    far_point_m = (1.0 + 0.012 * 2.0) / 2.0
    report = focus_report(myope, math.inf)
    assert not report["reachable"]
    assert report["sharp_m"] == pytest.approx(far_point_m, rel=2e-3)
    assert "cannot focus at infinity" in report["text"] and "too far" in report["text"]
    near = focus_report(myope, 0.3)  # within its 11 D of accommodation at 25
    assert near["reachable"] and near["sharp_m"] == pytest.approx(0.3)
    presbyope = vrr.load_eye("presbyope-60")
    close = focus_report(presbyope, 0.1)
    assert not close["reachable"] and close["sharp_m"] > 0.1 and "too near" in close["text"]


@pytest.mark.parametrize("query, name", [
    ({"focus": "1"}, "eye"), ({"eye": "preset:x", "focus": "-1"}, "focus"),
    ({"eye": "preset:x", "focus": "near"}, "focus"), ({"eye": "preset:x", "pupil": "0"}, "pupil"),
    ({"eye": "preset:x", "compositing": "over"}, "compositing"),
    ({"eye": "preset:x", "quality": "best"}, "quality"),
    ({"eye": "preset:x", "chromatic": "rgb"}, "chromatic"),
])
def test_bad_requests_name_the_parameter(query, name):
    with pytest.raises(ValueError, match=name):
        ViewRequest.from_query(query)


def test_a_pupil_larger_than_measured_is_refused(viewer):
    # measured higher orders are never extrapolated beyond the measured 6 mm (an eye without
    # them, such as the emmetrope, may be viewed through a larger pupil: Wavefront.rescaled)
    with pytest.raises(ValueError, match="pupil_diameter_mm"):
        viewer.image(ViewRequest(eye="preset:typical-6mm", focus_distance_m=1.0,
                                 pupil_diameter_mm=7.0))


def test_the_preview_frame_keeps_mean_colour_and_vergence(rng):
    rgb = rng.random((12, 16, 3)).astype(np.float32)
    depth = rng.uniform(0.3, 5.0, (12, 16)).astype(np.float32)
    depth[:4, :4] = np.inf
    colour, coarse = downsampled(rgb, depth, 4)
    assert colour.shape == (3, 4, 3) and coarse.shape == (3, 4)
    np.testing.assert_allclose(colour.mean(axis=(0, 1)), rgb.mean(axis=(0, 1)), rtol=1e-6)
    vergence = np.where(np.isfinite(depth), 1.0 / depth, 0.0)
    np.testing.assert_allclose(np.mean(1.0 / coarse), vergence.mean(), rtol=1e-5)
    assert np.isinf(coarse[0, 0])  # a block of sky stays sky


def test_a_preview_is_the_coarse_frame(viewer):
    preview = viewer.image(ViewRequest(eye="preset:emmetrope", focus_distance_m=1.0,
                                       quality="preview"))
    factor, rgb, _ = viewer.source.preview()
    assert factor == 4 and preview.shape == rgb.shape == (24, 32, 3)
