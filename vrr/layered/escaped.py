"""Peeled layers that found nothing: what leaks from behind the farthest surface is its own light.

A depth-peeled layer (``vrr render --layers 2``) holds, at each pixel, the next surface behind
the one in front of it; where the peeling ray finds none it leaves the environment, at
infinite depth (black in the corpus, the sky map on the road). The composite shows a behind
layer where a nearer surface's blur uncovers it, and near a blurred edge it lets a little of
the layer behind the farthest surface through too (its blurred coverage falls off there):
the environment behind an opaque backdrop, which no ray of the eye can see.

The sky seen past a blurred object is real, though: a tree's pixel in front of the sky has the
sky behind it. The difference is whether the environment is visible near the pixel. So where
a behind layer escaped behind a finite surface and the eye sees no environment (infinite
depth in the visible layer) within ``reach_px`` (the largest blur's reach), the escaped pixel
takes the colour of the surface in front; its depth stays infinite, so the planes are the
same and only what leaks changes: the surface's own light instead of the environment's.
Elsewhere the environment stays. Copying the depth too (the surface continued behind itself)
gained as much on most scenes but removed the environment's plane, which cost s31-007 1.55 dB
through the sub-apertures' correction (docs/guide/occlusion-accuracy.md, "What the line of
sight exposed"; there too: s31-009 +0.98 dB, s2026-002 +1.72 dB, the road +0.35 dB).

The environment that decides is the one the eye sees, also for a deeper peeled layer. Testing
the layer in front of it instead (a behind layer, infinite wherever it escaped behind the
backdrop) left a third layer's escaped pixels black, which darkened the edges of the objects
in front of the backdrop: s31-009 scored 47.71 dB with three layers against 50.65 with two,
and 52.17 with the visible layer's test.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["near_environment", "colour_escaped"]


def near_environment(seen_depth_m: npt.NDArray[np.float32],
                     reach_px: float) -> npt.NDArray[np.bool_] | None:
    """``(H, W)``: the pixels within ``reach_px`` of the environment the eye sees (infinite
    depth in the visible layer), where an escaped pixel keeps the environment; None where the
    eye sees none. One mask for the frame, whichever behind layer it is applied to (module
    notes: a behind layer's own infinite pixels are mostly what escaped behind the backdrop,
    not sky)."""
    sky = ~np.isfinite(seen_depth_m)
    if not sky.any():
        return None
    from scipy.ndimage import distance_transform_edt

    return distance_transform_edt(~sky) <= reach_px


def colour_escaped(
    front_rgb: npt.NDArray[np.float32], front_depth_m: npt.NDArray[np.float32],
    behind_rgb: npt.NDArray[np.float32], behind_depth_m: npt.NDArray[np.float32],
    near_sky: npt.NDArray[np.bool_] | None = None,
) -> npt.NDArray[np.float32]:
    """The behind layer's colour, its escaped pixels away from any visible environment given
    the colour of the surface in front (module notes); its depth stays as it is.

    Parameters
    ----------
    front_rgb, front_depth_m : (H, W, 3), (H, W)
        The layer in front (colour, depth in metres; ``inf`` where it found nothing).
    behind_rgb, behind_depth_m : (H, W, 3), (H, W)
        The layer behind it, as peeled.
    near_sky : (H, W) bool, optional
        Where an escaped pixel keeps the environment (:func:`near_environment`); None: nowhere.

    Returns
    -------
    (H, W, 3) float32
        The colour (``behind_rgb`` itself where nothing escaped; else a new array: the inputs
        are not changed).
    """
    escaped = ~np.isfinite(behind_depth_m) & np.isfinite(front_depth_m)
    if near_sky is not None:
        escaped &= ~near_sky
    if not escaped.any():
        return behind_rgb
    return np.where(escaped[..., None], front_rgb, behind_rgb).astype(np.float32)
