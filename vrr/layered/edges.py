"""Occluding edges of a vergence map, and where what lies behind a surface can be seen.

A surface hidden behind a nearer one at pixel ``x`` is seen only through the pupil points whose
rays pass where the nearer surface stops hiding it. Through pupil point ``u`` a point at
vergence ``v`` is displaced by ``(v − v_s) u`` (``v_s`` the sharp vergence; the eye's other
aberrations move both surfaces alike), so the two surfaces are displaced relative to each other
by ``(v_f − v_b) u``: the hidden point shows only if, within ``|v_f − v_b| a`` of ``x`` (``a``
the pupil radius), the front lies farther than what hides it, and that distance is at most the
sum of the two surfaces' geometric blur radii ``R_f + R_b``
(``|v_f − v_b| ≤ |v_f − v_s| + |v_s − v_b|``). Farther away, the front hides it through the
whole pupil's parallax and it is never seen (:class:`OpenDistance`).

It is where the front *stops hiding*, not any occluding edge: a card standing on a ground has
occluding edges, but they are the card's, and no ray passes the ground to the sky behind it
there. Counting every occluding edge (as before) kept the sky behind the road's ground near the
signs, and through the off-axis cells of ``subapertures=3`` the ground's planes, displaced apart
by their parallax difference, let it through in bands: 42.79 dB against 43.28 dB with one
aperture on the bundled road (512 × 384, against the ray-traced eye); with the rule 44.95
against 43.59 dB (docs/guide/occlusion-accuracy.md, "The rest of the loss, found and fixed").

Left in, such hidden content is blocked only by the blurred coverage of the surface in front,
which covers it exactly only while the planes of that surface form a partition of unity: with
sub-apertures they do not (through an off-axis cell neighbouring planes are displaced by their
parallax difference, and their coverages overlap and part in bands). On the road, the sky that
the depth-peeled second layer puts behind the ground leaked through those bands and cost
``subapertures=3`` about 6 dB; a continuous ground hides the sky everywhere, so nothing behind
it is kept (:meth:`vrr.layered.domain.Domain.behind`).

An occluding edge is the nearer pixel of a jump of at least :data:`SELF_OCCLUSION_DPT` between
4-neighbours (the self-occlusion tolerance of :mod:`vrr.layered.occlusion`: a continuous
surface, a ground or a cube's side, changes less than that from one pixel to the next).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["SELF_OCCLUSION_DPT", "EDGE_BLOCK_PX", "occluding_edges", "edge_distance_px",
           "OpenDistance"]

#: Surfaces nearer than this (D) do not block a plane, and a jump of at least this much between
#: neighbouring pixels is an occluding edge (:mod:`vrr.layered.occlusion`'s module notes).
SELF_OCCLUSION_DPT = 0.5
#: Side (px) of the blocks on which the distance to the edges is measured (a lower bound).
EDGE_BLOCK_PX = 4


def occluding_edges(vergence_dpt: npt.ArrayLike, *,
                    jump_dpt: float = SELF_OCCLUSION_DPT) -> npt.NDArray[np.bool_]:
    """``(H, W)``: the nearer pixel of each jump of at least ``jump_dpt`` (D) between
    4-neighbours of the vergence map (D)."""
    v = np.asarray(vergence_dpt, dtype=np.float64)
    edge = np.zeros(v.shape, dtype=bool)
    for axis in (0, 1):
        jump = np.diff(v, axis=axis)
        before = [slice(None)] * 2
        after = [slice(None)] * 2
        before[axis], after[axis] = slice(None, -1), slice(1, None)
        edge[tuple(before)] |= jump <= -jump_dpt  # this side nearer
        edge[tuple(after)] |= jump >= jump_dpt
    return edge


def edge_distance_px(vergence_dpt: npt.ArrayLike, *, jump_dpt: float = SELF_OCCLUSION_DPT,
                     block: int = EDGE_BLOCK_PX) -> npt.NDArray[np.float32]:
    """``(H, W)`` a lower bound of each pixel's distance to the nearest occluding edge, px
    (``inf`` where there is none).

    Measured in chessboard steps between ``block × block`` blocks (a block holding an edge
    pixel is at 0): a pixel ``n ≥ 1`` blocks from every edge block is at least
    ``(n − 1) · block + 1`` pixels from every edge pixel, in either metric. A few
    milliseconds for a full frame, against the 0.2 s of an exact Euclidean transform.
    """
    return _block_distance(occluding_edges(vergence_dpt, jump_dpt=jump_dpt), block)


class OpenDistance:
    """Lower bounds of each pixel's distance to where the front lies farther than a given
    vergence, px, for many vergences of one map: how far a pixel is from where the front
    stops hiding what lies behind that vergence.

    Measured like :func:`edge_distance_px`, between ``block × block`` blocks (a block holding a
    pixel farther than the vergence is at 0), from each block's farthest vergence, found once:
    each vergence then costs one distance transform of the blocks.
    """

    def __init__(self, vergence_dpt: npt.ArrayLike, *, block: int = EDGE_BLOCK_PX):
        v = np.asarray(vergence_dpt)  # (compared as given: the complement of ``v >= hiding``)
        self.block = block
        rows, cols = -(-v.shape[0] // block), -(-v.shape[1] // block)
        padded = np.full((rows * block, cols * block), np.inf, dtype=np.result_type(v, np.float32))
        padded[: v.shape[0], : v.shape[1]] = v
        self._farthest = padded.reshape(rows, block, cols, block).min(axis=(1, 3))

    def blocks(self, hiding_dpt: float) -> npt.NDArray[np.float32]:
        """``(rows, cols)`` the bound for the pixels of each block (``inf`` where the front
        lies nowhere farther than ``hiding_dpt``); pixel ``(r, c)`` is in block
        ``(r // block, c // block)``."""
        return _block_bound(self._farthest < hiding_dpt, self.block)


def _block_distance(mask: np.ndarray, block: int) -> npt.NDArray[np.float32]:
    """A lower bound of each pixel's distance to the true pixels of ``mask``, px."""
    height, width = mask.shape
    rows, cols = -(-height // block), -(-width // block)
    padded = np.zeros((rows * block, cols * block), dtype=bool)
    padded[:height, :width] = mask
    bound = _block_bound(padded.reshape(rows, block, cols, block).any(axis=(1, 3)), block)
    return np.repeat(np.repeat(bound, block, axis=0), block, axis=1)[:height, :width]


def _block_bound(near: np.ndarray, block: int) -> npt.NDArray[np.float32]:
    """Per block, a lower bound of the distance (px) of its pixels to those of the blocks
    ``near`` holds: ``(n − 1) · block + 1`` for ``n ≥ 1`` chessboard steps, 0 at 0, ``inf``
    where ``near`` is empty."""
    from scipy.ndimage import distance_transform_cdt

    if not near.any():
        return np.full(near.shape, np.inf, dtype=np.float32)
    steps = distance_transform_cdt(~near, metric="chessboard").astype(np.float32)
    return np.maximum((steps - 1.0) * block + 1.0, 0.0)
