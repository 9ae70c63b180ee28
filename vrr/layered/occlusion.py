"""Occlusion-aware compositing of the blurred planes ("over"), and the RAYS sum it replaces.

Notation: planes ``p_0 < p_1 < … < p_{P−1}`` (vergence, far to near), ``K_j`` plane ``j``'s PSF
(per channel), ``w_j(x)`` the share of pixel ``x`` on plane ``j`` (:func:`.stratify.split`),
``c(x)`` its linear colour, and ``*`` convolution.

``"sum"`` (RAYS)
    ``out = Σ_j K_j * (w_j c)``. Every plane's light is added as if nothing occluded it:
    a blurred foreground edge spreads over the background without dimming it, and the
    background hidden behind it is missing.
``"occlusion"``
    Back-to-front "over" of premultiplied colour with blurred coverage, normalised::

        out = Σ_j [T_j^m · K_j * (w_j c) + T_j^1 · K_j * (h_j c_h)]  /  (the same with c = 1)
        T_j^n = clip(1 − Σ_{k > j+n} K_k * w̃_k − K_{j+n} * w̃⁺_{j+n}, 0, 1)

    ``w_j c`` is plane ``j``'s own premultiplied colour; ``h_j c_h`` is what the plane holds
    *behind its occluders*, where the front surface lies at or nearer than ``p_{j+m}`` (the
    plane's hidden pixels): from the ``behind`` layers (the first surface behind ``p_{j+m}``;
    exact), else from a pull-push fill of the plane's own neighbourhood (:mod:`.fill`;
    plausible, never black). ``w̃_k = w_k + h_k`` is the completed coverage and ``w̃⁺_k`` its
    part from surfaces at or nearer than ``p_k`` (the upper half of the plane's range).

    ``T_j^n`` is the light from plane ``j`` not blocked by the blurred coverage of what lies
    at least ``n`` planes nearer. The shares of one pixel on neighbouring planes never block
    each other, so an in-focus scene is reproduced exactly and a surface that crosses planes is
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

"""

from __future__ import annotations


import numpy as np

from vrr.layered.convolve import convolve_rgb
from vrr.layered.domain import Domain, bounding_box, grow_box, plane_weight
from vrr.layered.fill import pull_push

__all__ = ["SELF_OCCLUSION_DPT", "FILL_MARGIN_PX", "exempt_planes_for", "Occluders", "occlusion_plane"]

#: Known pixels around the hidden ones that the pull-push fill draws on, px.
FILL_MARGIN_PX = 32
#: Surfaces nearer than this (D) do not block a plane (see the module notes).
SELF_OCCLUSION_DPT = 0.5


def exempt_planes_for(step_dpt: float) -> int:
    """``m = max(1, round(SELF_OCCLUSION_DPT / step_dpt))`` (see the module notes)."""
    return max(1, round(SELF_OCCLUSION_DPT / step_dpt))


def occlusion_plane(domain: Domain, j, kernel, win, out_c, out_a, states) -> tuple[int, int]:
    """Complete plane ``j`` behind its occluders, blur it, and add what they let through.

    The plane's own pixels pass the blurred coverage of what lies at least ``m`` planes nearer
    (``states[0]``); what was completed behind an occluder passes only what lies at least one
    plane nearer (``states[1]``): it is behind the occluding surface whatever its distance.
    Returns the numbers of coverage and colour arrays convolved.
    """
    premult, w = domain.premultiplied(j, win)
    v_win = domain.vergence[win]
    w_plus = w * (v_win >= domain.planes[j])
    near_edge = domain.near_edge(j)
    hidden = v_win >= near_edge
    own, behind = states
    fill_w = None
    if hidden.any():
        fill_c, fill_w, fill_plus = _complete(
            premult, w, w_plus, hidden, domain.planes, j, win, domain.layers, near_edge
        )
    if fill_w is not None and fill_w.any():  # behind layers may say "nothing here"
        (cov_own, cov_fill, upper), both = convolve_rgb(
            [w, fill_w, w_plus + fill_plus], np.concatenate([premult, fill_c], axis=-1), kernel
        )
        blurred, blurred_fill = both[..., :3], both[..., 3:]
        t_own, t_fill = own.transmittance(win), behind.transmittance(win)
        out_c[win] += t_own * blurred + t_fill * blurred_fill
        out_a[win] += t_own * cov_own + t_fill * cov_fill
        coverage = cov_own + cov_fill
        counts = (3, 6)
    else:
        (coverage, upper), blurred = convolve_rgb([w, w_plus], premult, kernel)
        transmit = own.transmittance(win)
        out_c[win] += transmit * blurred
        out_a[win] += transmit * coverage
        counts = (2, 3)
    for state in states:
        state.push(win, coverage, upper)
    return counts


