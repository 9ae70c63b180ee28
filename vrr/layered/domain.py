"""Where each dioptric plane lives in the image: per-pixel plane weights and plane boxes.

The image and its behind layers are split onto the planes (:func:`vrr.layered.planes.split`)
and extended beyond the frame's edges by the largest PSF's radius (:mod:`vrr.layered.border`;
an overscan margin in the input does better). Each plane is then worked on only
inside its bounding box grown by its PSF's radius, so the cost follows the area the plane
covers, not the whole frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vrr.layered.border import EDGE_MODE, extend_frame
from vrr.layered.planes import split

__all__ = ["Domain", "plane_weight", "upper_weight", "bounding_box", "grow_box", "used_planes"]


def plane_weight(lower: np.ndarray, t: np.ndarray, j: int) -> np.ndarray:
    """Weight of plane ``j`` at each pixel from the split ``(lower, t)`` (``t``'s dtype)."""
    zero = t.dtype.type(0)
    return np.where(lower == j, 1 - t, np.where(lower == j - 1, t, zero))


def upper_weight(lower: np.ndarray, t: np.ndarray, j: int) -> np.ndarray:
    """The part of plane ``j``'s weight from vergences at or nearer than the plane itself.

    That is the share of the pixels with ``lower == j`` (``v`` in ``[p_j, p_{j+1})``) and of
    those exactly on ``p_j`` from below (``t == 1``: only the nearest plane, where vergences
    are clamped).
    """
    zero = t.dtype.type(0)
    return np.where(lower == j, 1 - t, np.where((lower == j - 1) & (t >= 1), t, zero))


def bounding_box(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    """``(r0, r1, c0, c1)`` of the true pixels of ``mask`` (``None`` if there are none)."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


def _plane_boxes(splits, n_planes: int) -> dict[int, tuple[int, int, int, int]]:
    """Bounding box ``(r0, r1, c0, c1)`` of the pixels with weight on each plane."""
    big = np.iinfo(np.int64).max
    r0 = np.full(n_planes, big)
    c0 = np.full(n_planes, big)
    r1 = np.full(n_planes, -1)
    c1 = np.full(n_planes, -1)
    for lower, t in splits:
        rows, cols = np.indices(lower.shape)
        for plane, keep in ((lower, t < 1.0), (lower + 1, t > 0.0)):
            p, r, c = plane[keep], rows[keep], cols[keep]
            np.minimum.at(r0, p, r)
            np.maximum.at(r1, p, r)
            np.minimum.at(c0, p, c)
            np.maximum.at(c1, p, c)
    return {j: (int(r0[j]), int(r1[j]) + 1, int(c0[j]), int(c1[j]) + 1)
            for j in range(n_planes) if r1[j] >= 0}


def grow_box(box, margin: int, shape) -> tuple[slice, slice]:
    """The box grown by ``margin`` on every side and clipped to ``shape``, as slices."""
    r0, r1, c0, c1 = box
    return (
        slice(max(r0 - margin, 0), min(r1 + margin, shape[0])),
        slice(max(c0 - margin, 0), min(c1 + margin, shape[1])),
    )


def used_planes(splits, n_planes: int) -> np.ndarray:
    """Indices of the planes that receive weight from any pixel."""
    used = np.zeros(n_planes, dtype=bool)
    for lower, t in splits:
        used[np.unique(lower[t < 1.0])] = True
        used[np.unique(lower[t > 0.0]) + 1] = True
    return np.flatnonzero(used)


@dataclass
class Domain:
    """The image and its layers, extended by ``margin`` beyond the frame, split onto the planes."""

    rgb: np.ndarray
    vergence: np.ndarray
    lower: np.ndarray
    t: np.ndarray
    layers: list
    planes: np.ndarray
    exempt_planes: int
    margin: int
    boxes: dict

    @classmethod
    def padded(cls, rgb, vergence, lower, t, layers, planes, exempt_planes, *, margin, block=1,
               edge=EDGE_MODE):
        # the frame's edges: extended by ``margin`` in the way ``edge`` says
        # (vrr.layered.border) and split onto the planes again, then on the bottom and right
        # up to a whole number of ``block`` pixels (the coarsest pyramid level's blocks)
        if margin:
            rgb, vergence, behind = extend_frame(
                rgb, vergence, [(b_rgb, bv) for b_rgb, _, _, bv in layers], margin=margin,
                mode=edge)
            lower, t = split(vergence, planes)
            layers = [(b_rgb, *split(bv, planes), bv) for b_rgb, bv in behind]
        rows, cols = np.shape(vergence)
        extra = (-rows % block, -cols % block)

        def pad(a):
            widths = ((0, extra[0]), (0, extra[1]))
            return np.pad(a, widths + ((0, 0),) * (a.ndim - 2), mode="edge")

        def planar(colour):  # (H, W, 3) -> (3, H, W) float32, the layout the planes work in
            return np.ascontiguousarray(np.moveaxis(np.asarray(colour, np.float32), -1, 0))

        def compact(lo, tt):
            return pad(lo.astype(np.int32)), pad(tt.astype(np.float32))

        lower_p, t_p = compact(lower, t)
        layers_p = [(planar(pad(b_rgb)), *compact(lo, tt), pad(bv)) for b_rgb, lo, tt, bv in layers]
        boxes = _plane_boxes([(lower_p, t_p)] + [(lo, tt) for _, lo, tt, _ in layers_p], planes.size)
        return cls(planar(pad(np.asarray(rgb, dtype=np.float32))), pad(vergence), lower_p, t_p,
                   layers_p, planes, exempt_planes, margin, boxes)

    @property
    def shape(self) -> tuple[int, int]:
        return self.vergence.shape

    def near_edge(self, j: int) -> float:
        """``p_{j+m}``: front surfaces at or nearer than this hide plane ``j``."""
        k = j + self.exempt_planes
        return float(self.planes[k]) if k < self.planes.size else math.inf

    def premultiplied(self, j: int, win) -> tuple[np.ndarray, np.ndarray]:
        """Plane ``j``'s premultiplied front colour ``(3, h, w)`` and coverage in window ``win``."""
        w = plane_weight(self.lower[win], self.t[win], j)
        return w * self.rgb[(slice(None), *win)], w
