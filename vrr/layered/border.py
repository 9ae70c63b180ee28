"""The frame's edges: what the layered engine assumes beyond them, and how wide a border that makes
approximate.

A ray through the rim of the pupil looks past a pixel by that pixel's blur radius, so near the
frame's edge the blurred image depends on what lies beyond it. An input rendered with a margin
(``vrr render --overscan``, the EXR's data window) says what is there; without one (or beyond
it) the engine must assume something. :func:`extend_frame` extends the colour and vergence
images (and the behind layers) by ``margin`` pixels on every side in one of :data:`EDGE_MODES`:

``"clamp"``
    Each edge pixel repeated outwards (``numpy.pad(mode="edge")``): what vrr 0.2 did.
``"mirror"``
    The frame reflected at its edges (``numpy.pad(mode="symmetric")``).
``"fill"``
    The pull-push pyramid (:func:`vrr.layered.fill.pull_push`) with the frame as the known
    pixels and the margin unknown: a pixel at distance ``d`` beyond the edge gets a smooth
    average of the frame at the scale ``d``; colour and vergence are filled together.
``"extrapolate"``
    Colour clamped; vergence continued along its slope at the edge (over the last
    :data:`SLOPE_BASE_PX` pixels), never below 0 D. The vergence of a plane is an affine function
    of the tangent-plane image coordinates (``1/z = (n · (x, y, 1)) / d`` for the plane
    ``n · X = d``), so a ground plane or a wall that crosses the edge continues exactly: the
    road's ground keeps coming nearer below the frame, as it does.

The default :data:`EDGE_MODE` is the one that erred least against the ray-traced eye
(``vrr bench border``: the road at 512 × 384, ``keratoconus`` focused on 20/80, no margin,
against ``vrr_eye`` at 16384 spp; display PSNR of the whole frame / of its 64-px edge band):
``clamp`` 30.70 / 30.42 dB, ``extrapolate`` 30.71 / 30.43, ``fill`` 30.29 / 29.38, ``mirror``
30.08 / 29.27. ``extrapolate`` ties with ``clamp`` (it is worse on the bottom band, 33.3
against 33.6 dB, where it was meant to help) and, with the layer behind (``behind=``), loses
6 dB on the frame (27.3 against 33.2 dB: the nearer ground it invents hides more of the plane
behind it, which the behind layer fills with sky), so ``clamp`` stays. A margin does better
than any mode: with the layer behind, ``--overscan 192`` scores 36.1 / 38.5 dB.

Pixels within the blur's reach of an edge are approximate whatever the mode:
:func:`approximate_border_px` says how wide that band is, for each side, assuming that what lies
beyond an edge is at the depths found along it (the planes of the pixels within
:data:`EDGE_STRIP_PX` of it): the distance ``d`` from the edge inside which more than
:data:`BORDER_ENERGY_TOL` of those planes' PSF light comes from beyond the input, less the
input's own margin. Something nearer just beyond the frame (a sign whose post is outside it)
reaches further; only a margin shows it. :func:`warn_approximate_border` turns the widths into
one :class:`ApproximateBorderWarning`.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt

from vrr.checks import integer, one_of
from vrr.layered.fill import pull_push

__all__ = [
    "BORDER_ENERGY_TOL",
    "EDGE_MODE",
    "EDGE_MODES",
    "SLOPE_BASE_PX",
    "EDGE_STRIP_PX",
    "ApproximateBorderWarning",
    "approximate_border_px",
    "extend_frame",
    "warn_approximate_border",
]

EDGE_MODES = ("clamp", "mirror", "fill", "extrapolate")
#: The edge extension :func:`vrr.simulate` uses by default (see the module notes).
EDGE_MODE = "clamp"
#: A pixel is approximate when more than this fraction of a PSF's light reaches it from beyond
#: the input: 1 % of the local contrast is about 2.5 levels of an 8-bit display at mid-grey,
#: the smallest step that can show as a band.
BORDER_ENERGY_TOL = 0.01
#: Pixels along an edge whose planes stand for what lies beyond it (in the border estimate).
EDGE_STRIP_PX = 8
#: Pixels over which ``"extrapolate"`` measures the vergence's slope at an edge.
SLOPE_BASE_PX = 8
#: Sides in the order :func:`approximate_border_px` returns them.
SIDES = ("top", "bottom", "left", "right")

Layer = tuple[npt.NDArray[np.float32], npt.NDArray[np.float64]]


class ApproximateBorderWarning(UserWarning):
    """The blur near the frame's edge reaches beyond the input (see :mod:`vrr.layered.border`)."""


