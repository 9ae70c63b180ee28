"""Each plane's pixels as a list, binned straight onto a window of any pyramid level.

A pixel of vergence ``v`` with ``p_i ≤ v < p_{i+1}`` lies on two planes only (weight ``1 − t``
on plane ``i``, ``t`` on plane ``i + 1``; :func:`vrr.layered.planes.split`), so of the ~40
planes' windows each pixel touches two. :class:`PlanePixels` lists, grouped by plane, the pixels
with weight on it (flat index, row, column, weight ``w`` and upper weight ``w⁺``: the share from
vergences at or nearer than the plane, see :mod:`vrr.layered.occlusion`), and :meth:`bin`
sums any per-pixel values over the ``s × s`` blocks of a window (``numpy.bincount``) — the box
average of :func:`vrr.layered.pyramid.downsample` of the dense weight images, at a cost that
follows the plane's own pixels instead of its window's area at full resolution.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PlanePixels"]


@dataclass(frozen=True)
class PlanePixels:
    """The pixels with weight on each plane of one layer's split, grouped by plane."""

    flat: np.ndarray  #: (n,) int64 flat index into the (H, W) image
    rows: np.ndarray  #: (n,) int64
    cols: np.ndarray  #: (n,) int64
    weight: np.ndarray  #: (n,) float32, ``w_j`` at the pixel
    upper: np.ndarray  #: (n,) float32, ``w⁺_j`` at the pixel
    starts: np.ndarray  #: (P + 1,) plane ``j``'s entries are ``starts[j]:starts[j + 1]``

    @classmethod
    def of_split(cls, lower: np.ndarray, t: np.ndarray, n_planes: int) -> PlanePixels:
        """From :func:`~vrr.layered.planes.split`'s ``(lower, t)`` of an ``(H, W)`` image."""
        lo = lower.ravel().astype(np.int32, copy=False)
        tt = t.ravel().astype(np.float32, copy=False)
        one = np.float32(1)
        # plane lower: 1 − t (all of it from at or nearer than the plane); plane lower + 1: t,
        # which counts as "at or nearer" only where the vergence sits on that plane (t = 1,
        # the nearest plane, where vergences are clamped)
        near = tt > 0
        far = tt < one
        index = np.arange(lo.size, dtype=np.int64)
        flat = np.concatenate([index[far], index[near]])
        plane = np.concatenate([lo[far], lo[near] + 1])
        weight = np.concatenate([one - tt[far], tt[near]])
        upper = np.concatenate([one - tt[far], np.where(tt[near] >= one, tt[near], 0)])
        order = np.argsort(plane, kind="stable")
        plane = plane[order]
        flat = flat[order]
        width = lower.shape[1]
        return cls(flat, flat // width, flat % width, weight[order], upper[order].astype(np.float32),
                   np.searchsorted(plane, np.arange(n_planes + 1)))

    def span(self, j: int) -> slice:
        return slice(int(self.starts[j]), int(self.starts[j + 1]))

    def box(self, j: int) -> tuple[int, int, int, int] | None:
        """``(r0, r1, c0, c1)`` of plane ``j``'s pixels (``None`` if it has none)."""
        span = self.span(j)
        if span.start == span.stop:
            return None
        rows, cols = self.rows[span], self.cols[span]
        return int(rows.min()), int(rows.max()) + 1, int(cols.min()), int(cols.max()) + 1

    def within(self, j: int, win: tuple[slice, slice], s: int):
        """Plane ``j``'s entries inside ``win`` (whole ``s``-blocks) and each one's block.

        Returns ``(entries, cell, hc, wc)``: ``entries`` indexes the lists (a slice when all of
        the plane's pixels are inside), ``cell`` the flat block index in the ``(hc, wc)`` grid.
        """
        span = self.span(j)
        rows, cols = self.rows[span], self.cols[span]
        (r0, r1), (c0, c1) = (win[0].start, win[0].stop), (win[1].start, win[1].stop)
        entries: slice | np.ndarray = span
        if rows.size and (rows.min() < r0 or rows.max() >= r1 or cols.min() < c0
                          or cols.max() >= c1):
            inside = np.flatnonzero((rows >= r0) & (rows < r1) & (cols >= c0) & (cols < c1))
            rows, cols = rows[inside], cols[inside]
            entries = inside + span.start
        hc, wc = (r1 - r0) // s, (c1 - c0) // s
        return entries, (rows - r0) // s * wc + (cols - c0) // s, hc, wc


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
