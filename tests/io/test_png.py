"""sRGB PNG output: the IEC 61966-2-1 curve, clipping with a warning, 8 and 16 bits, atomic."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from vrr.io.png import read_png, srgb_decode, srgb_encode, to_display, write_png

#: 8-bit quantisation: half a code value in the encoded domain
QUANTISATION = 0.5 / 255


class TestSrgb:
    def test_reference_values(self):
        # IEC 61966-2-1: the linear segment ends at 0.0031308 -> 0.04045; 0.18 grey -> 0.4614
        np.testing.assert_allclose(srgb_encode([0.0, 0.0031308, 0.18, 1.0]),
                                   [0.0, 0.04045, 0.46135, 1.0], atol=2e-5)
        x = np.linspace(0, 1, 101)
        np.testing.assert_allclose(srgb_decode(srgb_encode(x)), x, atol=1e-12)

    def test_highlights_clip_with_warning_never_wrap(self):
        rgb = np.array([[[0.5, 1.0, 2.0], [300.0, 1e9, 0.0]]])
        with pytest.warns(UserWarning, match="clipped"):
            pixels = to_display(rgb)
        assert pixels.dtype == np.uint8
        assert pixels[0, 0, 2] == 255 and pixels[0, 1, 0] == 255 and pixels[0, 1, 1] == 255
        assert pixels[0, 0, 0] < pixels[0, 0, 1]

    def test_reinhard_is_monotone_below_white(self):
        x = np.logspace(-3, 4, 200)
        rgb = np.stack([x, x, x], -1)[None]
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            pixels = to_display(rgb, tone="reinhard", bits=16)[0, :, 0].astype(int)
        assert np.all(np.diff(pixels) >= 0) and pixels[-1] < 65535

    def test_exposure_is_stops(self):
        grey = np.full((1, 1, 3), 0.09)
        np.testing.assert_array_equal(to_display(grey, exposure_ev=1.0), to_display(grey * 2))

    def test_round_trip_and_atomic(self, tmp_path, rng):
        rgb = rng.random((6, 9, 3))
        path = write_png(tmp_path / "x.png", rgb)
        back = read_png(path)
        assert back.shape == rgb.shape
        np.testing.assert_allclose(srgb_encode(back), srgb_encode(rgb), atol=QUANTISATION + 1e-9)
        assert sorted(p.name for p in tmp_path.iterdir()) == ["x.png"]  # no temporary left

    @pytest.mark.parametrize("kwargs, match", [
        (dict(tone="filmic"), "tone"), (dict(bits=12), "bits"),
        (dict(exposure_ev=math.nan), "exposure_ev"),
    ])
    def test_bad_options(self, kwargs, match):
        with pytest.raises(ValueError, match=match):
            to_display(np.zeros((2, 2, 3)), **kwargs)

    def test_sixteen_bit_png_holds_the_exact_codes(self, tmp_path, rng):
        import png  # pypng: an independent reader of what was written

        rgb = rng.random((5, 7, 3))
        path = write_png(tmp_path / "x16.png", rgb, bits=16)
        with open(path, "rb") as handle:
            width, height, rows, meta = png.Reader(file=handle).asDirect()
            codes = np.array([list(row) for row in rows], dtype=np.uint16).reshape(5, 7, 3)
        assert (width, height, meta["bitdepth"], meta["planes"]) == (7, 5, 16, 3)
        np.testing.assert_array_equal(codes, to_display(rgb, bits=16))
