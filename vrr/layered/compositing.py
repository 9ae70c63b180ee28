"""Blur and composite an image already split onto dioptric planes: the plane loop.

:func:`composite` takes the colour, the vergence and the planes with a PSF for each, splits the
pixels between planes (:mod:`.planes`), places each plane in the image (:mod:`.domain`), picks
its pyramid level (:mod:`.pyramid`) and blurs and composites the planes nearest first
(:mod:`.occlusion`, into the accumulators of :mod:`.canvas`), then normalises by the accumulated
coverage. :func:`vrr.layered.pipeline.simulate` prepares its arguments from depth and an eye.
With several sets of PSFs (the sub-apertures' cells, ``aperture_weights``) the sets share one
plane loop: what does not depend on the PSFs (the plane's arrays, its fill, their forward FFTs)
is made once per plane, and each set keeps its own canvas.

Memory: the peak working memory is estimated from the image and the largest PSF
(:func:`estimate_memory_bytes`) and checked against vrr's one budget (:mod:`vrr.memory`) before
the planes are blurred.
"""

from __future__ import annotations

import hashlib
import math
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import islice

import numpy as np
import numpy.typing as npt

from vrr.checks import integer, one_of
from vrr.layered.border import (
    EDGE_MODE,
    EDGE_MODES,
    approximate_border_px,
    warn_approximate_border,
)
from vrr.layered.canvas import Canvas
from vrr.layered.convolve import fft_shape
from vrr.layered.domain import Domain, grow_box, used_planes
from vrr.layered.occlusion import (
    PlaneBlur,
    blur_inputs,
    occlusion_plane,
    plane_inputs,
    sum_plane,
)
from vrr.layered.planes import split
from vrr.layered.pyramid import DEFAULT_LEVEL_TOLERANCE, choose_level
from vrr.memory import require
from vrr.threads import Workers, frame_threads

__all__ = ["composite", "estimate_memory_bytes", "PlaneRecord", "COMPOSITING_MODES"]

COMPOSITING_MODES = ("occlusion", "sum")
#: Below this accumulated coverage the normalisation is skipped (no surface reaches the pixel).
_EPS_COVERAGE = 1e-6

#: ``kernel_of_plane(j, level=0)``: plane ``j``'s PSFs at the frame pitch × ``2**level``
#: (the pyramid level is chosen before the PSF is asked for)
KernelOfPlane = Callable[..., npt.NDArray[np.float64]]
#: ``kernels_of_planes(js, done, *, levels=None)``: the same for many planes at once
KernelsOfPlanes = Callable[..., Sequence[npt.NDArray[np.float64]]]
#: ``levels_of_planes(js, tolerance)``: each plane's ``(level, bound)``, chosen before its PSFs
#: are asked for (:func:`vrr.layered.level_choice.plane_levels`)
LevelsOfPlanes = Callable[[list[int], float], Sequence[tuple[int, float]]]
#: Pyramid levels chosen so far, ``(level, bound)`` by PSF content and tolerance (_plane_blur)
_LEVELS: dict[tuple, tuple[int, float]] = {}
_LEVELS_HELD = 4096
#: Planes blurred ahead of the one composited, each in a worker thread (at most
#: :func:`vrr.threads.frame_threads`: none with ``VRR_THREADS=1`` or for a small frame)
_BLURRED_AHEAD = 2

@dataclass(frozen=True)
class PlaneRecord:
    """What one plane cost (passed to ``on_plane``; benchmarks compare it with the FFT floor)."""

    plane: int  #: index into the plane vergences
    vergence_dpt: float  #: the plane's vergence, D
    window: tuple[int, int]  #: rows, columns of the window convolved
    psf_px: int  #: the PSF's side, pixels
    shared: int  #: coverage arrays convolved (each with the three channel PSFs)
    colour: int  #: colour arrays convolved (each with its channel's PSF)
    #: the loop's wall time from the plane before (waiting for its blur, compositing)
    seconds: float
    level: int = 0  #: pyramid level the plane was convolved on (:mod:`vrr.layered.pyramid`)
    level_error: float = 0.0  #: the level's error bound (relative, per frequency)