def _pad(array: np.ndarray, margin: int, mode: str) -> np.ndarray:
    widths = ((margin, margin), (margin, margin)) + ((0, 0),) * (array.ndim - 2)
    return np.pad(array, widths, mode="edge" if mode == "clamp" else "symmetric")


def _extrapolate(vergence: np.ndarray, margin: int) -> np.ndarray:
    """Vergence continued affinely beyond each edge (rows first, then columns), >= 0."""
    out = vergence
    for axis in (0, 1):
        n = out.shape[axis]
        base = min(SLOPE_BASE_PX, n - 1)
        first = np.take(out, [0], axis=axis)
        last = np.take(out, [n - 1], axis=axis)
        if base > 0:
            slope_first = (first - np.take(out, [base], axis=axis)) / base
            slope_last = (last - np.take(out, [n - 1 - base], axis=axis)) / base
        else:
            slope_first = slope_last = np.zeros_like(first)
        steps = np.arange(1, margin + 1, dtype=np.float64)
        shape = [1, 1]
        shape[axis] = margin
        steps = steps.reshape(shape)
        before = np.flip(first + slope_first * steps, axis=axis)
        after = last + slope_last * steps
        out = np.concatenate([before, out, after], axis=axis)
    return np.maximum(out, 0.0)


def extend_frame(
    rgb: npt.NDArray[np.float32],
    vergence_dpt: npt.NDArray[np.float64],
    layers: Sequence[Layer] = (),
    *,
    margin: int,
    mode: str = EDGE_MODE,
) -> tuple[np.ndarray, np.ndarray, list[Layer]]:
    """The colour, vergence and behind layers extended by ``margin`` px on every side.

    Parameters
    ----------
    rgb : (H, W, 3) float32
        Linear colour.
    vergence_dpt : (H, W) float64
        Its vergence, D (finite: the sky is 0 D).
    layers : sequence of (rgb (H, W, 3), vergence (H, W))
        Behind layers, extended the same way.
    margin : int
        Pixels added on every side (>= 0).
    mode : {"clamp", "mirror", "fill", "extrapolate"}
        How (see the module notes).

    Returns
    -------
    rgb, vergence_dpt, layers
        The same dtypes, each ``2 * margin`` larger in both directions; the frame's own pixels
        unchanged.

    Raises
    ------
    ValueError
        For an unknown ``mode`` or a negative ``margin``.
    """
    one_of(mode, "edge", EDGE_MODES)
    margin = integer(margin, "margin", minimum=0)
    items = [(np.asarray(rgb, dtype=np.float32), np.asarray(vergence_dpt, dtype=np.float64))]
    items += [(np.asarray(c, dtype=np.float32), np.asarray(v, dtype=np.float64)) for c, v in layers]
    if margin == 0:
        return items[0][0], items[0][1], items[1:]
    out = []
    for colour, vergence in items:
        if mode == "fill":
            height, width = vergence.shape
            stacked = np.concatenate([colour, vergence[..., None].astype(np.float32)], axis=-1)
            known = np.zeros((height + 2 * margin, width + 2 * margin), dtype=bool)
            known[margin:margin + height, margin:margin + width] = True
            wide = np.zeros((*known.shape, 4), dtype=np.float32)
            wide[known] = stacked.reshape(-1, 4)
            filled = pull_push(wide, known)
            # the frame's vergence kept in float64 (the fill runs in float32)
            new_v = _pad(vergence, margin, "clamp")
            outside = ~known
            new_v[outside] = filled[outside, 3]
            out.append((filled[..., :3], new_v))
        elif mode == "extrapolate":
            out.append((_pad(colour, margin, "clamp"), _extrapolate(vergence, margin)))
        else:
            out.append((_pad(colour, margin, mode), _pad(vergence, margin, mode)))
    return out[0][0], out[0][1], out[1:]


