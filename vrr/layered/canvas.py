"""The composite's accumulators, kept at the coarsest pyramid level the planes so far allow.

Planes are composited nearest first. In front of the focus the blur grows with nearness, so the
nearest planes are the most blurred: their colour, coverage and blocking are smooth at their
level's scale, and the accumulators start on that level (:mod:`vrr.layered.pyramid`). When a
plane on a finer level comes, the blocking states are interpolated once onto it
(:meth:`Canvas.refine`) and stay there, while the colour and coverage sums, which are only ever
added to, stay on their level and are brought up once at the end (:meth:`Canvas.totals`); a
plane on a coarser level than the canvas is brought up to it. Compositing a plane therefore costs
its area at the resolution its blur or its occluders
need, not the frame's. The blocking that a plane meets is the blurred coverage of nearer
planes, all on levels at least as coarse as the canvas, so nothing sharper is lost.
"""

from __future__ import annotations

import numpy as np

from vrr.layered.pyramid import upsample

__all__ = ["Canvas", "Occluders"]


class Occluders:
    """Running blurred coverage of the planes nearer than the current one (nearest first).

    With ``m`` exempt planes, for plane ``j`` it holds ``S = Σ_{k ≥ j+m+1} K_k * w̃_k`` (full
    size) and planes ``j+1 … j+m``'s blurred coverage and upper-half coverage (windows), so that
    ``T_j = clip(1 − S − K_{j+m} * w̃⁺_{j+m}, 0, 1)``. Channel-first: ``channels`` is 1 when
    every plane's PSFs are equal across channels, else 3.

    ``exempt_planes`` is one ``m`` for every plane, or a sequence of one ``m_j ≥ 1`` per plane
    (``len`` the number of planes; the planes are then pushed or skipped from the last one
    down, as :func:`vrr.layered.compositing.composite` does).
    """

    def __init__(self, shape: tuple[int, int], exempt_planes=1, channels: int = 3) -> None:
        self.total = np.zeros((channels, *shape), dtype=np.float32)
        lags = [int(exempt_planes)] if np.ndim(exempt_planes) == 0 else \
            [int(m) for m in exempt_planes]
        self.lags = lags
        self.lag = max(lags)  # the queue's length
        self.plane = len(lags) - 1  # the plane composited next (per-plane lags only)
        # planes j+1 … j+lag, nearest to plane j first; None for a plane without pixels
        self.queue: list = []

    def _lag(self) -> int:
        return self.lags[0] if len(self.lags) == 1 else self.lags[self.plane]

    def transmittance(self, win: tuple[slice, slice]) -> np.ndarray:
        blocked = self.total[(slice(None), *win)].copy()
        lag = self._lag()
        # planes j+lag+1 … j+self.lag are still queued: their whole coverage blocks too
        for entry in self.queue[lag:]:
            if entry is not None:
                _add_overlap(blocked, win, entry[0], entry[1])
        if len(self.queue) >= lag and self.queue[lag - 1] is not None:
            pwin, _, upper = self.queue[lag - 1]
            _add_overlap(blocked, win, pwin, upper)
        np.subtract(np.float32(1), blocked, out=blocked)
        return np.clip(blocked, 0.0, 1.0, out=blocked)

    def push(self, win, coverage, upper) -> None:
        self._advance((win, coverage, upper))

    def skip(self) -> None:
        self._advance(None)

    def refine(self, ratio: int, region: tuple[int, int, int, int]) -> None:
        """Interpolate onto the level ``ratio`` times finer, exactly inside ``region`` (on the
        finer grid), the only part later planes read."""
        total = np.zeros((self.total.shape[0], self.total.shape[1] * ratio,
                          self.total.shape[2] * ratio), dtype=np.float32)
        (r0, r1, c0, c1), part = _up_part(self.total, ratio, region)
        total[:, r0:r1, c0:c1] = part
        self.total = total
        self.queue = [None if e is None else _refined(e, ratio, region) for e in self.queue]

    def _advance(self, entry) -> None:
        if len(self.queue) == self.lag:
            oldest = self.queue.pop()
            if oldest is not None:
                pwin, coverage, _ = oldest
                self.total[(slice(None), *pwin)] += coverage
        self.queue.insert(0, entry)
        self.plane -= 1


def _add_overlap(blocked: np.ndarray, win, pwin, array: np.ndarray) -> None:
    """``blocked`` (window ``win``) += ``array`` (window ``pwin``) where the windows overlap."""
    rows = slice(max(win[0].start, pwin[0].start), min(win[0].stop, pwin[0].stop))
    cols = slice(max(win[1].start, pwin[1].start), min(win[1].stop, pwin[1].stop))
    if rows.start < rows.stop and cols.start < cols.stop:
        blocked[:, rows.start - win[0].start : rows.stop - win[0].start,
                cols.start - win[1].start : cols.stop - win[1].start] += array[
            :, rows.start - pwin[0].start : rows.stop - pwin[0].start,
            cols.start - pwin[1].start : cols.stop - pwin[1].start,
        ]


def _up(a: np.ndarray, ratio: int) -> np.ndarray:
    return upsample(a, ratio, (a.shape[1] * ratio, a.shape[2] * ratio))


