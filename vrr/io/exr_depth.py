"""Depth channels to metres of z-depth: units, integer channels, sky, radial distance.

What :mod:`vrr.io.exr` does with the numbers of a depth channel, in this order:

1. **Units.** ``depth_scale`` is metres per stored unit (default 1: the channel is in
   metres). An integer (``UINT``) channel has no natural unit and is refused unless a scale
   is given (``0.001`` for millimetres).
2. **Errors.** NaN or negative depth is refused, never passed on.
3. **Sky.** ``0`` ("no hit", what most renderers write there) and anything at or beyond
   :data:`SKY_DEPTH_M` (Blender writes about ``1e10`` for the sky) read as ``+inf``.
4. **Kind.** A radial distance ``r`` (along the pixel's ray) becomes z-depth
   ``z = r / sqrt(1 + tx² + ty²)``, with ``(tx, ty)`` the pixel centre's tangent-plane
   coordinates: vrr's images are rectilinear with pitch ``p`` at the centre, so
   ``tx = (column + 0.5 - cx) tan p`` about the display window's centre ``cx`` (likewise
   ``ty``). This needs the camera's field: the file's ``vrr.pitch_arcmin`` or the caller's.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from vrr.io.exr_channels import DEPTH_KINDS, RADIAL_CHANNELS
from vrr.units import ARCMIN_RAD

__all__ = ["SKY_DEPTH_M", "depth_kind_of", "depth_metres"]

#: Depth at or beyond this (metres) is the sky (Blender's ~1e10); vrr's depth range ends at
#: 0.1 D = 10 m anyway, so nothing real is lost.
SKY_DEPTH_M = 1e9


def depth_kind_of(channel: str, depth_kind: str | None) -> str:
    """``depth_kind`` if given (checked), else ``"radial"`` for :data:`RADIAL_CHANNELS`, else
    ``"z"``."""
    if depth_kind is None:
        return "radial" if channel.endswith(RADIAL_CHANNELS) else "z"
    if depth_kind not in DEPTH_KINDS:
        raise ValueError(f"depth_kind must be one of {', '.join(map(repr, DEPTH_KINDS))}, "
                         f"got {depth_kind!r}")
    return depth_kind


def depth_metres(
    values: npt.NDArray, *, channel: str, file: str, kind: str, depth_scale: float | None,
    pitch_arcmin: float | None, centre_px: tuple[float, float],
) -> npt.NDArray[np.float32]:
    """z-depth in metres (float32, ``+inf`` for sky) of a stored depth channel.

    Parameters
    ----------
    values : (H, W) array
        The channel as stored (float16, float32 or uint32).
    channel, file : str
        For the messages.
    kind : {"z", "radial"}
        What the values measure (:func:`depth_kind_of`).
    depth_scale : float or None
        Metres per stored unit; required for integer channels.
    pitch_arcmin : float or None
        Pixel pitch at the image centre; required for ``kind="radial"``.
    centre_px : (cx, cy)
        The optical axis in array pixel coordinates (the display window's centre).

    Raises
    ------
    ValueError
        Integer channel without a scale, a bad scale, NaN or negative values, radial depth
        without a pitch.
    """
    integer = np.issubdtype(values.dtype, np.integer)
    if depth_scale is None:
        if integer:
            raise ValueError(
                f"{file!r}: depth channel {channel!r} holds integers, whose unit the file does "
                f"not say; give depth_scale= in metres per unit (e.g. 0.001 for "
                f"millimetres)"
            )
        scale = 1.0
    else:
        scale = float(depth_scale)
        if not (math.isfinite(scale) and scale > 0.0):
            raise ValueError(f"depth_scale must be a finite number of metres per unit > 0, "
                             f"got {depth_scale!r}")
    depth = np.asarray(values, dtype=np.float32)
    if integer or scale != 1.0:
        depth = depth * np.float32(scale)
    else:
        depth = depth.copy()
    if np.isnan(depth).any() or (depth < 0).any():
        raise ValueError(f"{file!r}: depth channel {channel!r} holds NaN or negative values")
    depth[(depth == 0.0) | (depth >= SKY_DEPTH_M)] = np.inf
    if kind == "radial":
        if pitch_arcmin is None:
            raise ValueError(
                f"{file!r}: depth channel {channel!r} is a radial distance (along each ray); "
                f"turning it into z-depth needs the camera's field: give pitch_arcmin=, "
                f"or depth_kind='z' if it is z-depth"
            )
        step = math.tan(float(pitch_arcmin) * ARCMIN_RAD)
        height, width = depth.shape
        tx = ((np.arange(width) + 0.5 - centre_px[0]) * step).astype(np.float32)
        ty = ((np.arange(height) + 0.5 - centre_px[1]) * step).astype(np.float32)
        depth /= np.sqrt(1.0 + tx[None, :] ** 2 + ty[:, None] ** 2, dtype=np.float32)
    return depth
