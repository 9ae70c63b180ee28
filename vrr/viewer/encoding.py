"""Images as bytes for the page: sRGB PNG or WebP of linear colour, EXR, and the PSF inset.

Display encoding is vrr's own (:func:`vrr.io.png.to_display`: exposure, then highlights clipped
or compressed, then the sRGB transfer function); the viewer clips here itself so that it can
say how much it clipped (:func:`display_pixels` returns the share) instead of a warning in
the server's log. PNG is lossless (downloads, tests); WebP is written lossless too, smaller.
"""

from __future__ import annotations

import io
import tempfile
from pathlib import Path

import numpy as np
import numpy.typing as npt

from vrr.checks import finite, one_of
from vrr.io.png import TONES, to_display

__all__ = ["FORMATS", "display_pixels", "image_bytes", "exr_bytes", "psf_pixels"]

#: Image formats the page may ask for, with their media types.
FORMATS = {"png": "image/png", "webp": "image/webp"}


def display_pixels(rgb: npt.ArrayLike, *, exposure_ev: float = 0.0, tone: str = "clip"
                   ) -> tuple[npt.NDArray[np.uint8], float]:
    """Linear ``(H, W, 3)`` colour as 8-bit sRGB, and the share of pixels clipped (0 to 1)."""
    exposure_ev = finite(exposure_ev, "exposure")
    one_of(tone, "tone", TONES)
    image = np.maximum(np.asarray(rgb, dtype=np.float64) * 2.0**exposure_ev, 0.0)
    clipped = 0.0
    if tone == "clip":
        over = np.any(image > 1.0, axis=-1)
        clipped = float(over.mean())
        image = np.minimum(image, 1.0)  # counted above and reported with the image
    return to_display(image, tone=tone), clipped


def image_bytes(pixels: npt.NDArray[np.uint8], fmt: str = "png") -> bytes:
    """``(H, W, 3)`` or ``(H, W)`` 8-bit pixels as PNG or lossless WebP bytes (Pillow)."""
    from PIL import Image

    one_of(fmt, "format", tuple(FORMATS))
    buffer = io.BytesIO()
    image = Image.fromarray(np.ascontiguousarray(pixels))
    if fmt == "webp":
        image.save(buffer, format="WEBP", lossless=True, quality=50, method=0)
    else:
        image.save(buffer, format="PNG", compress_level=1)
    return buffer.getvalue()


def exr_bytes(rgb: npt.ArrayLike, depth_m: npt.ArrayLike, attributes: dict[str, str]) -> bytes:
    """A float32 EXR of linear colour and the input's depth (vrr's writer, via a temp file)."""
    from vrr.io import write_exr

    with tempfile.TemporaryDirectory(prefix="vrr-view-") as folder:
        path = Path(folder) / "seen.exr"
        write_exr(path, rgb, depth_m, attributes=attributes)
        return path.read_bytes()


def psf_pixels(kernel: npt.ArrayLike, *, size_px: int = 65) -> tuple[npt.NDArray[np.uint8], int]:
    """A PSF ``(3, n, n)`` as an 8-bit RGB inset, and how many PSF pixels one inset pixel spans.

    A PSF wider than ``size_px`` is binned by the smallest whole factor that fits (its light
    summed over blocks, so its shape and extent are kept); a smaller one is padded with black,
    so it is seen at the scale of the image. Each channel is shown over the set's peak, sRGB;
    the page enlarges the inset with square pixels.
    """
    k = np.asarray(kernel, dtype=np.float64)
    if k.ndim != 3 or k.shape[0] != 3 or k.shape[1] != k.shape[2]:
        raise ValueError(f"kernel must be a (3, n, n) PSF set, got shape {k.shape}")
    factor = max(1, -(-k.shape[-1] // size_px))
    if factor > 1:
        # pad symmetrically to whole blocks, the centre pixel in the middle block
        blocks = -(-k.shape[-1] // factor) | 1
        pad = blocks * factor - k.shape[-1]
        k = np.pad(k, ((0, 0), (pad // 2, pad - pad // 2), (pad // 2, pad - pad // 2)))
        k = k.reshape(3, blocks, factor, blocks, factor).sum(axis=(2, 4))
    n = k.shape[-1]
    canvas = np.zeros((3, size_px, size_px))
    half, c = size_px // 2, n // 2
    take = min(half, c)
    canvas[:, half - take:half + take + 1, half - take:half + take + 1] = \
        k[:, c - take:c + take + 1, c - take:c + take + 1]
    peak = float(canvas.max())
    scaled = canvas / peak if peak > 0 else canvas
    return to_display(np.moveaxis(scaled, 0, -1)), factor
