"""Layered compositing of the blurred dioptric planes: the RAYS sum, and occlusion-aware "over".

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

Borders: the image is extended by edge replication by the largest PSF radius before blurring
(blur near the frame sees more of what is at the frame's edge; pass an overscan margin to do
better) and cropped back afterwards.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from vrr.simulate.convolve import convolve_rgb, fft_shape
from vrr.simulate.fill import pull_push
from vrr.simulate.stratify import split

__all__ = [
    "composite", "COMPOSITING_MODES", "SELF_OCCLUSION_DPT", "estimate_memory_bytes",
    "exempt_planes_for",
]

COMPOSITING_MODES = ("occlusion", "sum")
#: Known pixels around the hidden ones that the pull-push fill draws on, px.
FILL_MARGIN_PX = 32
#: Surfaces nearer than this (D) do not block a plane (see the module notes).
SELF_OCCLUSION_DPT = 0.5
#: Below this accumulated coverage the normalisation is skipped (no surface reaches the pixel).
_EPS_COVERAGE = 1e-6
#: Fraction of the available memory a simulation may plan to use before refusing.
MEMORY_FRACTION = 0.8

KernelOfPlane = Callable[[int], npt.NDArray[np.float64]]


def exempt_planes_for(step_dpt: float) -> int:
    """``m = max(1, round(SELF_OCCLUSION_DPT / step_dpt))`` (see the module notes)."""
    return max(1, round(SELF_OCCLUSION_DPT / step_dpt))


def _plane_weight(lower: np.ndarray, t: np.ndarray, j: int) -> np.ndarray:
    return np.where(lower == j, 1.0 - t, 0.0) + np.where(lower + 1 == j, t, 0.0)


def _bbox(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


def _plane_boxes(splits, n_planes: int) -> dict[int, tuple[int, int, int, int]]:
    """Bounding box ``(r0, r1, c0, c1)`` of the pixels with weight on each plane."""
    big = np.iinfo(np.int64).max
    r0 = np.full(n_planes, big)
    c0 = np.full(n_planes, big)
    r1 = np.full(n_planes, -1)
    c1 = np.full(n_planes, -1)
    for lower, t in splits:
        rows, cols = np.indices(lower.shape)
        for plane, keep in ((lower, t < 1.0), (lower + 1, t > 0.0)):
            p, r, c = plane[keep], rows[keep], cols[keep]
            np.minimum.at(r0, p, r)
            np.maximum.at(r1, p, r)
            np.minimum.at(c0, p, c)
            np.maximum.at(c1, p, c)
    return {j: (int(r0[j]), int(r1[j]) + 1, int(c0[j]), int(c1[j]) + 1)
            for j in range(n_planes) if r1[j] >= 0}


def _grow(box, margin: int, shape) -> tuple[slice, slice]:
    r0, r1, c0, c1 = box
    return (
        slice(max(r0 - margin, 0), min(r1 + margin, shape[0])),
        slice(max(c0 - margin, 0), min(c1 + margin, shape[1])),
    )


def _check_kernel(kernel: np.ndarray, j: int) -> np.ndarray:
    k = np.asarray(kernel, dtype=np.float64)
    if k.ndim != 3 or k.shape[0] != 3 or k.shape[1] != k.shape[2] or k.shape[1] % 2 == 0:
        raise ValueError(f"plane {j}: PSF must be (3, n, n) with odd n, got shape {k.shape}")
    if not np.all(np.isfinite(k)):
        raise ValueError(f"plane {j}: PSF holds non-finite values")
    return k


def estimate_memory_bytes(shape: tuple[int, int], n_max: int, compositing: str) -> int:
    """Rough peak memory of :func:`composite` for an image ``shape`` and largest PSF ``n_max``."""
    r = n_max // 2
    padded = (shape[0] + 2 * r) * (shape[1] + 2 * r)
    fast = math.prod(fft_shape((shape[0] + 2 * r, shape[1] + 2 * r), n_max))
    # full-size float32 (H, W, 3) accumulators and per-plane results
    images = 12 if compositing == "occlusion" else 4
    # FFT work per pixel of the padded fast shape (complex128 half spectra, 8 B per pixel):
    # occlusion 9 input spectra, 15 products, 15 real float64 outputs; sum 3 of each
    fft = 9 * 8 + 15 * 8 + 15 * 8 if compositing == "occlusion" else 3 * 8 * 3
    fill = 4 * 8 * 3 if compositing == "occlusion" else 0
    return int(padded * (images * 12 + fill) + fast * fft)


def _available_bytes() -> int | None:
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def _memory_guard(shape, n_max: int, compositing: str) -> None:
    need = estimate_memory_bytes(shape, n_max, compositing)
    available = _available_bytes()
    if available is not None and need > MEMORY_FRACTION * available:
        raise MemoryError(
            f"simulating a {shape[1]}x{shape[0]} image with PSFs up to {n_max} px across needs "
            f"about {need / 2**30:.1f} GiB, more than {MEMORY_FRACTION:.0%} of the "
            f"{available / 2**30:.1f} GiB available; use a smaller image, a smaller pupil or "
            "a smaller max_dpt"
        )


def _progress(total: int, desc: str, enabled: bool | None):
    from tqdm.auto import tqdm

    disable = None if enabled is None else not enabled
    return tqdm(total=total, desc=desc, unit="plane", file=sys.stderr, disable=disable, leave=False)


def composite(
    rgb: npt.NDArray[np.float32],
    vergence_dpt: npt.NDArray[np.float64],
    planes_dpt: npt.NDArray[np.float64],
    kernel_of_plane: KernelOfPlane,
    *,
    compositing: str = "occlusion",
    behind: Sequence[tuple[np.ndarray, np.ndarray]] = (),
    progress: bool | None = None,
    record: list | None = None,
    exempt_planes: int = 1,
) -> npt.NDArray[np.float32]:
    """Blur and composite an RGB + vergence image plane by plane (see the module notes).

    Parameters
    ----------
    rgb : (H, W, 3) float32
        Linear colour of the first visible surface.
    vergence_dpt : (H, W) float64
        Its vergence ``1/Z``, D, within ``[planes_dpt[0], planes_dpt[-1]]``.
    planes_dpt : (P,) float64
        Plane vergences, ascending, ``P ≥ 2``.
    kernel_of_plane : callable
        ``kernel_of_plane(j) -> (3, n, n)`` PSFs of plane ``j`` (called once per plane used).
    compositing : {"occlusion", "sum"}
    behind : sequence of (rgb (H, W, 3), vergence (H, W))
        Surfaces behind the first one, front to back (occlusion only; ignored by "sum").
    progress : bool or None
        Show a progress bar (None: only on a terminal).
    exempt_planes : int, default 1
        ``m`` in the module notes: planes ``j+1 … j+m−1`` never block plane ``j``.
    record : list, optional
        If given, one dict per plane computed is appended: ``plane``, ``vergence_dpt``,
        ``window`` (rows, cols), ``psf_px``, ``shared`` and ``colour`` (arrays convolved),
        ``seconds`` (for benchmarks: the FFT floor of the same work).

    Returns
    -------
    (H, W, 3) float32
    """
    if compositing not in COMPOSITING_MODES:
        raise ValueError(f"compositing must be one of {COMPOSITING_MODES}, got {compositing!r}")
    if isinstance(exempt_planes, bool) or not isinstance(exempt_planes, (int, np.integer)) \
            or exempt_planes < 1:
        raise ValueError(f"exempt_planes must be an integer >= 1, got {exempt_planes!r}")
    occlusion = compositing == "occlusion"
    height, width = vergence_dpt.shape
    lower, t = split(vergence_dpt, planes_dpt)
    layers = [(np.asarray(b_rgb), *split(b_v, planes_dpt), b_v) for b_rgb, b_v in behind] \
        if occlusion else []
    used = _used_planes([(lower, t)] + [(lo, tt) for _, lo, tt, _ in layers], planes_dpt.size)
    kernels: dict[int, np.ndarray] = {}
    with _progress(used.size, "vrr simulate: PSFs", progress) as bar:
        for j in used:
            kernels[int(j)] = _check_kernel(kernel_of_plane(int(j)), int(j))
            bar.update()
    n_max = max(k.shape[-1] for k in kernels.values())
    _memory_guard((height, width), n_max, compositing)
    domain = _Domain.padded(rgb, vergence_dpt, lower, t, layers, planes_dpt, exempt_planes,
                            margin=n_max // 2)
    out_c = np.zeros((*domain.shape, 3), dtype=np.float32)
    out_a = np.zeros((*domain.shape, 3), dtype=np.float32) if occlusion else None
    states = (_Occluders(domain.shape, exempt_planes), _Occluders(domain.shape, 1)) \
        if occlusion else ()

    with _progress(used.size, "vrr simulate: planes", progress) as bar:
        for j in range(planes_dpt.size - 1, -1, -1):  # nearest first
            box = domain.boxes.get(j)
            if j not in kernels or box is None:
                for state in states:
                    state.skip()
                continue
            kernel = kernels[j]
            r = kernel.shape[-1] // 2
            win = _grow(box, r + (domain.margin if occlusion else 0), domain.shape)
            started = time.perf_counter()
            if occlusion:
                counts = _occlusion_plane(domain, j, kernel, win, out_c, out_a, states)
            else:
                out_c[win] += convolve_rgb([], domain.premultiplied(j, win)[0], kernel)[1]
                counts = (0, 3)
            _note(record, j, planes_dpt, win, kernel, counts, started)
            bar.update()

    crop = (slice(domain.margin, domain.margin + height), slice(domain.margin, domain.margin + width))
    result = out_c[crop]
    if occlusion:
        coverage = out_a[crop]
        result = np.where(coverage > _EPS_COVERAGE,
                          result / np.maximum(coverage, _EPS_COVERAGE), result)
    if float(np.min(rgb)) >= 0.0:
        # non-negative light through non-negative PSFs: negatives are FFT round-off
        np.maximum(result, 0.0, out=result)
    return np.ascontiguousarray(result, dtype=np.float32)


def _used_planes(splits, n_planes: int) -> np.ndarray:
    """Indices of the planes that receive weight from any pixel."""
    used = np.zeros(n_planes, dtype=bool)
    for lower, t in splits:
        used[np.unique(lower[t < 1.0])] = True
        used[np.unique(lower[t > 0.0]) + 1] = True
    return np.flatnonzero(used)


@dataclass
class _Domain:
    """The image and its layers, edge-padded by ``margin``, split onto the planes."""

    rgb: np.ndarray
    vergence: np.ndarray
    lower: np.ndarray
    t: np.ndarray
    layers: list
    planes: np.ndarray
    exempt_planes: int
    margin: int
    boxes: dict

    @classmethod
    def padded(cls, rgb, vergence, lower, t, layers, planes, exempt_planes, *, margin):
        def pad(a):
            widths = ((margin, margin), (margin, margin)) + ((0, 0),) * (a.ndim - 2)
            return np.pad(a, widths, mode="edge") if margin else a

        lower_p, t_p = pad(lower), pad(t)
        layers_p = [(pad(b_rgb), pad(lo), pad(tt), pad(bv)) for b_rgb, lo, tt, bv in layers]
        boxes = _plane_boxes([(lower_p, t_p)] + [(lo, tt) for _, lo, tt, _ in layers_p], planes.size)
        return cls(pad(np.asarray(rgb, dtype=np.float32)), pad(vergence), lower_p, t_p, layers_p,
                   planes, exempt_planes, margin, boxes)

    @property
    def shape(self) -> tuple[int, int]:
        return self.vergence.shape

    def near_edge(self, j: int) -> float:
        """``p_{j+m}``: front surfaces at or nearer than this hide plane ``j``."""
        k = j + self.exempt_planes
        return float(self.planes[k]) if k < self.planes.size else math.inf

    def premultiplied(self, j: int, win) -> tuple[np.ndarray, np.ndarray]:
        """Plane ``j``'s premultiplied front colour and coverage in window ``win``."""
        w = _plane_weight(self.lower[win], self.t[win], j)
        return w[..., None] * self.rgb[win], w


