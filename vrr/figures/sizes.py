"""The sizes a figure is made at: the scene's whole field at a coarser or finer pixel pitch.

Every size shows the scene's whole field of view (its native frame at 0.5′ per pixel), so the
angular blur is the same at every size; only the sampling changes. ``full`` is the scene's own
frame at RAYS's 0.5′ (the 60 c/deg limit of the retina), ``small`` half the frame at 1′ (the
README gallery and ``make demo``), both with RAYS's 0.25 D dioptric planes; ``tiny`` is a
quarter of the frame at 2′ with 1 D planes and one wavelength per colour channel (a preview,
and the tests): a blur can be up to 0.5 D off, so do not judge acuity from it.

Viewed from the distance at which a pixel subtends its pitch, every size subtends the scene's
true field: RAYS's road (1024 px at 0.5′) wants 6.7 picture widths, ``1 / (2 tan(fov/2))``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from vrr.checks import one_of

__all__ = ["FigureSize", "SIZES", "figure_size", "NATIVE_PITCH_ARCMIN"]

#: The pitch the bundled scenes' native frames are laid out for, arcmin.
NATIVE_PITCH_ARCMIN = 0.5


@dataclass(frozen=True)
class FigureSize:
    """One size: ``scale`` of the native frame, ``pitch_arcmin`` per pixel, samples per pixel.

    ``truth_spp`` is the ray-traced eye's samples per pixel (occlusion figure), which needs
    many more than a pinhole render to converge; ``step_dpt`` the dioptric plane spacing;
    ``wavelengths_per_channel`` the wavelengths each sRGB channel's PSF sums (``None``: the
    engine's default, :func:`vrr.psf_rgb`).
    """

    name: str
    scale: float
    spp: int
    truth_spp: int
    step_dpt: float = 0.25
    wavelengths_per_channel: int | None = None

    @property
    def pitch_arcmin(self) -> float:
        """Pixel pitch, arcmin: the native pitch over the scale (the whole field is kept)."""
        return NATIVE_PITCH_ARCMIN / self.scale

    def frame(self, native_px: tuple[int, int]) -> tuple[int, int]:
        """``(width, height)`` for a scene whose native frame is ``native_px`` at 0.5′."""
        return (max(8, round(native_px[0] * self.scale)), max(8, round(native_px[1] * self.scale)))

    def picture_widths(self, width_px: int) -> float:
        """Viewing distance in picture widths at which one pixel subtends ``pitch_arcmin``."""
        half_field = math.atan(0.5 * width_px * math.tan(math.radians(self.pitch_arcmin / 60)))
        return 1.0 / (2.0 * math.tan(half_field))


#: The sizes, by name.
SIZES = {
    "tiny": FigureSize("tiny", 0.25, spp=16, truth_spp=128, step_dpt=1.0,
                       wavelengths_per_channel=1),
    "small": FigureSize("small", 0.5, spp=32, truth_spp=512),
    "full": FigureSize("full", 1.0, spp=64, truth_spp=1024),
}


def figure_size(name: str | FigureSize) -> FigureSize:
    """The :class:`FigureSize` called ``name`` (one of :data:`SIZES`), or ``name`` itself."""
    if isinstance(name, FigureSize):
        return name
    return SIZES[one_of(name, "size", tuple(SIZES))]
