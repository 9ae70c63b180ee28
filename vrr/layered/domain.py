"""Where each dioptric plane lives in the image: its pixels, their weights and the plane boxes.

The image and its behind layers are split onto the planes (:func:`vrr.layered.planes.split`)
and extended beyond the frame's edges by the largest PSF's radius (:mod:`vrr.layered.border`;
an overscan margin in the input does better). Each plane's pixels are listed once
(:mod:`vrr.layered.plane_pixels`), only as far as its PSF's radius beyond the returned frame
(further its light reaches nothing returned), and the plane is worked on only inside its
bounding box grown by its PSF's radius, so the cost follows the area the plane covers, not the
whole frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vrr.layered.border import EDGE_MODE, extend_frame
from vrr.layered.edges import OpenDistance, edge_distance_px
from vrr.layered.plane_pixels import PlanePixels, bin_values
from vrr.layered.planes import split
from vrr.layered.pyramid import downsample
from vrr.threads import Workers, frame_threads

__all__ = ["Domain", "bounding_box", "grow_box", "used_planes"]


def bounding_box(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    """``(r0, r1, c0, c1)`` of the true pixels of ``mask`` (``None`` if there are none)."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


def _plane_boxes(pixels: list[PlanePixels], n_planes: int) -> dict[int, tuple[int, int, int, int]]:
    """Bounding box ``(r0, r1, c0, c1)`` of the pixels with weight on each plane, any layer."""
    each = np.stack([p.boxes() for p in pixels])
    box = np.concatenate([each[:, :, 0:1].min(axis=0), each[:, :, 1:2].max(axis=0),
                          each[:, :, 2:3].min(axis=0), each[:, :, 3:4].max(axis=0)], axis=1)
    return {j: tuple(int(v) for v in box[j]) for j in range(n_planes) if box[j, 1] > 0}


def _binned(rgb, flat, weight, upper, cell, grid, s: int) -> np.ndarray:
    """Premultiplied colour, ``w`` and ``w⁺`` (if given) of the listed pixels, binned:
    ``(5, *grid)`` (4 without ``w⁺``)."""
    values = np.empty((4 if upper is None else 5, flat.size))  # float64, what bincount sums in
    np.multiply(rgb.reshape(3, -1)[:, flat], weight, out=values[:3])
    values[3] = weight
    if upper is not None:
        values[4] = upper
    return bin_values(cell, values, *grid, s)


def _split_extended(vergence, lower, t, margin: int, planes):
    """:func:`split` of a vergence image extended by ``margin``, given the frame's own split
    (the extension keeps the frame's pixels: only the four bands around it are split)."""
    lo = np.empty(vergence.shape, dtype=np.int32)
    tt = np.empty(vergence.shape, dtype=np.float32)
    inner = slice(margin, vergence.shape[0] - margin), slice(margin, vergence.shape[1] - margin)
    lo[inner], tt[inner] = lower, t
    for band in ((slice(0, margin), slice(None)), (slice(inner[0].stop, None), slice(None)),
                 (inner[0], slice(0, margin)), (inner[0], slice(inner[1].stop, None))):
        lo[band], tt[band] = split(vergence[band], planes)
    return lo, tt


def _pad_end(a: np.ndarray, extra: tuple[int, int]) -> np.ndarray:
    """``a``'s last two axes extended by ``extra`` at their ends, repeating the edge."""
    if extra == (0, 0):  # (np.pad copies even then)
        return a
    return np.pad(a, ((0, 0),) * (a.ndim - 2) + ((0, extra[0]), (0, extra[1])), mode="edge")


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
        lo = np.ravel(lower)
        tt = np.ravel(t)
        used |= np.bincount(lo[tt < 1.0], minlength=n_planes)[:n_planes] > 0
        used[1:] |= np.bincount(lo[tt > 0.0], minlength=n_planes)[: n_planes - 1] > 0
    return np.flatnonzero(used)


def _own_reach(lower, t, reach_px) -> np.ndarray:
    """``(H, W)`` the blur radius of the planes each front pixel has weight on, px
    (``reach_px`` ``(P + 1,)`` each plane's radius; a plane without a PSF holds none)."""
    reach = np.asarray(reach_px, dtype=np.float32)
    return np.maximum(np.where(t < 1.0, reach[lower], 0.0),
                      np.where(t > 0.0, reach[np.minimum(lower + 1, reach.size - 1)], 0.0))