def composite(
    rgb: npt.NDArray[np.float32],
    vergence_dpt: npt.NDArray[np.float64],
    planes_dpt: npt.NDArray[np.float64],
    kernel_of_plane: KernelOfPlane,
    *,
    compositing: str = "occlusion",
    behind: Sequence[tuple[np.ndarray, np.ndarray]] = (),
    progress: bool | None = None,
    on_plane: Callable[[PlaneRecord], None] | None = None,
    exempt_planes: int | Sequence[int] = 1,
    overscan_px: int = 0,
    edge: str = EDGE_MODE,
    stacklevel: int = 2,
    level_tolerance: float = DEFAULT_LEVEL_TOLERANCE,
    aperture_weights: Sequence[float] | None = None,
    separate_planes: int | Sequence[int] = 1,
    kernels_of_planes: KernelsOfPlanes | None = None,
    levels_of_planes: LevelsOfPlanes | None = None,
    with_summed: bool = False,
) -> npt.NDArray[np.float32] | tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
    """Blur and composite an RGB + vergence image plane by plane (:mod:`vrr.layered.occlusion`).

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
    on_plane : callable, optional
        Called with a :class:`PlaneRecord` after each plane is composited.
    exempt_planes : int or sequence of int, default 1
        ``m`` of :mod:`vrr.layered.occlusion`: planes ``j+1 … j+m−1`` never block plane ``j``;
        one count for all planes, or one per plane (a lattice finer near the focus,
        :func:`vrr.layered.occlusion.exempt_planes_for`).
    overscan_px, edge
        As for :func:`simulate` (the result is not cropped here).
    stacklevel : int, default 2
        Of the :class:`~vrr.layered.border.ApproximateBorderWarning`, counted from the caller.
    separate_planes : int or sequence of int, default 1
        ``N`` of :mod:`vrr.layered.occlusion`: a plane shows the planes behind its coverage past
        the occluders at least ``N`` planes nearer; one count for all planes, or one per plane
        (:func:`vrr.layered.occlusion.separate_planes_of`, what :func:`vrr.simulate` passes).
    kernels_of_planes : callable, optional
        ``kernels_of_planes(planes, done) -> list`` of the PSFs of the plane indices ``planes``
        at once, calling ``done()`` as each is ready (``vrr.simulate`` passes vrr's engine's,
        :func:`vrr.pointspread.psf_rgb_planes`, which computes them over threads); replaces
        ``kernel_of_plane`` when given. It takes ``levels=`` (one pyramid level per plane) and
        then returns each plane's PSFs integrated at its level's pitch.
    levels_of_planes : callable, optional
        ``levels_of_planes(planes, level_tolerance) -> [(level, bound), ...]``: each plane's
        pyramid level chosen before its PSFs are asked for
        (:func:`vrr.layered.level_choice.plane_levels`). With ``kernels_of_planes`` the PSFs
        are then asked for at those levels' pitches and convolved as they come; with
        ``kernel_of_plane`` (PSFs at the frame's pitch: a caller's own, or the sub-apertures')
        they are resampled onto the levels (:func:`vrr.layered.pyramid.coarse_kernels`).
        Without it each level is chosen from the frame-pitch PSFs' MTF
        (:func:`vrr.layered.pyramid.choose_level`).
    with_summed : bool, default False
        With ``aperture_weights``: also return the composite of the apertures' weighted sum of
        PSFs ``Σ_a π_a K_a`` (channel 0's, for all three), from the same plane loop
        (:mod:`vrr.layered.subapertures`' bracket).

    Returns
    -------
    (H, W, 3) float32
        Or ``(apertures', summed PSFs')`` with ``with_summed``.
    """
    one_of(compositing, "compositing", COMPOSITING_MODES)
    exempt_planes = integer(exempt_planes, "exempt_planes", minimum=1) \
        if np.ndim(exempt_planes) == 0 else _per_plane(exempt_planes, planes_dpt.size)
    one_of(edge, "edge", EDGE_MODES)
    overscan_px = integer(overscan_px, "overscan_px", minimum=0)
    occlusion = compositing == "occlusion"
    height, width = vergence_dpt.shape
    lower, t = split(vergence_dpt, planes_dpt)
    layers = [(np.asarray(b_rgb), *split(b_v, planes_dpt), b_v) for b_rgb, b_v in behind] \
        if occlusion else []
    used = used_planes([(lower, t)] + [(lo, tt) for _, lo, tt, _ in layers], planes_dpt.size)
    kernels: dict[int, np.ndarray] = {}
    planes = [int(j) for j in used]
    # (level, bound) of the planes whose level is chosen before their PSFs; None: chosen from
    # their MTF (vrr.layered.level_choice)
    chosen: dict[int, tuple[int, float] | None] = dict.fromkeys(planes)
    if levels_of_planes is not None and level_tolerance > 0.0:
        chosen = {j: None if c is None else (int(c[0]), float(c[1])) for j, c in
                  zip(planes, levels_of_planes(planes, level_tolerance), strict=True)}
    # the planes whose PSFs are asked for at their level's pitch
    at_level = {j: kernels_of_planes is not None and chosen[j] is not None and chosen[j][0] > 0
                for j in planes}
    with _progress(used.size, "vrr simulate: PSFs", progress) as bar:
        if kernels_of_planes is not None:
            given = kernels_of_planes(planes, bar.update, levels=[
                chosen[j][0] if at_level[j] else 0 for j in planes])
        else:
            given = []
            for j in planes:
                given.append(kernel_of_plane(j))
                bar.update()
        for j, k in zip(planes, given, strict=True):
            kernels[j] = _check_kernel(k, j) if aperture_weights is None else \
                np.stack([_check_kernel(one, j) for one in k])
    # the planes' PSFs in the frame's pixels (those asked for at a level's pitch spread over
    # 2**level times as many)
    scales = {j: 2 ** chosen[j][0] if at_level[j] else 1 for j in kernels}
    n_max = max(_frame_side(k.shape[-1], scales[j]) for j, k in kernels.items())
    require(
        estimate_memory_bytes((height, width), n_max, compositing),
        f"simulating a {width}x{height} image with PSFs up to {n_max} px across",
        "use a smaller image, a smaller pupil or a smaller max_dpt",
    )
    whole = kernels if aperture_weights is None else {
        j: np.tensordot(np.asarray(aperture_weights, dtype=np.float64), k, axes=1)
        for j, k in kernels.items()}
    whole = {j: _on_frame_pixels(k, scales[j]) for j, k in whole.items()}
    warn_approximate_border(approximate_border_px(whole, lower, t, overscan_px=overscan_px),
                            overscan_px=overscan_px, mode=edge, stacklevel=stacklevel)
    levels = {j: None if chosen[j] is None else (*chosen[j], at_level[j]) for j in kernels}
    args = (rgb, vergence_dpt, lower, t, layers, planes_dpt, exempt_planes, occlusion,
            (level_tolerance, levels), progress, on_plane, separate_planes, edge, overscan_px)
    if aperture_weights is None:
        return _normalised(*_accumulate([kernels], *args)[0], occlusion, rgb)
    # one composite per sub-aperture with its own PSFs, summed with the apertures' weights (in
    # one plane loop: what does not depend on the PSFs is made once per plane)
    weights = np.asarray(aperture_weights, dtype=np.float64)
    sets = [{j: k[a] for j, k in kernels.items()} for a in range(len(aperture_weights))]
    if with_summed:
        # one channel summed and repeated: summed per channel, the dot's round-off can make
        # the three differ, and the plane then counts as chromatic
        sets.append({j: np.repeat(np.tensordot(weights, k[:, 0], axes=1)[None], 3, axis=0)
                     for j, k in kernels.items()})
    sums = _accumulate(sets, *args)
    colour = coverage = 0.0
    for weight, (c, w) in zip(aperture_weights, sums, strict=False):
        colour = colour + weight * c
        coverage = coverage + weight * w if occlusion else None
    result = _normalised(colour, coverage, occlusion, rgb)
    return (result, _normalised(*sums[-1], occlusion, rgb)) if with_summed else result


