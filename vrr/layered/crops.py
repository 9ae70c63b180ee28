"""Where the sub-apertures' bracket is computed: crops of the frame around partial occlusions.

The sub-apertures' correction ``C_cells(G_a) − C(Σ_a π_a G_a)``
(:mod:`vrr.layered.subapertures`) is zero exactly wherever nothing within reach is partly
hidden: a composite of unoccluded planes is linear in their PSFs. It can differ from zero only
where light of a plane that is partly blocked lands, that is within ``r_k + r_h`` of an
occluding edge at plane ``k`` (``r_k`` its blur radius, ``r_h`` the largest of the farther
surfaces' that the edge can hide: the edge's blurred coverage reaches ``r_k`` past it, the
hidden surface's light ``r_h`` further). :func:`bracket_crops` marks those pixels on tiles of
:data:`TILE_PX`, joins touching tiles and returns one crop per group: its *interior* (where
the correction is kept) and its *context*, the interior grown by the blur radius of every plane
present there (what the composite at an interior pixel reads), aligned to the coarsest pyramid
level so that the crop's planes land on the same coarse pixels as the frame's.

Inside an interior the crop's composites equal the frame's (each composite step at a pixel
reads the input within the planes' blur radii of it), except for the pull-push fill of hidden
pixels that have no behind layer (it reaches across the crop) and for the frame's own border
(the crop's edge there is the frame's edge).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from vrr.layered.edges import occluding_edges
from vrr.layered.pyramid import MAX_LEVEL

__all__ = ["TILE_PX", "Crop", "bracket_crops"]

#: Side of the tiles on which the correction's support is marked, px.
TILE_PX = 16
#: Crop origins lie on multiples of this (the coarsest pyramid level's pixel), px.
_ALIGN_PX = 2**MAX_LEVEL

#: ``(r0, r1, c0, c1)``
Box = tuple[int, int, int, int]
#: ``(context, interior)`` boxes in the input's pixels
Crop = tuple[Box, Box]


def bracket_crops(vergence_dpt: npt.ArrayLike, planes_dpt: npt.ArrayLike,
                  radius_px: npt.ArrayLike, hidden_px: npt.ArrayLike,
                  behind_dpt=()) -> list[Crop]:
    """``[(context, interior), ...]`` boxes where the correction can differ from zero.

    Parameters
    ----------
    vergence_dpt : (H, W)
        The first visible surface's vergence, D.
    planes_dpt : (P,)
        Plane vergences, ascending.
    radius_px : (P,)
        Each plane's blur radius, px (an edge of a plane below 1.5 px hides nothing blurred).
    hidden_px : (P,)
        For an occluding edge at each plane, the largest blur radius of what it can hide
        (0: nothing there needs the cells), px.
    behind_dpt : sequence of (H, W)
        The behind layers' vergences (their planes count for the context's reach).
    """
    v = np.asarray(vergence_dpt, dtype=np.float64)
    planes = np.asarray(planes_dpt, dtype=np.float64)
    radius = np.asarray(radius_px, dtype=np.float64)
    hidden = np.asarray(hidden_px, dtype=np.float64)
    height, width = v.shape
    edge = occluding_edges(v)
    if not edge.any():
        return []
    rows, cols = -(-height // TILE_PX), -(-width // TILE_PX)
    level = np.clip(np.searchsorted(planes, v), 0, planes.size - 1)
    tiles = np.zeros((rows, cols), dtype=bool)
    for k in np.unique(level[edge]):
        if hidden[k] <= 0.0:
            continue
        reach = radius[k] + hidden[k]
        tiles |= _dilated(_on_tiles(edge & (level == k), rows, cols),
                          math.ceil(reach / TILE_PX))
    crops = []
    for box in _groups(tiles):
        interior = (box[0] * TILE_PX, min(box[1] * TILE_PX, height),
                    box[2] * TILE_PX, min(box[3] * TILE_PX, width))
        crops.append((_context(interior, v, behind_dpt, planes, radius), interior))
    return crops


def _on_tiles(mask: np.ndarray, rows: int, cols: int) -> np.ndarray:
    padded = np.zeros((rows * TILE_PX, cols * TILE_PX), dtype=bool)
    padded[:mask.shape[0], :mask.shape[1]] = mask
    return padded.reshape(rows, TILE_PX, cols, TILE_PX).any(axis=(1, 3))


def _dilated(tiles: np.ndarray, steps: int) -> np.ndarray:
    from scipy.ndimage import binary_dilation

    if steps <= 0 or not tiles.any():
        return tiles
    return binary_dilation(tiles, structure=np.ones((3, 3), dtype=bool), iterations=steps)


def _groups(tiles: np.ndarray) -> list[Box]:
    """Bounding boxes (in tiles) of the 8-connected groups of tiles, merged until disjoint."""
    from scipy.ndimage import find_objects, label

    labels, _ = label(tiles, structure=np.ones((3, 3), dtype=bool))
    boxes = [(s[0].start, s[0].stop, s[1].start, s[1].stop) for s in find_objects(labels)]
    merged = True
    while merged:
        merged = False
        for i in range(len(boxes)):
            for j in range(i + 1, len(boxes)):
                a, b = boxes[i], boxes[j]
                if a[0] < b[1] and b[0] < a[1] and a[2] < b[3] and b[2] < a[3]:
                    boxes[i] = (min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]),
                                max(a[3], b[3]))
                    del boxes[j]
                    merged = True
                    break
            if merged:
                break
    return boxes


def _context(interior: Box, v: np.ndarray, behind_dpt, planes: np.ndarray,
             radius: np.ndarray) -> Box:
    """The interior grown by the largest blur radius of the planes present within reach of it
    (any layer), origin aligned to :data:`_ALIGN_PX`, clipped to the input."""
    height, width = v.shape
    reach = int(math.ceil(radius.max()))
    r0, r1, c0, c1 = (max(interior[0] - reach, 0), min(interior[1] + reach, height),
                      max(interior[2] - reach, 0), min(interior[3] + reach, width))
    near = [v[r0:r1, c0:c1]] + [np.asarray(b)[r0:r1, c0:c1] for b in behind_dpt]
    low = min(float(np.min(x)) for x in near)
    high = max(float(np.max(x)) for x in near)
    lo = max(int(np.searchsorted(planes, low)) - 1, 0)
    hi = min(int(np.searchsorted(planes, high)) + 1, planes.size)
    grow = int(math.ceil(radius[lo:hi].max())) + 1
    r0 = max(interior[0] - grow, 0) // _ALIGN_PX * _ALIGN_PX
    c0 = max(interior[2] - grow, 0) // _ALIGN_PX * _ALIGN_PX
    return r0, min(interior[1] + grow, height), c0, min(interior[3] + grow, width)
