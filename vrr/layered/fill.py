"""Pull-push fill: plausible values for unknown pixels from the known ones around them.

Used to invent the background hidden behind a foreground edge when no ``behind`` layer says
what is there, so a blurred, partly transparent foreground edge reveals the surrounding
background rather than black.

Notes
-----
Gortler et al. (1996, "The Lumigraph", §3.3) pull-push: *pull* builds a pyramid of
confidence-weighted 2 × 2 averages (confidence = known fraction, capped at 1); *push* walks
back down, blending each level with the bilinear upsampling of the coarser one in proportion
to the missing confidence. Known pixels keep their values exactly; an unknown pixel gets a
smooth average of the known pixels nearest to it, at the scale of its distance to them.

Hand-written on purpose: scikit-image's ``inpaint_biharmonic`` also fills smoothly but solves a
sparse system, about 10× slower already for a 60 × 80 hole in a 120 × 160 window (4 ms against
39 ms, 5 channels, on the 2-core CI machine) and growing faster than the pixel count; a
nearest-known fill (``scipy.ndimage.distance_transform_edt`` indices) is faster but smears the
edge pixels into streaks. Pull-push is linear in the pixels and smooth at the hole's scale.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["pull_push"]


def _blocks(a: np.ndarray) -> np.ndarray:
    """Sum of each 2 × 2 block of the last two axes (both even)."""
    return a[..., 0::2, 0::2] + a[..., 1::2, 0::2] + a[..., 0::2, 1::2] + a[..., 1::2, 1::2]


def _down(values: np.ndarray, weight: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One pull step: ``(C, h, w)`` values and ``(h, w)`` confidence to half size."""
    h, w = weight.shape
    ph, pw = h % 2, w % 2
    if ph or pw:
        values = np.pad(values, ((0, 0), (0, ph), (0, pw)))
        weight = np.pad(weight, ((0, ph), (0, pw)))
    wsum = _blocks(weight)
    vsum = _blocks(values * weight)
    mean = np.zeros_like(vsum)
    np.divide(vsum, wsum, out=mean, where=wsum > 0)
    return mean, np.minimum(wsum, 1.0).astype(weight.dtype)


def _up(values: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Bilinear 2× upsampling of ``(C, h, w)`` (pixel centres at half-integers) cropped to
    ``shape``."""
    padded = np.pad(values, ((0, 0), (1, 1), (1, 1)), mode="edge")
    # fine pixel 2i lies a quarter of a coarse pixel before coarse centre i, 2i + 1 after it:
    # 2i → 0.25·c(i−1) + 0.75·c(i), 2i+1 → 0.75·c(i) + 0.25·c(i+1); padded[i + 1] = c(i)
    a = padded[:, :-1]
    b = padded[:, 1:]
    tall = np.empty((values.shape[0], 2 * values.shape[1], padded.shape[2]), dtype=values.dtype)
    tall[:, 0::2] = 0.25 * a[:, :-1] + 0.75 * b[:, :-1]
    tall[:, 1::2] = 0.75 * a[:, 1:] + 0.25 * b[:, 1:]
    a = tall[:, :, :-1]
    b = tall[:, :, 1:]
    wide = np.empty((values.shape[0], tall.shape[1], 2 * values.shape[2]), dtype=values.dtype)
    wide[:, :, 0::2] = 0.25 * a[:, :, :-1] + 0.75 * b[:, :, :-1]
    wide[:, :, 1::2] = 0.75 * a[:, :, 1:] + 0.25 * b[:, :, 1:]
    return wide[:, : shape[0], : shape[1]]


def pull_push(
    values: npt.ArrayLike, known: npt.ArrayLike, *, channel_axis: int = -1
) -> npt.NDArray[np.float64]:
    """Fill the unknown pixels of ``values`` by pull-push interpolation of the known ones.

    Parameters
    ----------
    values : (H, W, C) array (channels on ``channel_axis``)
        Values; those at unknown pixels are ignored.
    known : (H, W) bool array
        Which pixels are known.
    channel_axis : {-1, 2, 0}, default -1
        The axis of ``values`` holding the channels.

    Returns
    -------
    array like ``values``, float64 (float32 for float32 input)
        ``values`` at known pixels, the interpolation elsewhere; all zeros when nothing is
        known.
    """
    v = np.asarray(values)
    v = v.astype(np.float32 if v.dtype == np.float32 else np.float64, copy=False)
    k = np.asarray(known, dtype=bool)
    if channel_axis not in (-1, 0, 2):
        raise ValueError(f"channel_axis must be -1, 0 or 2, got {channel_axis!r}")
    if v.ndim != 3:
        raise ValueError(f"values must be (H, W, C) and known (H, W); got {v.shape} and {k.shape}")
    planar = np.ascontiguousarray(np.moveaxis(v, channel_axis, 0))
    if k.shape != planar.shape[1:]:
        raise ValueError(f"values must be (H, W, C) and known (H, W); got {v.shape} and {k.shape}")
    if k.all():
        return v.copy()
    if not k.any():
        return np.zeros_like(v)
    levels = [(np.where(k, planar, 0.0).astype(v.dtype), k.astype(v.dtype))]
    while max(levels[-1][1].shape) > 1:
        levels.append(_down(*levels[-1]))
    filled = levels[-1][0]
    for values_l, weight_l in reversed(levels[:-1]):
        up = _up(filled, weight_l.shape)
        filled = weight_l * values_l + (1.0 - weight_l) * up
    return np.moveaxis(np.where(k, planar, filled), 0, channel_axis)
