"""PNG output of linear HDR images: exposure, a highlight rule, sRGB encoding (Pillow).

Linear colour ``x`` is scaled by ``2^exposure_ev``, then highlights above 1 are handled by
``tone``:

``"clip"`` (default)
    Values above 1 become 1 (white); a warning says how many pixels were clipped.
``"reinhard"``
    ``x / (1 + x)`` per channel (Reinhard et al. 2002, global operator), which maps
    ``[0, ∞)`` onto ``[0, 1)`` smoothly: no clipping, highlights compressed, mid-tones darkened
    (0.18 → 0.15).
``"photographic"``
    Reinhard's global operator on luminance with a stated adapting luminance
    ``adapting_cd_m2`` (default: the image's log-average), for HDR scenes in cd/m² such as
    ``night-road`` (:mod:`vrr.io.tonemap`; after the exposure).

The result is encoded with the sRGB transfer function (IEC 61966-2-1:
``12.92 x`` for ``x ≤ 0.0031308``, else ``1.055 x^(1/2.4) − 0.055``) and quantised with
rounding to 8 or 16 bits. Values never wrap around: everything is clipped to ``[0, 1]`` before
quantisation (negative light is black).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
import numpy.typing as npt

from vrr.checks import finite, one_of
from vrr.io.atomic import atomic_path, check_output

__all__ = ["TONES", "srgb_encode", "srgb_decode", "to_display", "write_png", "read_png"]

TONES = ("clip", "reinhard", "photographic")


def srgb_encode(linear: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """sRGB transfer function of linear values in ``[0, 1]`` (inputs are clipped to it)."""
    x = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def srgb_decode(encoded: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Inverse of :func:`srgb_encode` (encoded values in ``[0, 1]``)."""
    y = np.clip(np.asarray(encoded, dtype=np.float64), 0.0, 1.0)
    return np.where(y <= 0.04045, y / 12.92, np.power((y + 0.055) / 1.055, 2.4))


def to_display(
    rgb: npt.ArrayLike, *, exposure_ev: float = 0.0, tone: str = "clip", bits: int = 8,
    adapting_cd_m2: float | None = None,
) -> npt.NDArray[np.integer]:
    """Linear HDR ``(H, W, 3)`` → sRGB-encoded integers (uint8 or uint16).

    Raises
    ------
    ValueError
        For a non-finite exposure, an unknown tone or bit depth, a wrong shape or NaN colour.

    Warns
    -----
    UserWarning
        With ``tone="clip"``, when pixels exceed 1 after exposure.
    """
    image = np.asarray(rgb, dtype=np.float64)
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"rgb must be an (H, W, 3) image, got shape {image.shape}")
    if np.isnan(image).any():
        raise ValueError("rgb must not contain NaN")
    exposure_ev = finite(exposure_ev, "exposure_ev")
    one_of(tone, "tone", TONES)
    if bits not in (8, 16):
        raise ValueError(f"bits must be 8 or 16, got {bits!r}")
    scaled = np.maximum(image * 2.0**exposure_ev, 0.0)
    if tone == "photographic":
        from vrr.io.tonemap import log_average_cd_m2, photographic

        adapting = log_average_cd_m2(scaled) if adapting_cd_m2 is None else adapting_cd_m2
        scaled = photographic(scaled, adapting)
    elif tone == "reinhard":
        scaled = scaled / (1.0 + scaled)
    else:
        over = np.any(scaled > 1.0, axis=-1)
        if over.any():
            warnings.warn(
                f"{int(over.sum())} of {over.size} pixels ({over.mean():.2%}) are brighter "
                "than white after exposure and were clipped; lower the exposure or use "
                "tone='reinhard'",
                UserWarning,
                stacklevel=2,
            )
    top = 255 if bits == 8 else 65535
    dtype = np.uint8 if bits == 8 else np.uint16
    return np.rint(srgb_encode(scaled) * top).astype(dtype)


def write_png(
    path: str | os.PathLike[str],
    rgb: npt.ArrayLike,
    *,
    exposure_ev: float = 0.0,
    tone: str = "clip",
    bits: int = 8,
    adapting_cd_m2: float | None = None,
) -> Path:
    """Write a linear HDR image as an sRGB PNG, atomically (see the module notes)."""
    from PIL import Image

    target = check_output(path, (".png",))  # before any work
    pixels = to_display(rgb, exposure_ev=exposure_ev, tone=tone, bits=bits,
                        adapting_cd_m2=adapting_cd_m2)
    with atomic_path(target, (".png",)) as temp:
        if bits == 8:
            Image.fromarray(pixels, mode="RGB").save(temp, format="PNG")
        else:
            # Pillow cannot write 16-bit-per-channel RGB; pypng can
            import png

            height, width = pixels.shape[:2]
            writer = png.Writer(width, height, greyscale=False, bitdepth=16)
            with open(temp, "wb") as handle:
                writer.write(handle, pixels.reshape(height, width * 3))
    return target


def read_png(path: str | os.PathLike[str]) -> npt.NDArray[np.float32]:
    """Read an 8-bit sRGB PNG back to linear float32 ``(H, W, 3)`` (for checks and figures)."""
    from PIL import Image

    with Image.open(path) as image:
        pixels = np.asarray(image.convert("RGB"), dtype=np.float64) / 255.0
    return srgb_decode(pixels).astype(np.float32)
