"""The photographic (Reinhard 2002 global) tone mapping: one curve, hues kept, veils visible."""

from __future__ import annotations

import numpy as np
import pytest

from vrr.io.png import to_display
from vrr.io.tonemap import KEY, log_average_cd_m2, photographic
from vrr.optics.pupil_size import luminance_cd_m2


def test_the_adapting_luminance_shows_at_the_key():
    out = photographic(np.full((1, 1, 3), 2.0), 2.0)
    assert out[0, 0, 0] == pytest.approx(KEY / (1.0 + KEY))


def test_one_global_monotone_curve_that_keeps_hue():
    rgb = np.array([[[0.01, 0.02, 0.005], [1.0, 2.0, 0.5], [100.0, 200.0, 50.0]]])
    out = photographic(rgb, 1.0)
    ratios = out[0] / out[0, :, :1]
    np.testing.assert_allclose(ratios, rgb[0] / rgb[0, :, :1])  # hue kept
    y = luminance_cd_m2(out[0])
    assert y[0] < y[1] < y[2] < 1.0  # monotone; the luminance never reaches white


def test_a_veil_stays_visible_over_a_dark_background():
    # a veil of L_a / 10 over a background of L_a / 300 (the night road: 0.1 vs 0.003 cd/m^2)
    rgb = np.array([[[1 / 300.0] * 3, [0.1] * 3]])
    codes = to_display(rgb, tone="photographic", adapting_cd_m2=1.0)
    assert codes[0, 1, 0] - codes[0, 0, 0] > 25  # of 255: a clearly visible step


def test_log_average_and_its_floor():
    rgb = np.ones((2, 2, 3))
    rgb[0, 0] = 0.0
    assert log_average_cd_m2(rgb) == pytest.approx(np.exp(np.log(1e-4) / 4))
    with pytest.raises(ValueError, match="adapting_cd_m2"):
        photographic(rgb, 0.0)