def _normalised(colour, coverage, occlusion: bool, rgb) -> np.ndarray:
    """The accumulated colour over its coverage, ``(H, W, 3)`` float32."""
    result = colour
    if occlusion:
        result = np.where(coverage > _EPS_COVERAGE,
                          result / np.maximum(coverage, _EPS_COVERAGE), result)
    if float(np.min(rgb)) >= 0.0:
        # non-negative light through non-negative PSFs: negatives are FFT round-off
        np.maximum(result, 0.0, out=result)
    return np.ascontiguousarray(np.moveaxis(result, 0, -1), dtype=np.float32)


def _per_plane(counts, planes: int) -> tuple[int, ...]:
    """``exempt_planes`` given per plane: ``planes`` integers ``>= 1``."""
    counts = tuple(integer(m, "exempt_planes[j]", minimum=1) for m in counts)
    if len(counts) != planes:
        raise ValueError(f"exempt_planes must give one count per plane ({planes}), "
                         f"got {len(counts)}")
    return counts


def _accumulate(kernel_sets, rgb, vergence_dpt, lower, t, layers, planes_dpt, exempt_planes,
                occlusion, level_tolerance, progress, on_plane, separate_planes, edge, overscan):
    """Blur and composite every plane with each set of PSFs (a dict plane -> PSFs); per set
    the frame's colour sum and coverage, channel-first.

    The sets share one plane loop, and with it each plane's arrays and pull-push fill, where
    their planes' levels and PSF sizes agree (the sub-apertures' cells); else each set has its
    own loop."""
    tolerance, levels = level_tolerance
    blur_sets = _on_finest([{j: _plane_blur(k, tolerance, levels[j]) for j, k in kernels.items()}
                            for kernels in kernel_sets])
    if any(_shape_of(b) != _shape_of(blur_sets[0]) for b in blur_sets[1:]):
        return [_accumulate([k], rgb, vergence_dpt, lower, t, layers, planes_dpt,
                            exempt_planes, occlusion, level_tolerance, progress, on_plane,
                            separate_planes, edge, overscan)[0] for k in kernel_sets]
    height, width = vergence_dpt.shape
    blurs = blur_sets[0]
    # a plane's light reaches its PSF's radius, plus two coarse pixels on a coarse level (the
    # coarse PSF's rounding and the bilinear interpolation)
    radius = {j: _frame_side(b.kernels.shape[-1], _own_scale(b)) // 2
              + (2 * b.scale if b.level else 0) for j, b in blurs.items()}
    domain = Domain.padded(rgb, vergence_dpt, lower, t, layers, planes_dpt, exempt_planes,
                            margin=max(radius.values()),
                            block=max(b.scale for b in blurs.values()), edge=edge,
                            inset=overscan, reach_px=_reach_of_planes(radius, planes_dpt.size))
    # the nearest plane's level first (see vrr.layered.canvas)
    nearest = max(blurs)
    canvases = [Canvas(domain.shape, blurs[nearest].level,
                       max(b.distinct for b in one.values()), occlusion, exempt_planes,
                       separate_planes) for one in blur_sets]
    frame = domain.frame
    farthest = min(j for j in blurs if domain.boxes.get(j) is not None)

    jobs = _plane_jobs(domain, blurs, radius, occlusion, farthest, canvases[0].level)
    ahead = frame_threads(domain.shape[0] * domain.shape[1], _BLURRED_AHEAD)
    with _progress(len(blurs) * len(blur_sets), "vrr simulate: planes", progress) as bar, \
            Workers(ahead) as worker:
        # a plane's blur reads only the domain: the next planes are blurred in worker threads
        # while this one is composited (numpy's binning, FFTs and interpolation release the
        # GIL), so the loop itself only multiplies by the blocking states and accumulates
        def blur(job):
            j, plane, win, last, level = job
            return worker.submit(_blur_sets, domain, j, [b[j] for b in blur_sets], win, level,
                                 occlusion, last)

        planned = iter([job for job in jobs if job is not None])
        pending = deque(blur(job) for job in islice(planned, ahead))
        started = time.perf_counter()
        for job in jobs:
            if job is None:
                for canvas in canvases:
                    canvas.skip()
                continue
            j, plane, win, last, level = job
            blurred_sets = pending.popleft().result()
            following = next(planned, None)
            if following is not None:
                pending.append(blur(following))
            for canvas, blurred, planes in zip(canvases, blurred_sets, blur_sets, strict=True):
                # later planes read the blocking states only within their radius of the frame
                canvas.refine(level, _grown(frame, max(radius[i] for i in blurs if i <= j)))
                if occlusion:
                    counts = occlusion_plane(blurred, canvas, last=last)
                else:
                    counts = sum_plane(blurred, canvas)
                if on_plane is not None:
                    on_plane(PlaneRecord(
                        plane=j, vergence_dpt=float(planes_dpt[j]),
                        window=(win[0].stop - win[0].start, win[1].stop - win[1].start),
                        psf_px=_frame_side(planes[j].kernels.shape[-1], _own_scale(planes[j])),
                        shared=counts[0], colour=counts[1],
                        seconds=time.perf_counter() - started, level=plane.level,
                        level_error=plane.bound,
                    ))
                    started = time.perf_counter()
                bar.update()
            del blurred_sets
            started = time.perf_counter()

    out = []
    for canvas in canvases:
        canvas.refine(0, frame, states=False)  # (no plane reads the blocking states now)
        out.append(canvas.totals((domain.margin, domain.margin + height, domain.margin,
                                  domain.margin + width)))
    return out


