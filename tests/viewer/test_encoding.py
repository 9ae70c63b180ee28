"""Images as bytes: clipping is counted, PNG bytes decode to vrr's display pixels, PSF insets."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from vrr.io.png import to_display
from vrr.layered.reference import disk_psf
from vrr.viewer.encoding import display_pixels, exr_bytes, image_bytes, psf_pixels


def test_clipping_is_counted_not_hidden(rng):
    rgb = rng.random((10, 20, 3)).astype(np.float32)
    rgb[:2, :5] = 3.0  # 10 of 200 pixels above white
    pixels, clipped = display_pixels(rgb)
    assert clipped == pytest.approx(10 / 200)
    assert (pixels[:2, :5] == 255).all()
    np.testing.assert_array_equal(pixels[2:], to_display(rgb[2:]))
    _, none = display_pixels(rgb, tone="reinhard")
    assert none == 0.0


@pytest.mark.parametrize("fmt", ["png", "webp"])
def test_image_bytes_are_lossless(rng, fmt):
    pixels = (rng.random((12, 16, 3)) * 255).astype(np.uint8)
    decoded = np.asarray(Image.open(io.BytesIO(image_bytes(pixels, fmt))).convert("RGB"))
    np.testing.assert_array_equal(decoded, pixels)


def test_exr_bytes_read_back(rng, tmp_path):
    import vrr

    rgb = rng.random((6, 8, 3)).astype(np.float32)
    depth = np.full((6, 8), 2.0, dtype=np.float32)
    path = tmp_path / "back.exr"
    path.write_bytes(exr_bytes(rgb, depth, {"vrr.pitch_arcmin": "1"}))
    back, back_depth = vrr.read_exr(path)
    np.testing.assert_array_equal(back, rgb)
    np.testing.assert_array_equal(back_depth, depth)


@pytest.mark.parametrize("defocus_dpt, binned", [(0.5, False), (9.0, True)])
def test_a_psf_inset_keeps_its_extent(defocus_dpt, binned):
    # a 4 mm pupil's defocus disk is 4 mm x D milliradians across: 13.8' per dioptre at 1'/px
    disk = disk_psf(defocus_dpt, 4.0, 1.0)
    diameter_px = 4e-3 * defocus_dpt * 180 / np.pi * 60
    pixels, factor = psf_pixels(np.stack([disk] * 3))
    assert pixels.shape == (65, 65, 3) and (factor > 1) == binned
    lit = np.nonzero(pixels[32, :, 1] > 0)[0]
    assert lit.size * factor == pytest.approx(diameter_px, abs=2 * factor + 1)
    assert pixels[32, 32, 1] > 0 and (pixels[32, 32] == pixels[32, 32, 0]).all()  # grey
