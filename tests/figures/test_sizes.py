"""Figure sizes keep the scene's whole field; RAYS's viewing distance comes out of the pitch."""

from __future__ import annotations

import pytest

from vrr.figures import SIZES
from vrr.figures.sizes import figure_size


def test_every_size_shows_the_whole_field():
    for size in SIZES.values():
        width, _ = size.frame((1024, 768))
        assert width * size.pitch_arcmin == pytest.approx(1024 * 0.5, rel=0.01)


def test_the_road_is_viewed_from_rays_six_point_seven_picture_widths():
    # RAYS 6.3: "position one's eye a distance of 6.7 picture widths. At this distance each
    # pixel subtends 0.5 min of arc" (1024 px); at any size the whole field subtends the same
    for name in ("full", "small", "tiny"):
        size = SIZES[name]
        assert size.picture_widths(size.frame((1024, 768))[0]) == pytest.approx(6.7, abs=0.05)


def test_unknown_size_names_the_choices():
    with pytest.raises(ValueError, match="size must be one of 'tiny', 'small', 'full'"):
        figure_size("huge")
