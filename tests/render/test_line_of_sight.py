"""A pinhole render along an eye's line of sight: the turned view against the ray-traced eye."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.helpers import dot_scene
from vrr.io.exr import VIEW_SHIFT_ATTRIBUTE, parse_view_shift, read_exr_attributes
from vrr.optics.eye import Eye
from vrr.optics.line_of_sight import line_of_sight_arcmin
from vrr.optics.wavefront import Wavefront
from vrr.render import render_scene

#: Centroid of a box-filtered pinhole dot: exact but for the sampler (64 spp, a 2 px disc).
PINHOLE_CENTROID_TOL_PX = 0.02
#: Centroid of the ray-traced eye's coma-blurred dot (about 1.5 px RMS) from ~10^4 hits per
#: axis: ~0.02 px of noise; 0.1 px still tells the 1.94 px line of sight from none.
EYE_CENTROID_TOL_PX = 0.1


def _centroid(image):
    """(column, row) of an image's light."""
    w = np.asarray(image, dtype=np.float64)
    w = w.sum(axis=-1) if w.ndim == 3 else w
    rows, cols = np.mgrid[0 : w.shape[0], 0 : w.shape[1]]
    return (cols * w).sum() / w.sum(), (rows * w).sum() / w.sum()


def test_a_view_shift_moves_colour_and_depth_and_is_recorded(variant, tmp_path):
    scene = dot_scene(40, 1.0, radius_px=2.0)
    out = tmp_path / "shifted.exr"
    plain = render_scene(scene, width=40, height=40, spp=64, variant=variant)
    # 1' right and 0.5' up at 0.5' per pixel: 2 columns right, 1 row up
    moved = render_scene(scene, out, width=40, height=40, spp=64, variant=variant,
                         view_shift_arcmin=(1.0, -0.5))
    (c0, r0), (c1, r1) = _centroid(plain.rgb), _centroid(moved.rgb)
    assert (c1 - c0, r1 - r0) == pytest.approx((2.0, -1.0), abs=PINHOLE_CENTROID_TOL_PX)
    near = [np.isfinite(render.layers[0][1]) for render in (plain, moved)]
    assert np.array_equal(np.roll(near[0], (-1, 2), axis=(0, 1)), near[1])  # the dot's depth
    assert parse_view_shift(read_exr_attributes(out)[VIEW_SHIFT_ATTRIBUTE]) == (1.0, -0.5)
    assert VIEW_SHIFT_ATTRIBUTE not in plain.attributes


def test_the_line_of_sight_is_where_the_ray_traced_eye_puts_a_point(variant, tmp_path):
    # horizontal coma c(3,1) = 0.2 µm over 4 mm: no least-squares tilt, but the rays' mean
    # slope is 2√2 c / R = 0.28 mrad toward OSA +x, 1.94 px to the image's left
    eye = Eye(Wavefront({8: 0.2}, 4.0), chromatic="none")
    sight = line_of_sight_arcmin(eye)
    assert sight[0] / 0.5 == pytest.approx(-1.94, abs=0.01) and sight[1] == pytest.approx(0.0)
    path = tmp_path / "coma.toml"
    path.write_text('[wavefront]\npupil_diameter_mm = 4.0\ncoefficients_um = { "8" = 0.2 }\n'
                    '[eye]\nchromatic = "none"\n')
    scene = dot_scene(48, 1.0, radius_px=2.0)
    seen = render_scene(scene, width=48, height=48, spp=1024, variant=variant,
                        focus_distance_m=1.0, eye=path, sampler="sobol")
    along = render_scene(scene, width=48, height=48, spp=64, variant=variant,
                         view_shift_arcmin=sight)
    plain = render_scene(scene, width=48, height=48, spp=64, variant=variant)
    assert _centroid(seen.rgb) == pytest.approx(_centroid(along.rgb), abs=EYE_CENTROID_TOL_PX)
    assert abs(_centroid(seen.rgb)[0] - _centroid(plain.rgb)[0]) > 1.5


def test_a_view_shift_is_refused_through_the_eye_and_when_malformed(variant):
    scene = dot_scene(16, 1.0, radius_px=2.0)
    with pytest.raises(ValueError, match="pinhole"):
        render_scene(scene, width=16, height=16, spp=1, variant=variant, focus_distance_m=1.0,
                     view_shift_arcmin=(0.1, 0.0))
    with pytest.raises(ValueError, match="view_shift_arcmin"):
        render_scene(scene, width=16, height=16, spp=1, variant=variant,
                     view_shift_arcmin=(0.1, math.nan))