@dataclass
class Domain:
    """The image and its layers, extended by ``margin`` beyond the frame, split onto the planes."""

    rgb: np.ndarray
    vergence: np.ndarray
    lower: np.ndarray
    t: np.ndarray
    layers: list
    planes: np.ndarray
    exempt_planes: int | tuple  #: one ``m`` for all planes, or one per plane
    margin: int
    boxes: dict
    pixels: list  #: :class:`PlanePixels` of the front surface, then of each behind layer
    farthest: np.ndarray  #: (H, W) the farthest vergence of any layer at each pixel
    frame: tuple  #: ``(r0, r1, c0, c1)`` of the frame returned (the input less its overscan)
    #: (H, W) the blur radius of the front's planes at each pixel, px, and ``(P + 1,)`` each
    #: plane's: what plane ``j`` holds behind the front is seen only near where the front stops
    #: hiding it (:meth:`seen_behind`, :mod:`vrr.layered.edges`)
    own_reach: np.ndarray | None = None
    reach: np.ndarray | None = None
    #: (H, W) a lower bound of each pixel's distance to the front's nearest occluding edge, px
    edge_px: np.ndarray | None = None
    #: the front's distances to where it lies farther than a vergence (:meth:`seen_behind`)
    opening: OpenDistance | None = None
    #: :meth:`_open_blocks`'s last map, with the vergence it was measured from
    _open: tuple | None = field(default=None, repr=False)

    @classmethod
    def padded(cls, rgb, vergence, lower, t, layers, planes, exempt_planes, *, margin, block=1,
               edge=EDGE_MODE, inset=0, reach_px=None):
        height, width = np.shape(vergence)
        frame = (margin + inset, margin + height - inset, margin + inset, margin + width - inset)
        # on the bottom and right up to a whole number of ``block`` pixels (the coarsest
        # pyramid level's blocks)
        extra = (-(height + 2 * margin) % block, -(width + 2 * margin) % block)

        def prepared(item):
            colour, verg, lo, tt = item
            if margin:
                # the frame's edges: extended by ``margin`` in the way ``edge`` says
                # (vrr.layered.border) and the extension split onto the planes
                colour, verg, _ = extend_frame(colour, verg, margin=margin, mode=edge)
                lo, tt = _split_extended(verg, lo, tt, margin, planes)
            # colour channel-first, the layout the planes work in
            colour = np.moveaxis(np.asarray(colour, dtype=np.float32), -1, 0)
            colour, verg, lo, tt = (_pad_end(a, extra) for a in (
                colour, verg, lo.astype(np.int32, copy=False), tt.astype(np.float32, copy=False)))
            pixels = PlanePixels.of_split(lo, tt, planes.size, reach_px=reach_px,
                                          frame=None if reach_px is None else frame)
            return np.ascontiguousarray(colour), verg, lo, tt, pixels

        # the layers are independent: a thread each, as vrr.threads allows for the frame (the
        # sort, the indexing and the copies release the GIL)
        items = [(rgb, vergence, lower, t)] + [(b_rgb, bv, lo, tt) for b_rgb, lo, tt, bv in layers]
        with Workers(frame_threads((height + 2 * margin) * (width + 2 * margin),
                                   len(items))) as workers:
            done = [f.result() for f in [workers.submit(prepared, item) for item in items]]
        rgb_p, vergence_p, lower_p, t_p, _ = done[0]
        layers_p = [(c, lo, tt, v) for c, v, lo, tt, _ in done[1:]]
        pixels = [d[4] for d in done]
        farthest = vergence_p
        for _, _, _, bv in layers_p:
            farthest = np.minimum(farthest, bv)
        distance = own_reach = None
        if reach_px is not None:
            distance = edge_distance_px(vergence_p)
            own_reach = _own_reach(lower_p, t_p, reach_px)
        return cls(rgb_p, vergence_p, lower_p, t_p, layers_p, planes, exempt_planes, margin,
                   _plane_boxes(pixels, planes.size), pixels, farthest, frame, own_reach,
                   None if reach_px is None else np.asarray(reach_px), distance,
                   None if reach_px is None else OpenDistance(vergence_p))

    @property
    def shape(self) -> tuple[int, int]:
        return self.vergence.shape

    def near_edge(self, j: int) -> float:
        """``p_{j+m}``: front surfaces at or nearer than this hide plane ``j``."""
        m = self.exempt_planes
        k = j + (m if np.ndim(m) == 0 else m[j])  # one m for all planes, or one per plane
        return float(self.planes[k]) if k < self.planes.size else math.inf

    def spare(self, win, s: int) -> tuple[tuple[int, int], tuple[int, int]]:
        """Margins of ``win`` (fine px) beyond the frame, in pixels of level ``s``, less one
        (the bilinear interpolation back up reads one coarse neighbour): what a plane's light
        sends there is never returned (:func:`vrr.layered.convolve.convolve_pairs`)."""
        r0, r1, c0, c1 = self.frame
        sides = ((r0 - win[0].start, win[0].stop - r1), (c0 - win[1].start, win[1].stop - c1))
        return tuple(tuple(max(0, d // s - 1) for d in side) for side in sides)  # type: ignore

    def own(self, j: int, win, s: int = 1, *, upper: bool = True) -> np.ndarray:
        """Plane ``j``'s premultiplied front colour, coverage ``w`` and ``w⁺``: ``(5, h, w)``
        on window ``win`` (whole blocks of ``s``) box-averaged by ``s`` (without ``w⁺``:
        ``(4, h, w)``)."""
        flat, weight, up, cell, hc, wc = self.pixels[0].within(j, win, s)
        return _binned(self.rgb, flat, weight, up if upper else None, cell, (hc, wc), s)

    def behind(self, j: int, win, s: int = 1, *, upper: bool = True):
        """What plane ``j`` holds behind its occluders, on ``win`` box-averaged by ``s``.

        Its hidden pixels are those whose front surface lies at or nearer than
        :meth:`near_edge` (and near enough where it does not to be seen, :meth:`seen_behind`);
        at each, the first behind surface beyond that edge tells what the plane holds there
        (its colour, ``w`` and ``w⁺`` on the plane; ``upper=False`` leaves ``w⁺`` out).
        Returns ``(fill (5, h, w) or None, unknown (h, w) or None)``, ``unknown`` the share of
        each block hidden but told by no layer (``None`` where neither has anything).
        """
        edge = self.near_edge(j)
        fill = None
        front_v = self.vergence.ravel()
        for k, (b_rgb, _, _, bv) in enumerate(self.layers):
            flat, weight, up, cell, hc, wc = self.pixels[k + 1].within(j, win, s)
            # hidden by the front and by every layer before this one, this one behind, and
            # near enough where the front stops hiding it to be seen past it
            take = (front_v[flat] >= edge) & (bv.ravel()[flat] < edge)
            if self.opening is not None:
                take &= self.seen_behind(j, *np.divmod(flat, self.shape[1]))
            for b_earlier in self.layers[:k]:
                take &= b_earlier[3].ravel()[flat] >= edge
            if not take.any():
                continue
            binned = _binned(b_rgb, flat[take], weight[take], up[take] if upper else None,
                             cell[take], (hc, wc), s)
            fill = binned if fill is None else fill + binned
        return fill, self._unknown(j, edge, win, s)

    def seen_behind(self, j: int, rows, cols) -> np.ndarray:
        """Whether what plane ``j`` holds behind the front at the pixels ``(rows, cols)``
        (index arrays of the domain, broadcast together) can be seen: where the front stops
        hiding it (lies farther than :meth:`near_edge`) lies within the blur radii of the
        front's planes and plane ``j``'s (:mod:`vrr.layered.edges`). Needs ``reach_px``."""
        block = self.opening.block
        distance = self._open_blocks(j)[rows // block, cols // block]
        return distance - self.own_reach[rows, cols] <= self.reach[j]

    def _open_blocks(self, j: int) -> np.ndarray:
        """:meth:`vrr.layered.edges.OpenDistance.blocks` for plane ``j``'s hiding vergence."""
        edge = self.near_edge(j)
        held = self._open
        if held is None or held[0] != edge:  # (the planes ask in turn, each for its own)
            held = self._open = (edge, self.opening.blocks(edge))
        return held[1]

    def edge_free(self, j: int, win, s: int) -> np.ndarray | None:
        """``(h, w)`` on ``win`` in blocks of ``s``: where plane ``j`` can be blocked by nothing,
        no occluding edge of the front lying within its blur radius and that of the nearest
        planes (:mod:`vrr.layered.edges`); None where that is nowhere."""
        if self.edge_px is None:
            return None
        nearer = [int(self.reach[k]) for k in self.boxes if k > j]
        reach = float(self.reach[j]) + (max(nearer) if nearer else 0.0)
        part = self.edge_px[win]
        if s > 1:
            part = part.reshape(part.shape[0] // s, s, part.shape[1] // s, s).min(axis=(1, 3))
        free = part > reach
        return free if free.any() else None

    def _unknown(self, j: int, edge: float, win, s: int) -> np.ndarray | None:
        mask = self.farthest[win] >= edge
        if self.opening is not None:
            (r0, r1, _), (c0, c1, _) = (w.indices(n) for w, n in zip(win, self.shape, strict=True))
            mask &= self.seen_behind(j, np.arange(r0, r1)[:, None], np.arange(c0, c1)[None, :])
        box = bounding_box(mask)
        if box is None:
            return None
        r0, r1, c0, c1 = box[0] // s * s, -(-box[1] // s) * s, box[2] // s * s, -(-box[3] // s) * s
        unknown = np.zeros((mask.shape[0] // s, mask.shape[1] // s), dtype=np.float32)
        part = mask[r0:r1, c0:c1].astype(np.float32)[None]
        unknown[r0 // s : r1 // s, c0 // s : c1 // s] = downsample(part, s)[0] if s > 1 else part[0]
        return unknown
