"""The night figure's surround: the frame pasted into a coarser render of what lies around it,
so lamps outside the frame veil it (:func:`vrr.figures.night.surround_canvas`)."""

from __future__ import annotations

import numpy as np
import pytest

from vrr.figures.night import surround_canvas
from vrr.layered.scatter import scatter_light
from vrr.optics.scatter import GlareSpread


def _scene(factor=4, margin=10):
    frame = np.full((24, 40, 3), 0.5, np.float32)
    surround = np.full((6 + 2 * margin, 10 + 2 * margin, 3), 0.01, np.float32)
    return frame, surround, factor, margin


def test_the_canvas_keeps_the_surround_light_and_the_frame_pixels():
    frame, surround, factor, margin = _scene()
    surround[2, 3] = 1e4  # a lamp well outside the frame
    canvas = surround_canvas(frame, surround, factor, margin)
    m = factor * margin
    np.testing.assert_array_equal(canvas[m:m + 24, m:m + 40], frame)
    outside = np.ones(canvas.shape[:2], bool)
    outside[m:m + 24, m:m + 40] = False
    coarse_outside = np.ones(surround.shape[:2], bool)
    coarse_outside[margin:-margin, margin:-margin] = False
    # radiance repeated over factor^2 pixels of 1/factor^2 the solid angle: the same light
    assert canvas[outside].sum(dtype=np.float64) / factor**2 == pytest.approx(
        surround[coarse_outside].sum(dtype=np.float64), rel=1e-6)
    with pytest.raises(ValueError, match="must be the frame's 40x24 px"):
        surround_canvas(frame, surround, 3, margin)


def test_a_lamp_just_outside_the_frame_brightens_its_edge():
    frame, surround, factor, margin = _scene()
    glare = GlareSpread.from_age(70.0)
    pitch = 2.0
    alone = scatter_light(frame, glare, pitch_arcmin=pitch)
    dark = scatter_light(surround_canvas(frame, surround, factor, margin), glare,
                         pitch_arcmin=pitch, margin_px=factor * margin)
    surround[margin + 3, margin - 2] = 1e4  # 2 surround pixels (16') left of the frame
    lit = scatter_light(surround_canvas(frame, surround, factor, margin), glare,
                        pitch_arcmin=pitch, margin_px=factor * margin)
    assert lit.shape == alone.shape == frame.shape
    edge, far = lit[12, 0, 1] - dark[12, 0, 1], lit[12, 39, 1] - dark[12, 39, 1]
    assert edge > 0.5 * alone[12, 0, 1] and edge > 3.0 * far > 0.0  # the near edge the most