def _reach_px(kernel: np.ndarray, tol: float) -> tuple[int, int]:
    """Rows and columns from a PSF's centre within which all but ``tol`` of its light falls.

    The largest ``d`` such that more than ``tol`` of the light lies beyond ``d`` on one side
    (a half-plane), over the channels and both sides of each axis.
    """
    k = np.asarray(kernel, dtype=np.float64)
    total = k.sum(axis=(-2, -1))[..., None]
    reach = []
    for axis in (-1, -2):  # rows: sum over columns, then columns: sum over rows
        profile = k.sum(axis=axis) / np.where(total > 0.0, total, 1.0)  # (C, n)
        c = profile.shape[-1] // 2
        # beyond[d] = light at offsets > d on the upper side, d = 0 … c; likewise below
        upper = np.cumsum(profile[..., ::-1], axis=-1)[..., ::-1][..., c + 1:]
        lower = np.cumsum(profile, axis=-1)[..., :c][..., ::-1]
        beyond = np.maximum(upper, lower).max(axis=0)  # (c,): offsets > d for d = 0 … c−1
        over = np.flatnonzero(beyond > tol)
        reach.append(int(over[-1]) + 1 if over.size else 0)
    return reach[0], reach[1]


def approximate_border_px(
    kernels: Mapping[int, npt.NDArray[np.float64]],
    lower: npt.NDArray[np.intp],
    t: npt.NDArray[np.float64],
    *,
    overscan_px: int = 0,
    tol: float = BORDER_ENERGY_TOL,
) -> dict[str, int]:
    """Width of the frame's approximate border on each side, px (see the module notes).

    Parameters
    ----------
    kernels : mapping plane index -> (C, n, n) PSF
        The PSFs of the planes used.
    lower, t : (H, W) arrays
        The input's split onto the planes (:func:`vrr.layered.planes.split`), margin included;
        the planes of its outer :data:`EDGE_STRIP_PX` pixels on each side count there.
    overscan_px : int, default 0
        Margin the input holds beyond the frame on every side, px.
    tol : float
        Fraction of a PSF's light from beyond the input that makes a pixel approximate.

    Returns
    -------
    dict
        ``{"top": px, "bottom": px, "left": px, "right": px}``, each ``>= 0`` and at most the
        frame's height (top, bottom) or width (left, right).
    """
    from vrr.layered.domain import (
        used_planes,  # here: domain extends its frame with this module
    )

    reach = {j: _reach_px(kernel, tol) for j, kernel in kernels.items()}
    strip = EDGE_STRIP_PX
    height, width = lower.shape
    windows = {
        "top": (slice(0, strip), slice(None)),
        "bottom": (slice(max(height - strip, 0), height), slice(None)),
        "left": (slice(None), slice(0, strip)),
        "right": (slice(None), slice(max(width - strip, 0), width)),
    }
    n_planes = max(kernels, default=0) + 2
    widths = {}
    for side in SIDES:
        win = windows[side]
        axis = 0 if side in ("top", "bottom") else 1
        near = [int(j) for j in used_planes([(lower[win], t[win])], n_planes) if int(j) in reach]
        widest = max((reach[j][axis] for j in near), default=0)
        frame = (height if axis == 0 else width) - 2 * overscan_px
        widths[side] = min(max(0, widest - overscan_px), max(frame, 0))
    return widths


def warn_approximate_border(
    widths: Mapping[str, int], *, overscan_px: int, mode: str, stacklevel: int = 2
) -> None:
    """One :class:`ApproximateBorderWarning` naming the widths, when any side has a border."""
    widest = max(widths.values(), default=0)
    if widest <= 0:
        return
    sides = ", ".join(f"{side} {widths[side]}" for side in SIDES)
    warnings.warn(
        f"the outer {widest} px of the frame are approximate ({sides} px): the blur there "
        f"reaches beyond the input's {overscan_px}-px margin, and vrr extends the image by "
        f"'{mode}'; render with a margin ('vrr render --overscan auto', the default) to make "
        f"them exact",
        ApproximateBorderWarning,
        stacklevel=stacklevel + 1,
    )