def _shape_of(blurs: dict) -> dict:
    """What a shared plane loop needs equal across PSF sets: each plane's level, PSF side and
    kind (at its level's pitch or not)."""
    return {j: (b.level, b.kernels.shape[-1], type(b)) for j, b in blurs.items()}


def _on_finest(blur_sets: list[dict]) -> list[dict]:
    """Each plane of every set on the finest of the levels the sets chose for it (each set's
    choice keeps its error within the tolerance; a finer level only lowers it), so that the
    sets can share one plane loop. Planes whose PSFs were asked for at a level's pitch, or
    differ in size between the sets, are left as they are."""
    if len(blur_sets) == 1:
        return blur_sets
    out = [dict(b) for b in blur_sets]
    for j in blur_sets[0]:
        planes = [b[j] for b in blur_sets]
        if any(type(p) is not PlaneBlur or p.kernels.shape[-1] != planes[0].kernels.shape[-1]
               for p in planes):
            continue
        finest = min(planes, key=lambda p: p.level)
        for one, p in zip(out, planes, strict=True):
            if p.level != finest.level:
                one[j] = PlaneBlur(p.kernels, finest.level, finest.bound)
    return out


def _blur_sets(domain, j, blurs, win, level, occlusion, last):
    """Plane ``j`` blurred with each of ``blurs`` (its arrays and fill made once)."""
    inputs = plane_inputs(domain, j, win, blurs[0].scale, level, occlusion=occlusion, last=last)
    if all(b.distinct == blurs[0].distinct for b in blurs):
        return blur_inputs(blurs, inputs, level)
    return [blur_inputs([b], inputs, level)[0] for b in blurs]