def _up_part(a: np.ndarray, ratio: int, box) -> tuple[tuple[int, int, int, int], np.ndarray]:
    """``a`` interpolated ``ratio`` times finer over a part covering ``box`` (finer grid):
    that part's box and values, exact inside ``box`` (the part holds one coarse pixel more on
    each side, whose own interpolation holds the edge value)."""
    rows = slice(max(box[0] // ratio - 1, 0), min(-(-box[1] // ratio) + 1, a.shape[1]))
    cols = slice(max(box[2] // ratio - 1, 0), min(-(-box[3] // ratio) + 1, a.shape[2]))
    part = (rows.start * ratio, rows.stop * ratio, cols.start * ratio, cols.stop * ratio)
    return part, upsample(a[:, rows, cols], ratio, (part[1] - part[0], part[3] - part[2]))


def _refined(entry, ratio: int, region):
    """A queued ``(window, coverage, upper)`` on the finer level, as far as ``region`` needs."""
    win = _scale(entry[0], ratio)
    box = (max(win[0].start, region[0]), min(win[0].stop, region[1]),
           max(win[1].start, region[2]), min(win[1].stop, region[3]))
    if box[0] >= box[1] or box[2] >= box[3]:
        return None
    local = (box[0] - win[0].start, box[1] - win[0].start, box[2] - win[1].start,
             box[3] - win[1].start)
    (r0, r1, c0, c1), coverage = _up_part(entry[1], ratio, local)
    _, upper = _up_part(entry[2], ratio, local)
    return ((slice(win[0].start + r0, win[0].start + r1),
             slice(win[1].start + c0, win[1].start + c1)),
            coverage, upper)


def _scale(win, ratio: int) -> tuple[slice, slice]:
    return tuple(slice(w.start * ratio, w.stop * ratio) for w in win)  # type: ignore[return-value]


class Canvas:
    """Colour and coverage accumulators and the three blocking states, at ``level``.

    The states block a plane's own pixels (``exempt_planes`` nearer are exempt), what it holds
    behind its occluders (1), and measure what is shown of each plane's coverage for the
    others (``separate_planes``; :mod:`vrr.layered.occlusion`).

    ``shape`` (the padded domain, pixels) is a whole number of blocks of the coarsest level.
    """

    def __init__(self, shape, level: int, channels: int, occlusion: bool, exempt_planes: int,
                 separate_planes: int | np.ndarray = 1):
        self.level = int(level)
        s = 2**self.level
        coarse = (shape[0] // s, shape[1] // s)
        self.colour = np.zeros((3, *coarse), dtype=np.float32)
        self.coverage = np.zeros((channels, *coarse), dtype=np.float32) if occlusion else None
        # the colour and coverage sums of the coarser levels left behind, (level, colour,
        # coverage): only ever added to, so each is brought up once, at the end (totals)
        self.coarser: list = []
        separate = np.maximum(exempt_planes, separate_planes)  # one for all, or per plane
        self.states = (Occluders(coarse, exempt_planes, channels), Occluders(coarse, 1, channels),
                       Occluders(coarse, separate, channels)) if occlusion else ()

    def refine(self, level: int, region: tuple[int, int, int, int] | None = None, *,
               states: bool = True) -> None:
        """Interpolate everything onto the finer ``level`` (no-op if not finer), the blocking
        states exactly inside ``region`` (fine pixels; default all): what later planes read
        (``states=False``: no plane follows, the states are dropped)."""
        if level >= self.level:
            return
        ratio = 2 ** (self.level - level)
        s = 2**level
        shape = (self.colour.shape[1] * ratio * s, self.colour.shape[2] * ratio * s)
        r0, r1, c0, c1 = region if region is not None else (0, shape[0], 0, shape[1])
        box = (r0 // s, -(-r1 // s), c0 // s, -(-c1 // s))
        self.coarser.append((self.level, self.colour, self.coverage))
        shape = (self.colour.shape[1] * ratio, self.colour.shape[2] * ratio)
        self.colour = np.zeros((3, *shape), dtype=np.float32)
        if self.coverage is not None:
            self.coverage = np.zeros((self.coverage.shape[0], *shape), dtype=np.float32)
        for state in self.states if states else ():
            state.refine(ratio, box)
        if not states:
            self.states = ()
        self.level = level

    def totals(self, box: tuple[int, int, int, int]) -> tuple[np.ndarray, np.ndarray | None]:
        """Colour and coverage summed over the levels in ``box`` (pixels of the current level).

        The coarser levels' sums are brought up level by level, each added to the next finer
        one (the last step only over ``box``), as the refines did before.
        """
        crop = (slice(None), slice(box[0], box[1]), slice(box[2], box[3]))
        colour = self.colour[crop].copy()
        coverage = None if self.coverage is None else self.coverage[crop].copy()
        if not self.coarser:
            return colour, coverage
        # coarsest first: (level, colour, coverage) in the order they were left behind
        level, c, a = self.coarser[0]
        for finer, c_next, a_next in self.coarser[1:]:
            ratio = 2 ** (level - finer)
            c = c_next + _up(c, ratio)
            a = None if a is None else a_next + _up(a, ratio)
            level = finer
        ratio = 2 ** (level - self.level)
        for total, coarse in ((colour, c), (coverage, a)):
            if total is not None:
                (r0, r1, c0, c1), part = _up_part(coarse, ratio, box)
                total += part[:, box[0] - r0 : box[1] - r0, box[2] - c0 : box[3] - c0]
        return colour, coverage

    def window(self, win) -> tuple[slice, slice]:
        """A fine window (whole blocks of the canvas level) on the canvas grid."""
        s = 2**self.level
        return tuple(slice(w.start // s, w.stop // s) for w in win)  # type: ignore[return-value]

    def skip(self) -> None:
        for state in self.states:
            state.skip()
