"""The README's way to simulate an EXR with a margin (issue 24: 2): ``overscan_px`` from the
file's window, the same frame as ``vrr simulate`` and no border warning where the margin holds
the blur; simulating the whole data window instead leaves the border approximate."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import vrr
from tests.helpers import texture
from vrr.layered.border import ApproximateBorderWarning
from vrr.layered.exr_frame import simulate_frame

#: 1' pixels; the 3 mm eye focused at 2 m blurs the 0.3 m card by a 14.6' radius (< MARGIN).
HEIGHT, WIDTH, MARGIN = 24, 32, 20


@pytest.fixture
def card_exr(tmp_path, rng):
    h, w = HEIGHT + 2 * MARGIN, WIDTH + 2 * MARGIN
    card = np.arange(w)[None, :] < w // 2
    rgb = np.where(card[..., None], np.float32(0.9), 0.2 + 0.7 * texture(rng, (h, w)))
    depth = (np.where(card, 0.3, 2.0) * np.ones((h, 1))).astype(np.float32)
    return vrr.write_exr(tmp_path / "card.exr", rgb.astype(np.float32), depth,
                         overscan_px=MARGIN, attributes={"vrr.pitch_arcmin": "1"})


def _simulate(*args, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = vrr.simulate(*args, **kwargs)
    return result, [w for w in caught if issubclass(w.category, ApproximateBorderWarning)]


def test_the_readme_snippet_gives_the_frame_without_a_border_warning(card_exr):
    eye = vrr.load_eye("emmetrope", pupil_diameter_mm=3.0)
    layers, window = vrr.read_layers(card_exr, with_window=True)
    rgb, depth = layers[0]
    seen, border = _simulate(rgb, depth, eye, focus_distance_m=2.0, pitch_arcmin=1.0,
                             behind=layers[1:], overscan_px=window.overscan_px)
    assert seen.shape == (HEIGHT, WIDTH, 3) and not border
    np.testing.assert_array_equal(
        seen, simulate_frame(layers, window, eye, focus_distance_m=2.0, pitch_arcmin=1.0))
    # the snippet as it was: the whole data window, its edge taken for the frame's
    whole, border = _simulate(rgb, depth, eye, focus_distance_m=2.0, pitch_arcmin=1.0,
                              behind=layers[1:])
    assert whole.shape == rgb.shape and border


def test_an_asymmetric_margin_still_returns_the_frame(rng):
    from vrr.io.exr import ExrWindow

    eye = vrr.load_eye("emmetrope", pupil_diameter_mm=2.0)
    rgb = texture(rng, (30, 40))
    depth = np.full((30, 40), 1.0, np.float32)
    window = ExrWindow(x=6, y=4, width=28, height=20, data_width=40, data_height=30)
    frame = simulate_frame([(rgb, depth)], window, eye, focus_distance_m=1.0, pitch_arcmin=1.0)
    assert frame.shape == (20, 28, 3)
    # an object in focus: the input blurred by little more than diffraction, in the frame's
    # place: far nearer the frame's own pixels than to the same window shifted by 3 px
    aligned = np.abs(frame - window.crop(rgb)).mean()
    shifted = np.abs(frame - rgb[window.y + 3:window.y + 23, window.x + 3:window.x + 31]).mean()
    assert aligned < 0.5 * shifted