def _plane_jobs(domain: Domain, blurs: dict, radius: dict, occlusion: bool, farthest: int,
                level: int):
    """``(j, blur, window, last, canvas level)`` for each plane nearest first (the canvas
    starting on ``level`` and refined onto each finer plane's level), None for a plane left
    out (no PSF or no pixels: the canvas still steps past it)."""
    jobs = []
    frame = domain.frame
    reach = 0  # largest blur radius of the planes nearer than the current one
    for j in range(domain.planes.size - 1, -1, -1):  # nearest first
        box = domain.boxes.get(j)
        if j not in blurs or box is None:
            jobs.append(None)
            continue
        blur = blurs[j]
        # a plane's light spreads over its PSF's radius; what it holds behind a nearer
        # surface shows only within that surface's blur radius of the surface's edge, and
        # the pull-push fill is carried at most one radius of its own beyond the plane's
        # box (further it is a guess: on the cubes at 0.5' it changed "occlusion" without
        # behind layers by under 0.8 dB either way and nothing with them)
        grow = radius[j] + (min(reach, radius[j]) if occlusion else 0)
        # only the frame is returned: what lies beyond one radius of it reaches nothing
        # there (every step but the convolutions is per pixel)
        win = _whole_blocks(_intersect(grow_box(box, grow, domain.shape),
                                       grow_box(frame, radius[j], domain.shape)), blur.scale)
        level = min(level, blur.level)
        jobs.append((j, blur, win, j == farthest, level))
        reach = max(reach, radius[j])
    return jobs


