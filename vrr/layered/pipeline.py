"""``vrr.simulate``: an RGB-D image and an eye in, what that person sees out.

Pipeline: depth → vergence ``1/Z`` (:mod:`.planes`) → dioptric planes on a lattice anchored at
the sharp vergence → one PSF per plane and channel (``vrr.psf_rgb``, cached by the PSF engine)
→ each plane blurred over its box (:mod:`.domain`, :mod:`.convolve`) → composited back to
front (:mod:`.occlusion`; or the RAYS sum) → normalised by the accumulated coverage.

Defocus sign: a plane at vergence ``v`` seen by an eye whose sharp vergence is ``v_s`` uses
``psf_rgb(eye, defocus_dpt=v − v_s)``; ``v_s = −eye.defocus_dpt(inf, f)``, so for an "ideal"
eye ``v − v_s = 1/d − 1/f`` and a "natural" eye focuses as its accommodation allows
(:meth:`vrr.Eye.defocus_dpt`).

Memory: the peak working memory is estimated from the image and the largest PSF
(:func:`estimate_memory_bytes`) and checked against vrr's one budget (:mod:`vrr.memory`) before
the planes are blurred.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from vrr.checks import at_least, integer, one_of, positive
from vrr.layered.border import (
    EDGE_MODE, EDGE_MODES, approximate_border_px, warn_approximate_border,
)
from vrr.layered.convolve import fft_shape
from vrr.layered.domain import Domain, grow_box, used_planes
from vrr.layered.canvas import Canvas
from vrr.layered.occlusion import (
    PlaneBlur,
    exempt_planes_for,
    occlusion_plane,
    separate_planes_for,
    sum_plane,
)
from vrr.layered.pyramid import DEFAULT_LEVEL_TOLERANCE, choose_level, level_error
from vrr.layered.planes import jnd_step_dpt, plane_vergences, split, vergence_from_depth
from vrr.memory import require
from vrr.optics.eye import Eye
from vrr.pointspread import METHODS, psf_rgb

__all__ = [
    "simulate",
    "composite",
    "planes_for",
    "sharp_vergence_dpt",
    "estimate_memory_bytes",
    "PlaneRecord",
    "COMPOSITING_MODES",
]

COMPOSITING_MODES = ("occlusion", "sum")
#: Below this accumulated coverage the normalisation is skipped (no surface reaches the pixel).
_EPS_COVERAGE = 1e-6
#: warnings from the depth conversion point at simulate()'s caller (planes, _prepare, simulate)
_CALLER_OF_SIMULATE = 4

KernelProvider = Callable[[float], npt.NDArray[np.float64]]
KernelOfPlane = Callable[[int], npt.NDArray[np.float64]]


@dataclass(frozen=True)
class PlaneRecord:
    """What one plane cost (passed to ``on_plane``; benchmarks compare it with the FFT floor)."""

    plane: int  #: index into the plane vergences
    vergence_dpt: float  #: the plane's vergence, D
    window: tuple[int, int]  #: rows, columns of the window convolved
    psf_px: int  #: the PSF's side, pixels
    shared: int  #: coverage arrays convolved (each with the three channel PSFs)
    colour: int  #: colour arrays convolved (each with its channel's PSF)
    seconds: float  #: wall time of the plane's fill, convolution and compositing
    level: int = 0  #: pyramid level the plane was convolved on (:mod:`vrr.layered.pyramid`)
    level_error: float = 0.0  #: the level's error bound (relative, per frequency)


def sharp_vergence_dpt(eye: Eye, focus_distance_m: float) -> float:
    """Vergence that is in focus when ``eye`` tries to focus at ``focus_distance_m``, D."""
    return -eye.defocus_dpt(math.inf, focus_distance_m)


def planes_for(
    eye: Eye, focus_distance_m: float, *, step_dpt: float | str = 0.25, max_dpt: float = 10.0
) -> npt.NDArray[np.float64]:
    """The plane vergences :func:`simulate` uses for this eye and focus, D, ascending."""
    step = _step(step_dpt, eye)
    return plane_vergences(sharp_vergence_dpt(eye, focus_distance_m), step, max_dpt)


def nearest_vergence_dpt(vergences: Sequence[np.ndarray], step_dpt: float) -> float:
    """``max_dpt`` of ``"auto"``: the largest finite vergence present (``step_dpt`` if all is sky)."""
    nearest = max(float(np.max(v)) for v in vergences)
    return nearest if nearest > 0.0 else float(step_dpt)


def _step(step_dpt, eye: Eye) -> float:
    if isinstance(step_dpt, str):
        if step_dpt != "auto":
            raise ValueError(f"step_dpt must be a number > 0 or 'auto', got {step_dpt!r}")
        return jnd_step_dpt(eye.pupil_diameter_mm)
    return positive(step_dpt, "step_dpt")


def _engine_kernels(eye: Eye, pitch_arcmin: float, method: str) -> KernelProvider:
    def kernels(defocus_dpt: float) -> npt.NDArray[np.float64]:
        return np.asarray(
            psf_rgb(eye, defocus_dpt=defocus_dpt, pitch_arcmin=pitch_arcmin, method=method),
            dtype=np.float64,
        )

    return kernels


def simulate(
    rgb: npt.ArrayLike,
    depth_m: npt.ArrayLike,
    eye: Eye,
    *,
    focus_distance_m: float,
    pitch_arcmin: float = 0.5,
    step_dpt: float | str = 0.25,
    max_dpt: float | str = "auto",
    compositing: str = "occlusion",
    method: str = "auto",
    behind: Sequence[tuple[npt.ArrayLike, npt.ArrayLike]] | None = None,
    kernels: KernelProvider | None = None,
    progress: bool | None = None,
    on_plane: Callable[[PlaneRecord], None] | None = None,
    overscan_px: int = 0,
    edge: str = EDGE_MODE,
    level_tolerance: float = DEFAULT_LEVEL_TOLERANCE,
    subapertures: int = 1,
) -> npt.NDArray[np.float32]:
    """What ``eye`` sees of a colour + depth image while focusing at ``focus_distance_m``.

    Parameters
    ----------
    rgb : (H, W, 3) array
        Linear HDR colour of the first visible surface (patient's view: columns to the
        patient's right, rows down), finite.
    depth_m : (H, W) array
        Its z-depth, metres, > 0; ``+inf`` is the sky. NaN is rejected.
    eye : vrr.Eye
        The eye (its viewing pupil, focusing mode, chromatic aberration, Stiles-Crawford).
    focus_distance_m : float
        Distance the eye tries to focus at, m (> 0; ``inf`` for infinity).
    pitch_arcmin : float, default 0.5
        Angular size of a pixel, arcmin (RAYS: 0.5′, the 60 c/deg retinal limit).
    step_dpt : float or "auto", default 0.25
        Spacing of the dioptric planes, D. 0.25 is RAYS's choice for a 2.4 mm pupil;
        ``"auto"`` derives it for the eye's pupil the same way
        (:func:`vrr.layered.planes.jnd_step_dpt`).
    max_dpt : float or "auto", default "auto"
        Nearest vergence represented, D. ``"auto"``: the nearest depth present (in ``depth_m``
        and the ``behind`` layers), so nothing is clamped and planes lie only where the scene
        is. A number (RAYS: 10 D = 0.1 m) clamps nearer pixels to it, with a warning.
    compositing : {"occlusion", "sum"}, default "occlusion"
        ``"sum"`` is the RAYS composite ``Σ PSF_k * layer_k``; ``"occlusion"`` composites the
        blurred planes back to front with their blurred coverage (:mod:`vrr.layered.composite`).
    method : {"auto", "wave", "geometric"}, default "auto"
        PSF method, passed to ``vrr.psf_rgb``.
    behind : list of (rgb, depth_m), optional
        Surfaces behind the first visible one, front to back, as from
        ``vrr.read_layers(path)[1:]``; used by ``"occlusion"`` to reveal the true background
        behind blurred foreground edges (else it is filled by pull-push).
    kernels : callable, optional
        ``kernels(defocus_dpt) -> (3, n, n)`` PSFs replacing ``vrr.psf_rgb`` (for custom or
        analytic PSFs).
    progress : bool, optional
        Progress bar over planes on stderr (default: only on a terminal).
    on_plane : callable, optional
        Called with a :class:`PlaneRecord` after each plane is composited (what it cost).
    overscan_px : int, default 0
        Margin the input holds beyond the frame on every side, px (an EXR rendered with
        ``vrr render --overscan``: ``vrr.read_exr_window(path).overscan_px``); the result is
        cropped to the frame.
    edge : {"clamp", "mirror", "fill", "extrapolate"}
        How the image is extended beyond the input (:mod:`vrr.layered.border`).
    level_tolerance : float, default 0.02
        Largest error bound (relative, per spatial frequency) a plane may take by being
        convolved on a coarser pyramid level (:mod:`vrr.layered.pyramid`); 0 convolves every
        plane at full resolution.
    subapertures : int, default 1
        ``g > 1`` splits the pupil into ``g × g`` cells, composites once per cell with that
        sub-aperture's geometric PSFs (:mod:`vrr.pointspread.subaperture`) and sums them with
        the cells' shares of the light: partial occlusion at a blurred edge then follows where
        in the pupil each ray passes (the cost grows with the number of cells). Needs
        ``method="geometric"``, no ``kernels`` and an eye without chromatic aberration.

    Returns
    -------
    (H − 2 overscan_px, W − 2 overscan_px, 3) float32
        Linear HDR colour of the frame; never NaN.

    Raises
    ------
    ValueError
        For a shape mismatch, a depth that is NaN, zero or negative, a non-positive focus,
        pitch, step or max_dpt, an unknown mode, or an overscan that leaves no frame, naming
        the argument.
    MemoryBudgetError
        When the planned work would not fit in the memory budget (:mod:`vrr.memory`; also a
        ``ValueError``), with sizes.

    Warns
    -----
    ApproximateBorderWarning
        Once, with the width of the frame's border where the blur reaches beyond the input
        (:func:`vrr.layered.border.approximate_border_px`).
    """
    margin = integer(overscan_px, "overscan_px", minimum=0)
    shape = np.shape(rgb)[:2]
    if len(shape) == 2 and 2 * margin >= min(shape):
        raise ValueError(f"overscan_px must leave a frame inside the {shape[1]}x{shape[0]} "
                         f"input, got {overscan_px!r}")
    prepared = _prepare(
        rgb, depth_m, eye, focus_distance_m=focus_distance_m, pitch_arcmin=pitch_arcmin,
        step_dpt=step_dpt, max_dpt=max_dpt, compositing=compositing, method=method,
        behind=behind, kernels=kernels,
    )
    grid = integer(subapertures, "subapertures", minimum=1)
    weights = None
    if grid > 1:
        prepared["kernel_of_plane"], weights = _subaperture_kernels(
            eye, grid, prepared["planes_dpt"], sharp_vergence_dpt(eye, focus_distance_m),
            pitch_arcmin, method, kernels)
    result = composite(**prepared, progress=progress, on_plane=on_plane,
                       level_tolerance=at_least(level_tolerance, "level_tolerance", 0.0),
                       aperture_weights=weights, overscan_px=margin, edge=edge, stacklevel=3)
    return result[margin:result.shape[0] - margin, margin:result.shape[1] - margin]


def _subaperture_kernels(eye: Eye, grid: int, planes, sharp: float, pitch: float, method: str,
                         kernels) -> tuple[Callable[[int], np.ndarray], np.ndarray]:
    """Plane ``j`` -> ``(K, 3, n, n)`` sub-aperture PSFs, and the sub-apertures' weights."""
    from vrr.pointspread import psf
    from vrr.pointspread.subaperture import subaperture_psfs

    if method != "geometric" or kernels is not None or eye.chromatic != "none":
        raise ValueError("subapertures > 1 needs method='geometric', no kernels and an eye "
                         f"with chromatic='none'; got method={method!r}, "
                         f"kernels={'given' if kernels is not None else None}, "
                         f"chromatic={eye.chromatic!r}")
    weights, _ = subaperture_psfs(eye, defocus_dpt=0.0, grid=grid, size_px=1,
                                  pitch_arcmin=pitch)

    def kernel_of_plane(j: int) -> np.ndarray:
        defocus = round(float(planes[j] - sharp), 9)
        n = psf(eye, defocus_dpt=defocus, method="geometric", pitch_arcmin=pitch).shape[-1]
        _, psfs = subaperture_psfs(eye, defocus_dpt=defocus, grid=grid, size_px=n,
                                   pitch_arcmin=pitch)
        return np.repeat(psfs[:, None], 3, axis=1)

    return kernel_of_plane, weights


def _prepare(
    rgb, depth_m, eye, *, focus_distance_m, pitch_arcmin=0.5, step_dpt=0.25, max_dpt="auto",
    compositing="occlusion", method="auto", behind=None, kernels=None,
) -> dict:
    """Validate :func:`simulate`'s arguments and return :func:`composite`'s."""
    image = _image(rgb, "rgb")
    depth = _depth(depth_m, image.shape[:2], "depth_m")
    if not isinstance(eye, Eye):
        raise ValueError(f"eye must be a vrr.Eye (see vrr.load_eye), got {type(eye).__name__}")
    focus = positive(focus_distance_m, "focus_distance_m", allow_inf=True)
    pitch = positive(pitch_arcmin, "pitch_arcmin")
    auto_max = isinstance(max_dpt, str)
    if auto_max and max_dpt != "auto":
        raise ValueError(f"max_dpt must be a number > 0 or 'auto', got {max_dpt!r}")
    max_v = math.inf if auto_max else positive(max_dpt, "max_dpt")
    step = _step(step_dpt, eye)
    one_of(compositing, "compositing", COMPOSITING_MODES)
    one_of(method, "method", METHODS)
    layers = []
    for i, item in enumerate(behind or ()):
        try:
            b_rgb, b_depth = item
        except (TypeError, ValueError):
            raise ValueError(f"behind[{i}] must be an (rgb, depth_m) pair") from None
        b_image = _image(b_rgb, f"behind[{i}] rgb")
        if b_image.shape != image.shape:
            raise ValueError(
                f"behind[{i}] rgb must have the image's shape {image.shape}, got {b_image.shape}"
            )
        b_depth = _depth(b_depth, image.shape[:2], f"behind[{i}] depth_m")
        layers.append((b_image, vergence_from_depth(
            b_depth, max_v, name=f"behind[{i}] depth_m", stacklevel=_CALLER_OF_SIMULATE
        )))
    vergence = vergence_from_depth(depth, max_v, stacklevel=_CALLER_OF_SIMULATE)
    if auto_max:
        max_v = nearest_vergence_dpt([vergence] + [v for _, v in layers], step)

    sharp = sharp_vergence_dpt(eye, focus)
    planes = plane_vergences(sharp, step, max_v)
    provider = kernels if kernels is not None else _engine_kernels(eye, pitch, method)

    def kernel_of_plane(j: int) -> npt.NDArray[np.float64]:
        # rounded so that the same defocus hits the PSF cache from any focus distance
        return provider(round(float(planes[j] - sharp), 9))

    return dict(
        rgb=image, vergence_dpt=vergence, planes_dpt=planes, kernel_of_plane=kernel_of_plane,
        compositing=compositing, behind=layers, exempt_planes=exempt_planes_for(step),
        separate_planes=separate_planes_for(step),
    )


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
    exempt_planes: int = 1,
    overscan_px: int = 0,
    edge: str = EDGE_MODE,
    stacklevel: int = 2,
    level_tolerance: float = DEFAULT_LEVEL_TOLERANCE,
    aperture_weights: Sequence[float] | None = None,
    separate_planes: int = 1,
) -> npt.NDArray[np.float32]:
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
    exempt_planes : int, default 1
        ``m`` of :mod:`vrr.layered.occlusion`: planes ``j+1 … j+m−1`` never block plane ``j``.
    overscan_px, edge
        As for :func:`simulate` (the result is not cropped here).
    stacklevel : int, default 2
        Of the :class:`~vrr.layered.border.ApproximateBorderWarning`, counted from the caller.
    separate_planes : int, default 1
        ``N`` of :mod:`vrr.layered.occlusion`: a plane shows the planes behind its coverage past
        the occluders at least ``N`` planes nearer.

    Returns
    -------
    (H, W, 3) float32
    """
    one_of(compositing, "compositing", COMPOSITING_MODES)
    exempt_planes = integer(exempt_planes, "exempt_planes", minimum=1)
    one_of(edge, "edge", EDGE_MODES)
    overscan_px = integer(overscan_px, "overscan_px", minimum=0)
    occlusion = compositing == "occlusion"
    height, width = vergence_dpt.shape
    lower, t = split(vergence_dpt, planes_dpt)
    layers = [(np.asarray(b_rgb), *split(b_v, planes_dpt), b_v) for b_rgb, b_v in behind] \
        if occlusion else []
    used = used_planes([(lower, t)] + [(lo, tt) for _, lo, tt, _ in layers], planes_dpt.size)
    kernels: dict[int, np.ndarray] = {}
    with _progress(used.size, "vrr simulate: PSFs", progress) as bar:
        for j in used:
            given = kernel_of_plane(int(j))
            kernels[int(j)] = _check_kernel(given, int(j)) if aperture_weights is None else \
                np.stack([_check_kernel(k, int(j)) for k in given])
            bar.update()
    n_max = max(k.shape[-1] for k in kernels.values())
    require(
        estimate_memory_bytes((height, width), n_max, compositing),
        f"simulating a {width}x{height} image with PSFs up to {n_max} px across",
        "use a smaller image, a smaller pupil or a smaller max_dpt",
    )
    whole = kernels if aperture_weights is None else {
        j: np.tensordot(np.asarray(aperture_weights, dtype=np.float64), k, axes=1)
        for j, k in kernels.items()}
    warn_approximate_border(approximate_border_px(whole, lower, t, overscan_px=overscan_px),
                            overscan_px=overscan_px, mode=edge, stacklevel=stacklevel)
    args = (rgb, vergence_dpt, lower, t, layers, planes_dpt, exempt_planes, occlusion,
            level_tolerance, progress, on_plane, separate_planes, edge, overscan_px)
    if aperture_weights is None:
        colour, coverage = _accumulate(kernels, *args)
    else:
        # one composite per sub-aperture with its own PSFs, summed with the apertures' weights
        colour = coverage = 0.0
        for a, weight in enumerate(aperture_weights):
            c, w = _accumulate({j: k[a] for j, k in kernels.items()}, *args)
            colour = colour + weight * c
            coverage = coverage + weight * w if occlusion else None
    result = colour
    if occlusion:
        result = np.where(coverage > _EPS_COVERAGE,
                          result / np.maximum(coverage, _EPS_COVERAGE), result)
    if float(np.min(rgb)) >= 0.0:
        # non-negative light through non-negative PSFs: negatives are FFT round-off
        np.maximum(result, 0.0, out=result)
    return np.ascontiguousarray(np.moveaxis(result, 0, -1), dtype=np.float32)


def _accumulate(kernels, rgb, vergence_dpt, lower, t, layers, planes_dpt, exempt_planes,
                occlusion, level_tolerance, progress, on_plane, separate_planes, edge, overscan):
    """Blur and composite every plane; the frame's colour sum and coverage, channel-first."""
    height, width = vergence_dpt.shape
    blurs = {j: _plane_blur(k, level_tolerance) for j, k in kernels.items()}
    # a plane's light reaches its PSF's radius, plus two coarse pixels on a coarse level (the
    # coarse PSF's rounding and the bilinear interpolation)
    radius = {j: b.kernels.shape[-1] // 2 + (2 * b.scale if b.level else 0) for j, b in blurs.items()}
    domain = Domain.padded(rgb, vergence_dpt, lower, t, layers, planes_dpt, exempt_planes,
                            margin=max(radius.values()),
                            block=max(b.scale for b in blurs.values()), edge=edge,
                            inset=overscan, reach_px=_reach_of_planes(radius, planes_dpt.size))
    channels = max(b.distinct for b in blurs.values())
    # the nearest plane's level first (see vrr.layered.canvas)
    nearest = max(blurs)
    canvas = Canvas(domain.shape, blurs[nearest].level, channels, occlusion, exempt_planes,
                    separate_planes)
    frame = domain.frame
    farthest = min(j for j in kernels if domain.boxes.get(j) is not None)

    with _progress(len(kernels), "vrr simulate: planes", progress) as bar:
        reach = 0  # largest blur radius of the planes nearer than the current one
        for j in range(planes_dpt.size - 1, -1, -1):  # nearest first
            box = domain.boxes.get(j)
            if j not in kernels or box is None:
                canvas.skip()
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
            started = time.perf_counter()
            # later planes read the blocking states only within their radius of the frame
            canvas.refine(blur.level, _grown(frame, max(radius[i] for i in kernels if i <= j)))
            if occlusion:
                counts = occlusion_plane(domain, j, blur, win, canvas, last=j == farthest)
            else:
                counts = sum_plane(domain, j, blur, win, canvas)
            reach = max(reach, radius[j])
            if on_plane is not None:
                on_plane(PlaneRecord(
                    plane=j, vergence_dpt=float(planes_dpt[j]),
                    window=(win[0].stop - win[0].start, win[1].stop - win[1].start),
                    psf_px=int(blur.kernels.shape[-1]), shared=counts[0], colour=counts[1],
                    seconds=time.perf_counter() - started, level=blur.level,
                    level_error=level_error(blur.kernels, blur.level),
                ))
            bar.update()

    canvas.refine(0, frame)
    return canvas.totals((domain.margin, domain.margin + height, domain.margin,
                          domain.margin + width))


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
    return tuple(slice(max(x.start, y.start), min(x.stop, y.stop)) for x, y in zip(a, b))  # type: ignore


def _whole_blocks(win, s: int) -> tuple[slice, slice]:
    """``win`` grown to whole blocks of ``s`` pixels (the domain is a whole number of them)."""
    return tuple(slice(w.start // s * s, -(-w.stop // s) * s) for w in win)  # type: ignore


def _plane_blur(kernel: np.ndarray, tolerance: float) -> PlaneBlur:
    distinct = 1 if np.array_equal(kernel[0], kernel[1]) and np.array_equal(kernel[0], kernel[2]) \
        else 3
    level, _ = choose_level(kernel[:distinct], tolerance)
    return PlaneBlur(kernel[:distinct] if distinct == 1 else kernel, level, distinct)


def estimate_memory_bytes(shape: tuple[int, int], n_max: int, compositing: str) -> int:
    """Rough peak memory (bytes) of :func:`composite` for an image ``shape`` and largest PSF ``n_max``."""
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


def _image(rgb, name: str) -> np.ndarray:
    array = np.asarray(rgb)
    if array.ndim != 3 or array.shape[2] != 3:
        raise ValueError(f"{name} must be an (H, W, 3) image, got shape {array.shape}")
    if array.shape[0] < 1 or array.shape[1] < 1:
        raise ValueError(f"{name} must not be empty, got shape {array.shape}")
    array = array.astype(np.float32, copy=False)
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite (linear HDR colour); it holds NaN or inf")
    return array


def _depth(depth_m, shape, name: str) -> np.ndarray:
    depth = np.asarray(depth_m)
    if depth.shape != shape:
        raise ValueError(f"{name} must have shape {shape} (the image's H, W), got {depth.shape}")
    return depth


def _progress(total: int, desc: str, enabled: bool | None):
    from vrr.progress import progress_bar

    return progress_bar(total, desc, unit="plane", enabled=enabled)
