"""Occluding edges of a vergence map, and where what lies behind a surface can be seen.

A surface hidden behind a nearer one at pixel ``x`` is seen only through the pupil points whose
rays pass an occluding edge of the nearer surface. Through pupil point ``u`` a point at
vergence ``v`` is displaced by ``(v − v_s) u`` (``v_s`` the sharp vergence; the eye's other
aberrations move both surfaces alike), so the two surfaces are displaced relative to each other
by ``(v_f − v_b) u``: the hidden point shows only if an occluding edge lies within
``|v_f − v_b| a`` of ``x`` (``a`` the pupil radius), and that is at most the sum of the two
surfaces' geometric blur radii ``R_f + R_b`` (``|v_f − v_b| ≤ |v_f − v_s| + |v_s − v_b|``).
Farther from every edge, the nearer surface is continuous over the whole pupil's parallax and
what lies behind it is never seen.

Left in, such hidden content is blocked only by the blurred coverage of the surface in front,
which covers it exactly only while the planes of that surface form a partition of unity: with
sub-apertures they do not (through an off-axis cell neighbouring planes are displaced by their
parallax difference, and their coverages overlap and part in bands). On the road, the sky that
the depth-peeled second layer puts behind the ground leaked through those bands and cost
``subapertures=3`` about 6 dB; a continuous ground has no occluding edge, so nothing behind it
is kept (:meth:`vrr.layered.domain.Domain.behind`).

An occluding edge is the nearer pixel of a jump of at least :data:`SELF_OCCLUSION_DPT` between
4-neighbours (the self-occlusion tolerance of :mod:`vrr.layered.occlusion`: a continuous
surface, a ground or a cube's side, changes less than that from one pixel to the next).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["SELF_OCCLUSION_DPT", "EDGE_BLOCK_PX", "occluding_edges", "edge_distance_px"]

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
    from scipy.ndimage import distance_transform_cdt

    edge = occluding_edges(vergence_dpt, jump_dpt=jump_dpt)
    height, width = edge.shape
    if not edge.any():
        return np.full((height, width), np.inf, dtype=np.float32)
    rows, cols = -(-height // block), -(-width // block)
    padded = np.zeros((rows * block, cols * block), dtype=bool)
    padded[:height, :width] = edge
    coarse = padded.reshape(rows, block, cols, block).any(axis=(1, 3))
    steps = distance_transform_cdt(~coarse, metric="chessboard").astype(np.float32)
    bound = np.maximum((steps - 1.0) * block + 1.0, 0.0)
    return np.repeat(np.repeat(bound, block, axis=0), block, axis=1)[:height, :width]
