"""Each plane's pixels as a list, binned straight onto a window of any pyramid level.

A pixel of vergence ``v`` with ``p_i ≤ v < p_{i+1}`` lies on two planes only (weight ``1 − t``
on plane ``i``, ``t`` on plane ``i + 1``; :func:`vrr.layered.planes.split`), so of the ~40
planes' windows each pixel touches two. :class:`PlanePixels` lists, grouped by plane, the pixels
with weight on it (:meth:`PlanePixels.within` gives their flat indices, weights ``w`` and upper
weights ``w⁺`` — the share from vergences at or nearer than the plane, see
:mod:`vrr.layered.occlusion` — and their blocks of a window), and :func:`bin_values` sums any
per-pixel values over the ``s × s`` blocks (``numpy.bincount``): the box average of
:func:`vrr.layered.pyramid.downsample` of the dense weight images, at a cost that follows the
plane's own pixels instead of its window's area at full resolution.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PlanePixels", "bin_values"]


@dataclass(frozen=True)
class PlanePixels:
    """The pixels with weight on each plane of one layer's split, grouped by plane.

    Plane ``j`` holds the pixels with ``lower == j`` and ``t < 1`` (weight ``1 − t``) and those
    with ``lower == j − 1`` and ``t > 0`` (weight ``t``): two runs of pixels sorted by ``lower``.
    """

    width: int  #: the image's width, px
    t: np.ndarray  #: (H W,) float32, the split's ``t``
    far: np.ndarray  #: int32 flat indices with ``t < 1``, sorted by ``lower``
    far_starts: np.ndarray  #: (P + 1,) where each ``lower`` begins in ``far``
    near: np.ndarray  #: int32 flat indices with ``t > 0``, sorted by ``lower``
    near_starts: np.ndarray  #: (P + 1,)

    @classmethod
    def of_split(cls, lower: np.ndarray, t: np.ndarray, n_planes: int, *,
                 frame: tuple[int, int, int, int] | None = None,
                 reach_px: np.ndarray | None = None) -> PlanePixels:
        """From :func:`~vrr.layered.planes.split`'s ``(lower, t)`` of an ``(H, W)`` image.

        With ``frame`` ``(r0, r1, c0, c1)`` and ``reach_px`` (``(P,)``), plane ``j`` keeps only
        the pixels within ``reach_px[j]`` of the frame: its light reaches the frame from no
        further.
        """
        lo = lower.ravel()
        tt = t.ravel().astype(np.float32, copy=False)
        width = lower.shape[1]
        # (a stable sort of 16-bit keys is a radix sort: planes are at most MAX_PLANES)
        order = np.argsort(lo.astype(np.int16), kind="stable").astype(np.int32)
        runs = []
        if frame is not None:
            # each pixel's distance beyond the frame (the larger of its row's and column's)
            rows = np.arange(lower.shape[0])
            cols = np.arange(width)
            beyond = np.maximum.outer(np.maximum(frame[0] - rows, rows + 1 - frame[1]),
                                      np.maximum(frame[2] - cols, cols + 1 - frame[3])).ravel()
        for keep, shift in ((tt < 1, 0), (tt > 0, 1)):
            if frame is not None:
                keep &= beyond <= reach_px[shift:][lo]
            flat = order[keep[order]]
            counts = np.bincount(lo[flat], minlength=n_planes)
            runs += [flat, np.concatenate([[0], np.cumsum(counts)])]
        return cls(width, tt, *runs)

    def entries(self, j: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Plane ``j``'s pixels: flat indices, weights ``w`` and upper weights ``w⁺``."""
        far = self.far[self.far_starts[j] : self.far_starts[j + 1]]
        near = self.near[self.near_starts[j - 1] : self.near_starts[j]] if j else self.far[:0]
        t_far, t_near = self.t[far], self.t[near]
        one = np.float32(1)
        # from plane j − 1's range only the vergences on plane j (t = 1: the nearest plane,
        # where vergences are clamped) are at or nearer than the plane
        return (np.concatenate([far, near]), np.concatenate([one - t_far, t_near]),
                np.concatenate([one - t_far, np.where(t_near >= one, t_near, np.float32(0))]))

    def boxes(self) -> np.ndarray:
        """``(P, 4)`` rows ``(r0, r1, c0, c1)`` of each plane's pixels (``r1 = 0`` if none)."""
        n = self.far_starts.size - 1
        out = np.zeros((n, 4), dtype=np.int64)
        out[:, 0] = out[:, 2] = np.iinfo(np.int64).max
        for flat, starts, shift in ((self.far, self.far_starts, 0),
                                    (self.near, self.near_starts, 1)):
            present = np.flatnonzero(np.diff(starts) > 0)
            if present.size == 0:
                continue
            rows, cols = np.divmod(flat, self.width)
            first = starts[present]
            planes = present + shift  # (the run of lower == j is on plane j + shift)
            extremes = ((rows, np.minimum, 0), (rows, np.maximum, 1),
                        (cols, np.minimum, 0), (cols, np.maximum, 1))
            for k, (values, reduce, end) in enumerate(extremes):
                out[planes, k] = reduce(out[planes, k], reduce.reduceat(values, first) + end)
        return out

    def within(self, j: int, win: tuple[slice, slice], s: int):
        """Plane ``j``'s pixels inside ``win`` (whole ``s``-blocks) and each one's block.

        Returns ``(flat, weight, upper, cell, hc, wc)``: :meth:`entries` inside the window and
        the flat index of each one's block in the window's ``(hc, wc)`` grid of blocks.
        """
        flat, weight, upper = self.entries(j)
        rows, cols = np.divmod(flat, self.width)
        (r0, r1), (c0, c1) = (win[0].start, win[0].stop), (win[1].start, win[1].stop)
        if flat.size and (rows.min() < r0 or rows.max() >= r1 or cols.min() < c0
                          or cols.max() >= c1):
            inside = (rows >= r0) & (rows < r1) & (cols >= c0) & (cols < c1)
            flat, weight, upper, rows, cols = (a[inside] for a in (flat, weight, upper, rows, cols))
        hc, wc = (r1 - r0) // s, (c1 - c0) // s
        return flat, weight, upper, (rows - r0) // s * wc + (cols - c0) // s, hc, wc


def bin_values(cell: np.ndarray, values: np.ndarray, hc: int, wc: int, s: int) -> np.ndarray:
    """Mean over each ``s × s`` block of ``(k, n)`` values at pixels ``cell`` (others 0)."""
    out = np.empty((values.shape[0], hc, wc), dtype=np.float32)
    if cell.size == 0:  # (bincount of nothing is an integer array)
        out[:] = 0.0
        return out
    scale = 1.0 / (s * s)
    for k, v in enumerate(values):
        counts = np.bincount(cell, weights=v, minlength=hc * wc)
        if s > 1:
            counts *= scale
        out[k] = counts.reshape(hc, wc)
    return out
