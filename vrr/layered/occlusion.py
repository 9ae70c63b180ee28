"""Occlusion-aware compositing of the blurred planes ("over"), and the RAYS sum it replaces.

Notation: planes ``p_0 < p_1 < … < p_{P−1}`` (vergence, far to near), ``K_j`` plane ``j``'s PSF
(per channel), ``w_j(x)`` the share of pixel ``x`` on plane ``j`` (:func:`.stratify.split`),
``c(x)`` its linear colour, and ``*`` convolution.

``"sum"`` (RAYS)
    ``out = Σ_j K_j * (w_j c)``. Every plane's light is added as if nothing occluded it:
    a blurred foreground edge spreads over the background without dimming it, and the
    background hidden behind it is missing.
``"occlusion"``
    Front-to-back "over" of premultiplied colour with blurred coverage, normalised::

        out = Σ_j [T_j^m · K_j * (w_j c) + T_j^1 · K_j * (h_j c_h)]  /  (the same with c = 1)
        T_j^n = clip(1 − Σ_{k > j+n} A_k − A⁺_{j+n}, 0, 1)
        A_k = T_k^{N_k} · K_k * w̃_k   (what plane k shows past its separate occluders)

    ``w_j c`` is plane ``j``'s own premultiplied colour; ``h_j c_h`` is what the plane holds
    *behind its occluders*, where the front surface lies at or nearer than ``p_{j+m}`` (the
    plane's hidden pixels): from the ``behind`` layers (the first surface behind ``p_{j+m}``;
    exact), else from a pull-push fill of the plane's own neighbourhood (:mod:`.fill`;
    plausible, never black). ``w̃_k = w_k + h_k`` is the completed coverage and ``w̃⁺_k`` its
    part from surfaces at or nearer than ``p_k`` (the upper half of the plane's range).

    ``T_j^n`` is the light from plane ``j`` not blocked by the blurred coverage of what lies
    at least ``n`` planes nearer, counted as far as it is itself seen (``A_k``, front-to-back
    "over"; ``A⁺_k`` the same for the upper half). Adding the raw blurred coverages instead
    counts twice where a nearer blur overlaps a sharp edge, the clip at 1 then leaves the
    normalisation short, and a bright rim shows along the edge. But the pieces of one
    continuous surface split across planes (a ground) must not discount each other, or the sky
    completed behind them leaks through the gap: so what plane ``k`` shows to the planes behind
    is its blurred coverage past its separate occluders only (``A_k = T_k^{N_k} · K_k * w̃_k``,
    the blocking rule below; before it, ``N = max(m, round(2 D / step))`` planes). Against the
    ray-traced eye at 0.5′ with the behind layer: cubes 40.1 → 43.4 dB, road 41.7 → 42.9,
    card 52.4 → 52.0 (whose 0.4 dB is the pyramid levels'); with the seen coverage everywhere
    the road fell to 30.7. The shares of one pixel on neighbouring planes never block each
    other, so an in-focus scene is reproduced exactly and a surface that crosses planes is
    not darkened; coverages of different pixels partition the image, so blocking adds (clipped
    where blurred coverages overlap). Dividing by the accumulated coverage removes the dimming
    where the partition is imperfect, so a uniform colour stays exactly uniform whatever the
    depth map. With two distant layers (a card over a wall) this is exactly ``F + (1 − α_F) B``
    with ``α_F`` the blurred card coverage.

    Self-occlusion tolerance ``m``: blocking by blurred coverage treats what blocks and what is
    blocked as independent over the pupil. Between two parts of one continuous surface (a
    ground plane, a cube's side) they are strongly correlated and the independent estimate
    over-blocks, so a plane's own pixels are blocked only by surfaces at least
    :data:`SELF_OCCLUSION_DPT` nearer: ``m = max(1, round(SELF_OCCLUSION_DPT / step))`` planes.
    What a plane holds behind an occluder is blocked by everything at least one plane nearer
    (``T^1``): it lies behind that surface whatever its distance (letting the ground near the
    horizon pass the sky that lies behind the ground showed as a bright line there). On the
    bench's road and cubes (3 mm pupil, against the ray-traced eye) 0.5 D gave the best result
    without behind layers at every step and no loss with them; 1 D lost up to 2 dB, and
    ``m = 1`` up to 4 dB on the road at 0.125 D.

    The blocking rule: which nearer planes are separate occluders of plane ``k``
    (:func:`separate_planes_of`). Through pupil point ``u`` (``|u| ≤ a``, the pupil radius) a
    plane at vergence ``p`` is displaced by ``(p − v_s) u``, so an edge of plane ``i`` blocks,
    of the rays that reach a point behind, those in a half of the pupil bounded by a line whose
    offset scales as ``1 / (p_i − v_s)``: its shadow in the pupil. Where plane ``k`` continues
    behind ``i`` (its completed coverage), the pair blocks the union of two shadows. "Over"
    (``A_i + (1 − A_i) · A_k``, the discount) takes them as independent; the plain sum as
    disjoint. The independent product is exact when one shadow is all-or-nothing over the
    pupil, i.e. when plane ``k`` is sharp against the parallax between the two planes; the sum
    is exact for shadows that never meet, such as the pieces of one surface (a ground) split
    across planes with nearly equal blur. In front of the focus both planes move the same way
    across the pupil, and the parallax between them, ``(p_i − p_k) a``, passes ``k``'s own blur
    radius ``(p_k − v_s) a`` exactly when ``i``'s blur is at least twice ``k``'s. So plane ``i``
    is a separate occluder of a plane ``k`` at or in front of the focus once
    ``p_i − p_k ≥ max(p_k − v_s, δ)``, with ``δ`` the vergence difference whose parallax across
    the pupil radius is one pixel (below a pixel nothing moves); it is then discounted by the
    blurred coverage of every plane from there on. Behind the focus the derivation decides
    nothing clear (a nearer plane's shadow faces the other way, or is the sharper one), and
    there the 2 D rule stays: extending the parallax test behind the focus cost 0.38 dB on one
    development scene, no discount there cost the road 0.41 dB. The separation is never
    farther than the 2 D rule's, nor nearer than ``m`` planes. Measured against the ray-traced
    eye (docs/guide/occlusion-accuracy.md, "The blocking rule"): on the 24 report scenes
    never worse than the 2 D rule (by at most 0.00 dB), the minimum 34.56 → 36.01 dB and the
    median 42.65 → 43.22 dB with one aperture; the road unchanged (42.76 dB).

"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt

from vrr.layered.canvas import Canvas
from vrr.layered.convolve import convolve_pairs_sets
from vrr.layered.domain import Domain, bounding_box, grow_box
from vrr.layered.edges import SELF_OCCLUSION_DPT
from vrr.layered.fill import pull_push
from vrr.layered.planes import blur_angle_rad
from vrr.layered.pyramid import coarse_kernels, upsample
from vrr.units import ARCMIN_RAD

__all__ = [
    "SELF_OCCLUSION_DPT",
    "FILL_MARGIN_PX",
    "exempt_planes_for",
    "lattice_counts",
    "separate_planes_for",
    "separate_planes_of",
    "BLOCKING_RULE",
    "SEPARATE_SURFACE_DPT",
    "PlaneBlur",
    "BlurredPlane",
    "blur_plane",
    "PlaneInputs",
    "plane_inputs",
    "blur_inputs",
    "apply_sets",
    "occlusion_plane",
    "sum_plane",
]

#: Known pixels around the hidden ones that the pull-push fill draws on, px (fine pixels).
FILL_MARGIN_PX = 32
#: Surfaces at least this much nearer (D) count as separate occluders: what they hide of a
#: plane does not block the planes behind it again (see the module notes; in front of the
#: focus the blocking rule may separate them sooner).
SEPARATE_SURFACE_DPT = 2.0
#: Which planes are separate occluders (the module notes): "optics", or "2D" alone (the
#: rule before, kept to compare with: ``vrr.layered.occlusion.BLOCKING_RULE = "2D"``).
BLOCKING_RULE = "optics"
#: Vergences within this of each other are equal (the plane lattice's round-off), D.
_ROUND_OFF_DPT = 1e-9


def exempt_planes_for(step_dpt: float, planes_dpt: npt.ArrayLike | None = None,
                      sharp_dpt: float = 0.0) -> int | tuple[int, ...]:
    """``m = max(1, round(SELF_OCCLUSION_DPT / step_dpt))`` (see the module notes); on a
    lattice finer near the focus (``planes_dpt`` not ``step_dpt`` apart throughout), one ``m_k``
    per plane counted on the ``step_dpt`` lattice (:func:`lattice_counts`)."""
    m = max(1, round(SELF_OCCLUSION_DPT / step_dpt))
    if planes_dpt is not None and uneven(planes_dpt):
        return lattice_counts(planes_dpt, sharp_dpt, step_dpt, m)
    return m


def uneven(planes_dpt: npt.ArrayLike) -> bool:
    """Whether the planes between the two ends are not equally spaced (the ends, 0 D and
    ``max_dpt``, may lie closer to their neighbours on any lattice)."""
    inner = np.diff(np.asarray(planes_dpt, dtype=np.float64))[1:-1]
    return inner.size > 0 and float(inner.max() - inner.min()) > _ROUND_OFF_DPT


def lattice_counts(planes_dpt: npt.ArrayLike, sharp_dpt: float, step_dpt: float,
                   count: int) -> tuple[int, ...]:
    """Per plane ``k`` of a lattice finer near the focus, the planes from ``k`` to the plane
    that ``count`` steps of the ``step_dpt`` lattice put above ``k``'s.

    The coarse planes are the two ends and ``sharp_dpt + i · step_dpt``; a finer plane counts
    from the coarse plane below it. So every coarse plane is blocked by exactly the surfaces
    that block it on the uniform lattice, and a finer plane between two coarse ones from the
    lower one's (``P − k`` where the count runs past the nearest plane: nothing blocks).
    """
    planes = np.asarray(planes_dpt, dtype=np.float64)
    steps = (planes - sharp_dpt) / step_dpt
    on_lattice = np.abs(steps - np.round(steps)) < _ROUND_OFF_DPT / step_dpt
    on_lattice[[0, -1]] = True
    coarse = np.flatnonzero(on_lattice)
    below = np.searchsorted(planes[coarse], planes + _ROUND_OFF_DPT, side="right") - 1
    return tuple(int(coarse[c + count]) - k if c + count < coarse.size else planes.size - k
                 for k, c in enumerate(below))


def separate_planes_for(step_dpt: float) -> int:
    """``n = max(1, round(SEPARATE_SURFACE_DPT / step_dpt))`` (see the module notes)."""
    return max(1, round(SEPARATE_SURFACE_DPT / step_dpt))


def separate_planes_of(planes_dpt: npt.ArrayLike, sharp_dpt: float, *,
                       pupil_diameter_mm: float, pitch_arcmin: float,
                       step_dpt: float) -> tuple[int, ...] | int:
    """Per plane ``k``, ``N_k``: the planes at least ``N_k`` nearer are its separate occluders.

    In front of the focus (``p_k ≥ v_s``) the first plane ``i`` whose parallax against ``k``
    across the pupil passes ``k``'s blur and a pixel, ``p_i − p_k ≥ max(p_k − v_s, δ)``
    (``δ`` the vergence difference whose parallax across the pupil radius is one pixel),
    if that comes before the ``SEPARATE_SURFACE_DPT`` rule's plane; behind the focus, and
    everywhere with ``BLOCKING_RULE = "2D"``, :func:`separate_planes_for` (the module notes).

    Parameters
    ----------
    planes_dpt : (P,) array_like
        Plane vergences, ascending, D.
    sharp_dpt : float
        The vergence in focus ``v_s``, D.
    pupil_diameter_mm, pitch_arcmin : float
        Pupil diameter (mm) and pixel pitch (arcmin): a pixel of parallax, ``δ``.
    step_dpt : float
        The plane step, D (the 2 D rule's count; on a lattice finer near the focus the 2 D
        rule's count is per plane, :func:`lattice_counts`).

    Returns
    -------
    tuple of int, or int
        ``N_k`` for each plane (``P`` of them), or one ``N`` for all with the 2 D rule. The
        canvas raises each to at least the self-occlusion count ``m``.
    """
    planes = np.asarray(planes_dpt, dtype=np.float64)
    per_plane = uneven(planes)
    two = lattice_counts(planes, sharp_dpt, step_dpt, separate_planes_for(step_dpt)) \
        if per_plane else separate_planes_for(step_dpt)
    if BLOCKING_RULE == "2D":
        return two
    twos = two if per_plane else (two,) * planes.size
    # the vergence difference whose parallax across the pupil radius is one pixel
    pixel_dpt = pitch_arcmin * ARCMIN_RAD / (0.5 * blur_angle_rad(pupil_diameter_mm, 1.0))
    out = []
    for k, p_k in enumerate(planes):
        if p_k < sharp_dpt - _ROUND_OFF_DPT:
            out.append(twos[k])
            continue
        apart = np.flatnonzero(planes[k + 1:] - p_k >= max(p_k - sharp_dpt, pixel_dpt)
                               - _ROUND_OFF_DPT)
        out.append(min(twos[k], int(apart[0]) + 1) if apart.size else twos[k])
    return tuple(out)


@dataclass(frozen=True)
class PlaneBlur:
    """One plane's PSFs and the pyramid level it is convolved on (:mod:`vrr.layered.pyramid`)."""

    kernels: np.ndarray  #: (distinct, n, n) float64, the fine PSFs
    level: int = 0  #: convolve at 1 / 2**level resolution
    bound: float = 0.0  #: the level's error bound (:func:`vrr.layered.pyramid.choose_level`)

    @property
    def distinct(self) -> int:
        """1 when the three channel PSFs are equal (coverage blurred once), else 3."""
        return self.kernels.shape[0]

    @property
    def scale(self) -> int:
        return 2**self.level

    @property
    def reach(self) -> int:
        """Radius of the PSF on the plane's level, in its pixels (:func:`coarse_kernels`)."""
        r = self.kernels.shape[-1] // 2
        return r if self.level == 0 else math.ceil(r / self.scale) + 1

    @cached_property
    def level_kernels(self) -> np.ndarray:
        """The PSFs on the plane's level (:func:`coarse_kernels`; the fine ones on level 0),
        made once for the plane's own arrays and its completion."""
        return self.kernels if self.level == 0 else coarse_kernels(self.kernels, self.scale)

    def apply(
        self, arrays: np.ndarray, pairs, out_level: int, spare=((0, 0), (0, 0))
    ) -> np.ndarray:
        """``kernels[c] * arrays[i]`` for each ``(i, c)``; ``arrays`` on the plane's level,
        the result on ``out_level`` (at most the plane's); ``spare`` as for
        :func:`~vrr.layered.convolve.convolve_pairs`, in the plane's pixels."""
        return apply_sets([self], arrays, pairs, out_level, spare)[0]


def apply_sets(blurs, arrays: np.ndarray, pairs, out_level: int,
               spare=((0, 0), (0, 0))) -> list[np.ndarray]:
    """:meth:`PlaneBlur.apply` of each of ``blurs`` (one level, PSF size and channel count),
    the arrays transformed once for all (:func:`~vrr.layered.convolve.convolve_pairs_sets`)."""
    first = blurs[0]
    if first.distinct == 1:  # one PSF serves the three channels
        pairs = [(i, 0) for i, _ in pairs]
    outs = convolve_pairs_sets(arrays, pairs, [b.level_kernels for b in blurs], spare=spare)
    ratio = 2 ** (first.level - out_level)
    if ratio == 1:
        return outs
    return [upsample(out, ratio, (out.shape[1] * ratio, out.shape[2] * ratio)) for out in outs]


def _coverage_pairs(first: int, count: int, distinct: int) -> list[tuple[int, int]]:
    return [(first + i, c) for i in range(count) for c in range(distinct)]


@dataclass
class BlurredPlane:
    """A plane blurred onto the canvas's level, ready to composite (:func:`blur_plane`)."""

    window: tuple[slice, slice]  #: the plane's window on the canvas grid
    coverage: np.ndarray | None  #: (d, h, w) its own blurred ``w`` (None for the sum)
    upper: np.ndarray | None  #: its own blurred ``w⁺`` (None for the last plane and the sum)
    colour: np.ndarray  #: (3, h, w) its own blurred premultiplied colour
    #: what it holds behind its occluders, blurred: ``(window, here, w, w⁺, colour)``, the
    #: window on the canvas grid and its place in :attr:`window`; None when nothing is hidden
    fill: tuple | None
    counts: tuple[int, int]  #: coverage and colour arrays convolved
    #: (h, w) where nothing can block the plane (no occluding edge within reach,
    #: :meth:`vrr.layered.domain.Domain.edge_free`); None where that is nowhere
    free: np.ndarray | None = None


def blur_plane(domain: Domain, j: int, blur: PlaneBlur, win, level: int, *,
               occlusion: bool = True, last: bool = False) -> BlurredPlane:
    """Plane ``j``'s own arrays and what it holds behind its occluders, blurred onto ``level``.

    It reads only the domain, never the canvas (whose level at plane ``j`` is known in
    advance), so the planes can be blurred ahead of the one being composited, in worker
    threads. The own arrays have no ``w⁺`` for the last plane (it blocks nothing) nor for the
    sum, which composites no coverage.
    """
    return blur_inputs([blur], plane_inputs(domain, j, win, blur.scale, level,
                                            occlusion=occlusion, last=last), level)[0]


@dataclass(frozen=True)
class PlaneInputs:
    """What :func:`blur_plane` convolves of a plane, before any PSF (:func:`plane_inputs`):
    the same for every set of PSFs the plane is blurred with (the sub-apertures' cells)."""

    #: the frame's domain (for the windows' discarded margins,
    #: :meth:`vrr.layered.domain.Domain.spare`)
    domain: Domain
    win: tuple[slice, slice]  #: the plane's window, fine pixels
    own: np.ndarray  #: (5, h, w) its own colour, ``w``, ``w⁺`` on its level
    fill: np.ndarray | None  #: what it holds behind its occluders, like ``own``; or None
    free: np.ndarray | None  #: :attr:`BlurredPlane.free`
    occlusion: bool
    last: bool


def plane_inputs(domain: Domain, j: int, win, s: int, level: int, *, occlusion: bool = True,
                 last: bool = False) -> PlaneInputs:
    """Plane ``j``'s arrays on its level ``s = 2**plane level`` (:class:`PlaneInputs`)."""
    own = domain.own(j, win, s, upper=occlusion and not last)
    if not occlusion:
        return PlaneInputs(domain, win, own, None, None, False, last)
    fill = _completion(domain, j, win, s, own, upper=not last)
    return PlaneInputs(domain, win, own, fill, domain.edge_free(j, win, 2**level), True, last)


def blur_inputs(blurs, inputs: PlaneInputs, level: int) -> list[BlurredPlane]:
    """A plane's :class:`PlaneInputs` blurred with each of ``blurs`` (PlaneBlur; one level,
    PSF size and channel count) onto ``level``."""
    first = blurs[0]
    s = first.scale
    win, own, fill, last = inputs.win, inputs.own, inputs.fill, inputs.last
    ratio = 2 ** (first.level - level)
    cwin = tuple(slice(w.start // s * ratio, w.stop // s * ratio) for w in win)
    if not inputs.occlusion:
        return [BlurredPlane(cwin, None, None, colour, None, (0, 3)) for colour in
                apply_sets(blurs, own[:3], [(c, c) for c in range(3)], level)]
    own_blurred = _blurred(blurs, own, level, inputs.domain.spare(win, s), last)
    counts = (1 if last else 2, 3)
    fills = [None] * len(blurs)
    if fill is not None:
        # what is completed behind the occluders lies near their edges: it is blurred over its
        # own box grown by the PSF's reach (and one coarse pixel for the interpolation), where
        # everything it sends lands
        sub = grow_box(bounding_box(np.any(fill != 0, axis=0)), first.reach + 1, fill.shape[1:])
        fine = tuple(slice(w.start + u.start * s, w.start + u.stop * s)
                     for w, u in zip(win, sub, strict=True))
        local = tuple(slice(w.start * ratio, w.stop * ratio) for w in sub)
        csub = tuple(slice(c.start + w.start, c.start + w.stop)
                     for c, w in zip(cwin, local, strict=True))
        fills = [(csub, (slice(None), *local), *blurred) for blurred in
                 _blurred(blurs, fill[:, sub[0], sub[1]], level, inputs.domain.spare(fine, s),
                          last)]
        counts = (2 * counts[0], 6)
    return [BlurredPlane(cwin, raw, raw_upper, colour, blurred_fill, counts, inputs.free)
            for (raw, raw_upper, colour), blurred_fill in zip(own_blurred, fills, strict=True)]


def sum_plane(plane: BlurredPlane, canvas: Canvas) -> tuple[int, int]:
    """The RAYS sum's share of a plane: ``out += K_j * (w_j c)``."""
    canvas.colour[(slice(None), *plane.window)] += plane.colour
    return plane.counts


def occlusion_plane(plane: BlurredPlane, canvas: Canvas, *, last: bool = False) -> tuple[int, int]:
    """Add what a blurred plane's occluders let through of it and of what it holds behind them.

    The plane's own pixels pass the blurred coverage of what lies at least ``m`` planes nearer
    (``states[0]``); what was completed behind an occluder passes only what lies at least one
    plane nearer (``states[1]``): it is behind the occluding surface whatever its distance.
    Arrays are channel-first; coverage has one channel when the plane's PSFs are equal.
    ``last``: no plane comes after this one, so what it blocks is not needed.
    Returns the numbers of coverage and colour arrays convolved.
    """
    own_t, fill_t, apart_t = canvas.states
    cwin = plane.window
    out_c, out_a = canvas.colour, canvas.coverage
    raw, raw_upper, colour = plane.coverage, plane.upper, plane.colour
    transmit = own_t.transmittance(cwin)
    if plane.free is not None:
        # no occluding edge within reach: whatever is nearer is this surface's own continuation
        # (a ground), which no ray of the pupil meets (vrr.layered.edges)
        transmit[:, plane.free] = 1.0
    # (in place where an operand is not needed again: fresh large temporaries cost page faults)
    out_c[(slice(None), *cwin)] += np.multiply(colour, transmit, out=colour)
    seen = transmit * raw
    seen_upper = None if last else transmit * raw_upper
    if plane.fill is not None:
        csub, here, cov_fill, up_fill, colour_fill = plane.fill
        t_fill = fill_t.transmittance(csub)
        out_c[(slice(None), *csub)] += np.multiply(colour_fill, t_fill, out=colour_fill)
        if not last:
            raw[here] += cov_fill
            raw_upper[here] += up_fill
            seen_upper[here] += np.multiply(up_fill, t_fill, out=up_fill)
        seen[here] += np.multiply(cov_fill, t_fill, out=cov_fill)
    out_a[(slice(None), *cwin)] += seen
    if last:
        return plane.counts
    # what blocks the planes behind: the coverage shown past separate occluders (the blocking
    # rule, separate_planes_of); the pieces of one continuous surface split across planes
    # (a ground) do not discount each other, or the sky behind would leak between them
    t_apart = apart_t.transmittance(cwin)
    shown = np.multiply(raw, t_apart, out=raw)
    shown_upper = np.multiply(raw_upper, t_apart, out=raw_upper)
    own_t.push(cwin, seen, seen_upper)
    fill_t.push(cwin, shown, shown_upper)
    apart_t.push(cwin, shown, shown_upper)
    return plane.counts


def _completion(domain: Domain, j: int, win, s: int, own: np.ndarray,
                upper: bool = True) -> np.ndarray | None:
    """What plane ``j`` holds behind its occluders (``(5, h, w)`` like ``own``), or None."""
    fill, unknown = domain.behind(j, win, s, upper=upper)
    if unknown is not None:
        if fill is None:
            fill = np.zeros_like(own)
        fill = _pull_push(own, fill, unknown, max(2, FILL_MARGIN_PX // s))
    return None if fill is None or not fill[3].any() else fill


def _blurred(blurs, arrays: np.ndarray, level: int, spare, last: bool) -> list[tuple]:
    """Per blur, blurred ``w``, ``w⁺`` (None when ``last``) and colour of ``(5, h, w)``
    ``arrays``."""
    d = blurs[0].distinct
    k = 1 if last else 2  # w, w⁺, then the colour
    outs = apply_sets(blurs, np.concatenate([arrays[3 : 3 + k], arrays[:3]]),
                      _coverage_pairs(0, k, d) + [(k + c, c) for c in range(3)], level, spare)
    return [(out[:d], (None if last else out[d : 2 * d]), out[k * d :]) for out in outs]


def _pull_push(own, fill, unknown, margin: int):
    """``fill`` plus, at the unknown fraction of each pixel, pull-push of the known values.

    Known values are the plane's own arrays and what the layers told, per known area (a coarse
    pixel partly unknown averages only its known part); the unknown pixels get the pull-push
    interpolation of them (:mod:`.fill`) over the box of the unknown pixels grown by ``margin``.
    """
    box = bounding_box(unknown > 0)
    if box is None:
        return fill
    rows, cols = grow_box(box, margin, unknown.shape)
    u = unknown[rows, cols]
    known_area = 1.0 - u
    known = known_area > 0
    values = (own[:, rows, cols] + fill[:, rows, cols]) / np.where(known, known_area, 1.0)
    fill[:, rows, cols] += u * pull_push(values, known, channel_axis=0)
    return fill