def _occlusion_plane(domain: _Domain, j, kernel, win, out_c, out_a, states) -> tuple[int, int]:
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


def _note(record, j, planes_dpt, win, kernel, counts, started) -> None:
    if record is not None:
        record.append(dict(
            plane=j, vergence_dpt=float(planes_dpt[j]),
            window=(win[0].stop - win[0].start, win[1].stop - win[1].start),
            psf_px=int(kernel.shape[-1]), shared=counts[0], colour=counts[1],
            seconds=time.perf_counter() - started,
        ))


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
            wb = _plane_weight(lo[win], tt[win], j)[take]
            stacked[take, :3] = wb[:, None] * b_rgb[win][take]
            stacked[take, 3] = wb
            stacked[take, 4] = wb * (v_b[take] >= planes_dpt[j])
            unknown &= ~take
    box = _bbox(unknown)
    if box is not None:
        # pull-push around the unknown pixels only: the fill draws on the known pixels nearest
        # to them, and a margin of FILL_MARGIN_PX holds those for every hidden pixel that a
        # blurred edge can reveal
        rows, cols = _grow(box, FILL_MARGIN_PX, unknown.shape)
        stacked[rows, cols] = pull_push(stacked[rows, cols], ~unknown[rows, cols])
    stacked[~hidden] = 0.0  # the plane's own pixels are kept apart from what fills behind
    return stacked[..., :3], stacked[..., 3], stacked[..., 4]


class _Occluders:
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