def _complete(premult, w, w_plus, hidden, planes_dpt, j, win, layers_p, near_edge):
    """Plane ``j``'s colour, coverage and upper-half coverage behind its occluders (only there).

    Inside ``hidden`` (front surface at or nearer than ``p_{j+1}``) the plane holds the first
    ``behind`` surface at or behind its range; what no layer tells is filled by pull-push.
    """
    stacked = np.concatenate(
        [premult.astype(np.float32), w[..., None], w_plus[..., None]], axis=-1
    ).astype(np.float32)
    unknown = hidden.copy()
    for b_rgb, lo, tt, bv in layers_p:
        if not unknown.any():
            break
        v_b = bv[win]
        take = unknown & (v_b < near_edge)
        if take.any():
            wb = plane_weight(lo[win], tt[win], j)[take]
            stacked[take, :3] = wb[:, None] * b_rgb[win][take]
            stacked[take, 3] = wb
            stacked[take, 4] = wb * (v_b[take] >= planes_dpt[j])
            unknown &= ~take
    box = bounding_box(unknown)
    if box is not None:
        # pull-push around the unknown pixels only: the fill draws on the known pixels nearest
        # to them, and a margin of FILL_MARGIN_PX holds those for every hidden pixel that a
        # blurred edge can reveal
        rows, cols = grow_box(box, FILL_MARGIN_PX, unknown.shape)
        stacked[rows, cols] = pull_push(stacked[rows, cols], ~unknown[rows, cols])
    stacked[~hidden] = 0.0  # the plane's own pixels are kept apart from what fills behind
    return stacked[..., :3], stacked[..., 3], stacked[..., 4]


class Occluders:
    """Running blurred coverage of the planes nearer than the current one (nearest first).

    With ``m`` exempt planes, for plane ``j`` it holds ``S = Σ_{k ≥ j+m+1} K_k * w̃_k`` (full
    size) and planes ``j+1 … j+m``'s blurred coverage and upper-half coverage (windows), so that
    ``T_j = clip(1 − S − K_{j+m} * w̃⁺_{j+m}, 0, 1)``.
    """

    def __init__(self, shape: tuple[int, int], exempt_planes: int = 1) -> None:
        self.total = np.zeros((*shape, 3), dtype=np.float32)
        self.lag = int(exempt_planes)
        # planes j+1 … j+m, nearest to plane j first; None for a plane without pixels
        self.queue: list = []

    def transmittance(self, win: tuple[slice, slice]) -> np.ndarray:
        blocked = self.total[win].copy()
        if len(self.queue) == self.lag and self.queue[-1] is not None:
            pwin, _, upper = self.queue[-1]
            rows = slice(max(win[0].start, pwin[0].start), min(win[0].stop, pwin[0].stop))
            cols = slice(max(win[1].start, pwin[1].start), min(win[1].stop, pwin[1].stop))
            if rows.start < rows.stop and cols.start < cols.stop:
                blocked[rows.start - win[0].start : rows.stop - win[0].start,
                        cols.start - win[1].start : cols.stop - win[1].start] += upper[
                    rows.start - pwin[0].start : rows.stop - pwin[0].start,
                    cols.start - pwin[1].start : cols.stop - pwin[1].start,
                ]
        return np.clip(1.0 - blocked, 0.0, 1.0)

    def push(self, win, coverage, upper) -> None:
        self._advance((win, coverage, upper))

    def skip(self) -> None:
        self._advance(None)

    def _advance(self, entry) -> None:
        if len(self.queue) == self.lag:
            oldest = self.queue.pop()
            if oldest is not None:
                pwin, coverage, _ = oldest
                self.total[pwin] += coverage
        self.queue.insert(0, entry)