def _reach_of_planes(radius: dict, n_planes: int) -> np.ndarray:
    """``(P,)`` how far beyond the frame each plane's pixels matter, px (planes without a PSF
    hold no pixels: no limit)."""
    reach = np.full(n_planes + 1, np.iinfo(np.int32).max // 4, dtype=np.int64)
    for j, r in radius.items():
        reach[j] = r
    return reach


def _grown(box, margin: int) -> tuple[int, int, int, int]:
    return box[0] - margin, box[1] + margin, box[2] - margin, box[3] + margin


def _intersect(a, b) -> tuple[slice, slice]:
    return tuple(  # type: ignore
        slice(max(x.start, y.start), min(x.stop, y.stop)) for x, y in zip(a, b, strict=True))


def _whole_blocks(win, s: int) -> tuple[slice, slice]:
    """``win`` grown to whole blocks of ``s`` pixels (the domain is a whole number of them)."""
    return tuple(slice(w.start // s * s, -(-w.stop // s) * s) for w in win)  # type: ignore


@dataclass(frozen=True)
class _AtLevel(PlaneBlur):
    """A plane's PSFs asked for at its level's pitch: convolved as they are, not resampled."""

    @property
    def reach(self) -> int:
        return self.kernels.shape[-1] // 2

    @property
    def level_kernels(self) -> np.ndarray:
        return self.kernels


def _own_scale(blur: PlaneBlur) -> int:
    """Frame pixels per pixel of the blur's PSFs (its level's scale if asked for there)."""
    return blur.scale if isinstance(blur, _AtLevel) else 1


def _frame_side(n: int, scale: int) -> int:
    """Side, in frame pixels, of an odd ``n``-pixel PSF whose pixels are ``scale`` frame
    pixels wide."""
    return (n // 2) * scale * 2 + 1


def _on_frame_pixels(kernel: np.ndarray, scale: int) -> np.ndarray:
    """A PSF on pixels ``scale`` frame pixels wide spread evenly over frame pixels (an odd
    side; for the border's reach, :func:`vrr.layered.border.approximate_border_px`)."""
    if scale == 1:
        return kernel
    fine = np.repeat(np.repeat(kernel, scale, axis=-1), scale, axis=-2) / float(scale * scale)
    side = _frame_side(kernel.shape[-1], scale)
    lo = (fine.shape[-1] - side) // 2
    return fine[..., lo : lo + side, lo : lo + side]


def _plane_blur(kernel: np.ndarray, tolerance: float,
                chosen: tuple[int, float, bool] | None = None) -> PlaneBlur:
    """Plane's PSFs and level: ``chosen = (level, bound, at_level)`` when the level was chosen
    before the PSFs were asked for (``at_level``: they are at its pitch), else chosen here
    from their MTF."""
    distinct = 1 if np.array_equal(kernel[0], kernel[1]) and np.array_equal(kernel[0], kernel[2]) \
        else 3
    kernels = np.ascontiguousarray(kernel[:distinct])
    if chosen is not None:
        level, bound, at_level = chosen
        return (_AtLevel if at_level and level > 0 else PlaneBlur)(kernels, level, bound)
    # the level is a pure function of the PSFs and the tolerance, so it is memoised under their
    # content: a simulation meets the same PSFs on every frame, and the MTF behind the choice
    # cost 0.1 s of the full road's 1.2 s (hashing its 40 planes' PSFs costs a few ms)
    key = (kernels.shape, float(tolerance),
           hashlib.blake2b(kernels.data, digest_size=16).digest())
    choice = _LEVELS.get(key)
    if choice is None:
        choice = choose_level(kernels, tolerance)
        if len(_LEVELS) >= _LEVELS_HELD:
            del _LEVELS[next(iter(_LEVELS))]  # the oldest
        _LEVELS[key] = choice
    return PlaneBlur(kernels, *choice)


def estimate_memory_bytes(shape: tuple[int, int], n_max: int, compositing: str) -> int:
    """Rough peak memory (bytes) of :func:`composite` for an image ``shape`` and largest PSF
    ``n_max``."""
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


def _check_kernel(kernel: np.ndarray, j: int) -> np.ndarray:
    k = np.asarray(kernel, dtype=np.float64)
    if k.ndim != 3 or k.shape[0] != 3 or k.shape[1] != k.shape[2] or k.shape[1] % 2 == 0:
        raise ValueError(f"plane {j}: PSF must be (3, n, n) with odd n, got shape {k.shape}")
    if not np.all(np.isfinite(k)):
        raise ValueError(f"plane {j}: PSF holds non-finite values")
    return k


def _progress(total: int, desc: str, enabled: bool | None):
    from vrr.progress import progress_bar

    return progress_bar(total, desc, unit="plane", enabled=enabled)
