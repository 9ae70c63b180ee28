"""``vrr.simulate``: an RGB-D image and an eye in, what that person sees out.

Pipeline: depth → vergence ``1/Z`` (:mod:`.planes`) → dioptric planes on a lattice anchored at
the sharp vergence → one PSF per plane and channel (``vrr.psf_rgb`` with ``n_wavelengths`` of
:data:`~vrr.layered.level_choice.SET_WAVELENGTHS`, cached by the PSF engine)
→ each plane blurred over its box (:mod:`.domain`, :mod:`.convolve`) → composited back to
front (:mod:`.occlusion`; or the RAYS sum) → normalised by the accumulated coverage.

Defocus sign: a plane at vergence ``v`` seen by an eye whose sharp vergence is ``v_s`` uses
``psf_rgb(eye, defocus_dpt=v − v_s)``; ``v_s = −eye.defocus_dpt(inf, f)``, so for an "ideal"
eye ``v − v_s = 1/d − 1/f`` and a "natural" eye focuses as its accommodation allows
(:meth:`vrr.Eye.defocus_dpt`).

The plane loop itself (blur, composite, normalise) is :func:`vrr.layered.compositing.composite`;
this module turns depth, an eye and a focus into its arguments.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from vrr.checks import at_least, focus_distance, integer, one_of, pixel_pitch, positive
from vrr.layered.border import EDGE_MODE
from vrr.layered.compositing import (
    COMPOSITING_MODES,
    PlaneRecord,
    composite,
)
from vrr.layered.escaped import colour_escaped, near_environment
from vrr.layered.level_choice import SET_WAVELENGTHS, plane_levels
from vrr.layered.occlusion import exempt_planes_for, separate_planes_of, uneven
from vrr.layered.planes import auto_steps_dpt, plane_vergences, vergence_from_depth
from vrr.layered.pyramid import DEFAULT_LEVEL_TOLERANCE, MAX_LEVEL
from vrr.layered.scatter import eye_glare, scatter_light
from vrr.optics.eye import Eye
from vrr.optics.line_of_sight import eye_for_shifted_view
from vrr.pointspread import METHODS, psf_rgb_planes
from vrr.units import ARCMIN_RAD

__all__ = ["simulate", "planes_for", "sharp_vergence_dpt"]

_CALLER_OF_SIMULATE = 4
#: Where vrr's own PSFs are computed (:func:`simulate`'s ``psf_pitch``).
PSF_PITCHES = ("level", "frame")

KernelProvider = Callable[[float], npt.NDArray[np.float64]]


def sharp_vergence_dpt(eye: Eye, focus_distance_m: float) -> float:
    """Vergence that is in focus when ``eye`` tries to focus at ``focus_distance_m``, D."""
    return -eye.defocus_dpt(math.inf, focus_distance_m)


def planes_for(
    eye: Eye, focus_distance_m: float, *, step_dpt: float | str = "auto", max_dpt: float = 10.0
) -> npt.NDArray[np.float64]:
    """The plane vergences :func:`simulate` uses for this eye and focus, D, ascending."""
    step, finest = plane_steps_dpt(step_dpt, eye.pupil_diameter_mm)
    return plane_vergences(sharp_vergence_dpt(eye, focus_distance_m), step, max_dpt,
                           finest_dpt=finest)


def nearest_vergence_dpt(vergences: Sequence[np.ndarray], step_dpt: float) -> float:
    """``max_dpt`` of ``"auto"``: the largest finite vergence present (``step_dpt`` if all is
    sky)."""
    nearest = max(float(np.max(v)) for v in vergences)
    return nearest if nearest > 0.0 else float(step_dpt)


def plane_steps_dpt(step_dpt: float | str, pupil_diameter_mm: float, *,
                    name: str = "step_dpt") -> tuple[float, float | None]:
    """``(step_dpt, finest_dpt)`` of :func:`vrr.layered.planes.plane_vergences` for
    :func:`simulate`'s ``step_dpt``: a number is a uniform lattice (``finest_dpt`` None),
    ``"auto"`` the lattice finer near the focus of :func:`vrr.layered.planes.auto_steps_dpt`.

    Raises
    ------
    ValueError
        For anything but a number > 0 or ``"auto"``, naming ``name``.
    """
    if isinstance(step_dpt, str):
        if step_dpt != "auto":
            raise ValueError(f"{name} must be a number > 0 or 'auto', got {step_dpt!r}")
        return auto_steps_dpt(pupil_diameter_mm)
    return positive(step_dpt, name), None


def simulate(
    rgb: npt.ArrayLike,
    depth_m: npt.ArrayLike,
    eye: Eye,
    *,
    focus_distance_m: float,
    pitch_arcmin: float = 0.5,
    step_dpt: float | str = "auto",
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
    subapertures: int | str = "auto",
    scatter: bool | None = None,
    psf_pitch: str = "level",
    view_shift_arcmin: tuple[float, float] | None = None,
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
        Distance the eye tries to focus at, m (at least
        :data:`vrr.checks.NEAREST_FOCUS_M`; ``inf`` for infinity).
    pitch_arcmin : float, default 0.5
        Angular size of a pixel, arcmin (RAYS: 0.5′, the 60 c/deg retinal limit).
    step_dpt : float or "auto", default "auto"
        Spacing of the dioptric planes, D: a number is a uniform lattice (0.25 is RAYS's
        choice for a 2.4 mm pupil). ``"auto"``: finer next to the focus, where a pixel between
        two planes would blend a sharp PSF with a blurred one: the pupil's just-noticeable
        step (:func:`vrr.layered.planes.jnd_step_dpt`, at most 0.125 D), growing by at most
        half the defocus to 0.25 D from 1 D out (:func:`vrr.layered.planes.plane_vergences`;
        four planes more for most pupils). On the issue-22 report corpus it lifts the minimum
        from 39.06 to 40.34 dB and s2026-006 by 4.3 dB (docs/guide/occlusion-accuracy.md).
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
        behind blurred foreground edges (else it is filled by pull-push). Where a layer found
        nothing behind a surface (infinite depth) and the eye sees no environment (in the
        visible layer) within the blur's reach, it takes that surface's colour, so no
        environment leaks from behind an opaque backdrop (:mod:`vrr.layered.escaped`).
    kernels : callable, optional
        ``kernels(defocus_dpt) -> (3, n, n)`` PSFs replacing ``vrr.psf_rgb`` (for custom or
        analytic PSFs), at the frame's pitch: on a coarse pyramid level they are resampled
        (:func:`vrr.layered.pyramid.coarse_kernels`).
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
    subapertures : int or "auto", default "auto"
        ``g > 1`` splits the pupil into ``g × g`` cells, composites once per cell with that
        cell's geometric PSFs and sums them with the cells' shares of the light: partial
        occlusion at a blurred edge then follows where in the pupil each ray passes (the cost
        grows with the number of cells). With wave PSFs, chromatic aberration or ``kernels``,
        the cells' change at occlusions is added to the full pupil's composite
        (:mod:`vrr.layered.subapertures`). ``"auto"``: ``g = 4`` where a surface is
        partly hidden by a nearer blurred one and its PSF varies across the pupil
        (:func:`vrr.layered.subapertures.auto_grid`), the cells' change computed only on crops
        around those edges, the blurred planes on a coarser pyramid level
        (:mod:`vrr.layered.crops`); else exactly the one-aperture image. On the issue-22 report
        corpus (16384-spp truths, with the other defaults) the minimum is 41.48 dB against one
        aperture's 36.14 and the median 48.23 against 44.06, at 6.8× its warm time; the
        bundled road (emmetrope) takes no cells (same frame, same time), a keratoconic eye on
        the full road costs ~3.9× (docs/guide/occlusion-accuracy.md). ``1`` is the
        one-aperture composite.
    scatter : bool, optional
        The eye's intraocular scatter (CIE 146 glare spread, :mod:`vrr.layered.scatter`) over
        the composited frame and the input's margin (light from outside the frame scatters
        into it). Default: on for an eye that states ``age_years``
        or ``straylight_log_s``; ``False`` turns it off.
    psf_pitch : {"level", "frame"}, default "level"
        ``"level"``: each plane's pyramid level is chosen first
        (:func:`vrr.layered.level_choice.plane_level`) and vrr's PSFs are computed at that
        level's pitch (``pitch_arcmin × 2**level``) and convolved as they are. ``"frame"``:
        every PSF at the frame's pitch, the level chosen from its MTF and the PSF resampled
        onto it (the way before; kept for comparison, ``vrr bench simulate``).
    view_shift_arcmin : (right, down), optional
        The input was rendered with its view shifted this far (arcmin; ``vrr.render_scene
        (view_shift_arcmin=)``, an EXR's ``vrr.view_shift_arcmin`` attribute): the eye's PSFs
        are moved back by it, so the image lands where the eye puts it
        (:func:`vrr.optics.line_of_sight.eye_for_shifted_view`). Rendering with the eye's
        line of sight (``vrr.line_of_sight_arcmin(eye)``) leaves its PSFs centred and makes
        the sub-pixel part of the shift exact (the renderer's, not a kernel's): on corpus
        seed 31 it lifts s31-002 (``lasik-night`` at 3.8 mm, 0.45 px over sharp text) from
        37.16 to 40.58 dB, but moves the other scenes by −0.92 to +0.53 dB there, by
        −2.26 to +0.28 dB on the report seed and by −4.28 to +0.36 dB on seed 47
        (docs/guide/occlusion-accuracy.md, "Rendering along the eye's line of sight"), so it
        is opt-in.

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
    if view_shift_arcmin is not None:
        eye = eye_for_shifted_view(eye, view_shift_arcmin)
    shape = np.shape(rgb)[:2]
    if len(shape) == 2 and 2 * margin >= min(shape):
        raise ValueError(f"overscan_px must leave a frame inside the {shape[1]}x{shape[0]} "
                         f"input, got {overscan_px!r}")
    arguments = dict(focus_distance_m=focus_distance_m, pitch_arcmin=pitch_arcmin,
                     max_dpt=max_dpt, compositing=compositing, method=method, behind=behind,
                     kernels=kernels, psf_pitch=psf_pitch)
    prepared = _prepare(rgb, depth_m, eye, step_dpt=step_dpt, **arguments)
    # "auto" sub-apertures' occlusion correction on the uniform lattice of the coarse step: its
    # crops and cells as with that step, the finer planes' blend the full pupil's (on the finer
    # lattice too it cost a report scene 0.16 dB, docs/guide/occlusion-accuracy.md)
    uniform = prepared
    if subapertures == "auto" and uneven(prepared["planes_dpt"]):
        with warnings.catch_warnings():  # (any clamping was warned of above)
            warnings.simplefilter("ignore")
            uniform = _prepare(rgb, depth_m, eye, step_dpt=plane_steps_dpt(
                step_dpt, eye.pupil_diameter_mm)[0], **arguments)
    glare = eye_glare(eye, scatter)
    grid, crops = _grid(subapertures, eye, uniform, focus_distance_m, pitch_arcmin)
    options = dict(progress=progress, on_plane=on_plane,
                   level_tolerance=at_least(level_tolerance, "level_tolerance", 0.0),
                   overscan_px=margin, edge=edge, stacklevel=3)
    if grid > 1:
        from vrr.layered.subapertures import AUTO_LEVEL, composite_subapertures

        base = prepared if crops is None else uniform
        sharp, planes = sharp_vergence_dpt(eye, focus_distance_m), base["planes_dpt"]
        geometric = method == "geometric" and kernels is None and eye.chromatic == "none"
        result = composite_subapertures(
            composite, base, eye, grid, lambda j: plane_defocus_dpt(planes, sharp, j),
            pitch_arcmin, geometric=geometric, crops=crops,
            level=0 if crops is None else AUTO_LEVEL,
            full=None if base is prepared else composite(**prepared, **options), **options)
    else:
        result = composite(**prepared, **options)
    if glare is not None:
        # the composite holds the frame; the margin's own light (as rendered: its optical blur
        # is far below the scatter's 4') scatters into it
        for edge in (slice(0, margin), slice(-margin, None)) if margin else ():
            result[edge] = np.asarray(rgb, dtype=np.float32)[edge]
            result[:, edge] = np.asarray(rgb, dtype=np.float32)[:, edge]
        return scatter_light(result, glare, pitch_arcmin=pitch_arcmin, margin_px=margin)
    return result[margin:result.shape[0] - margin, margin:result.shape[1] - margin]


def plane_defocus_dpt(planes_dpt: npt.ArrayLike, sharp_dpt: float, j: int) -> float:
    """Plane ``j``'s defocus, D: its vergence less the sharp one, rounded to 1e-9 D so that the
    same defocus hits the PSF cache from any focus distance."""
    return round(float(np.asarray(planes_dpt)[j] - sharp_dpt), 9)


def _grid(subapertures, eye: Eye, prepared: dict, focus_distance_m: float,
          pitch_arcmin: float) -> tuple[int, list | None]:
    """Cells per pupil side and where their correction is computed: ``subapertures`` itself
    over the whole frame (None), or for ``"auto"`` ``AUTO_GRID`` on the crops of
    :func:`~vrr.layered.subapertures.auto_crops` (1 where there are none, and for the RAYS
    sum, which has nothing to occlude)."""
    if isinstance(subapertures, str):
        if subapertures != "auto":
            raise ValueError(f"subapertures must be an integer >= 1 or 'auto', got "
                             f"{subapertures!r}")
        if prepared["compositing"] != "occlusion":
            return 1, None
        from vrr.layered.subapertures import AUTO_GRID, auto_crops

        crops = auto_crops(eye, prepared, sharp_vergence_dpt(eye, focus_distance_m),
                           pitch_arcmin=pitch_arcmin)
        return (AUTO_GRID, crops) if crops else (1, None)
    return integer(subapertures, "subapertures", minimum=1), None


def _prepare(
    rgb, depth_m, eye, *, focus_distance_m, pitch_arcmin=0.5, step_dpt="auto", max_dpt="auto",
    compositing="occlusion", method="auto", behind=None, kernels=None, psf_pitch="level",
) -> dict:
    """Validate :func:`simulate`'s arguments and return :func:`composite`'s."""
    image = _image(rgb, "rgb")
    depth = _depth(depth_m, image.shape[:2], "depth_m")
    if not isinstance(eye, Eye):
        raise ValueError(f"eye must be a vrr.Eye (see vrr.load_eye), got {type(eye).__name__}")
    focus = focus_distance(focus_distance_m, "focus_distance_m")
    pitch = pixel_pitch(pitch_arcmin, "pitch_arcmin")
    auto_max = isinstance(max_dpt, str)
    if auto_max and max_dpt != "auto":
        raise ValueError(f"max_dpt must be a number > 0 or 'auto', got {max_dpt!r}")
    max_v = math.inf if auto_max else positive(max_dpt, "max_dpt")
    step, finest = plane_steps_dpt(step_dpt, eye.pupil_diameter_mm)
    one_of(compositing, "compositing", COMPOSITING_MODES)
    one_of(method, "method", METHODS)
    one_of(psf_pitch, "psf_pitch", PSF_PITCHES)
    layers = []
    over_rgb, over_depth = image, depth  # the layer in front of the next behind layer
    near_sky = None  # where escaped peeled pixels keep the environment (once, with layers)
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
        if i == 0:
            near_sky = near_environment(depth, _blur_reach_px(eye, focus, depth, pitch))
        b_image = colour_escaped(over_rgb, over_depth, b_image, b_depth, near_sky)
        over_rgb, over_depth = b_image, b_depth
        layers.append((b_image, vergence_from_depth(
            b_depth, max_v, name=f"behind[{i}] depth_m", stacklevel=_CALLER_OF_SIMULATE
        )))
    vergence = vergence_from_depth(depth, max_v, stacklevel=_CALLER_OF_SIMULATE)
    if auto_max:
        max_v = nearest_vergence_dpt([vergence] + [v for _, v in layers], step)

    sharp = sharp_vergence_dpt(eye, focus)
    planes = plane_vergences(sharp, step, max_v, finest_dpt=finest)

    def defocus_of(j: int) -> float:
        return plane_defocus_dpt(planes, sharp, j)

    def kernels_of_planes(js, done, *, levels=None) -> list[npt.NDArray[np.float64]]:
        # vrr's engine computes the planes' sets over worker threads (a caller's own kernels
        # are called one at a time: they need not be thread-safe); plane js[i]'s PSFs are
        # integrated at the pitch of its pyramid level levels[i] (pitch × 2**level)
        levels = [0] * len(js) if levels is None else list(levels)
        if len(levels) != len(js):
            raise ValueError(f"levels must give one pyramid level per plane ({len(js)}), "
                             f"got {len(levels)}")
        levels = [integer(level, "levels[i]", minimum=0, maximum=MAX_LEVEL) for level in levels]
        out: list = [None] * len(js)
        for level in sorted(set(levels)):
            at = [i for i, lv in enumerate(levels) if lv == level]
            sets = psf_rgb_planes(eye, [defocus_of(js[i]) for i in at],
                                  pitch_arcmin=pitch * 2**level, method=method,
                                  n_wavelengths=SET_WAVELENGTHS, on_done=lambda _: done())
            for i, k in zip(at, sets, strict=True):
                out[i] = k
        return out

    def levels_of_planes(js, tolerance: float) -> list[tuple[int, float]]:
        # chosen from the PSF of each set's sharpest wavelength at the frame's pitch
        # (vrr.layered.level_choice), before the sets are asked for at the levels' pitches
        return plane_levels(eye, [defocus_of(j) for j in js], pitch_arcmin=pitch,
                            tolerance=tolerance, method=method)

    def kernel_of_plane(j: int, level: int = 0) -> npt.NDArray[np.float64]:
        if kernels is not None:
            if level != 0:
                raise ValueError(f"a caller's own kernels= are at the frame's pitch (level 0), "
                                 f"got level {level!r}")
            return kernels(defocus_of(j))
        return kernels_of_planes([j], lambda: None, levels=[level])[0]

    return dict(
        rgb=image, vergence_dpt=vergence, planes_dpt=planes, kernel_of_plane=kernel_of_plane,
        kernels_of_planes=None if kernels is not None else kernels_of_planes,
        levels_of_planes=levels_of_planes if kernels is None and psf_pitch == "level" else None,
        compositing=compositing, behind=layers,
        exempt_planes=exempt_planes_for(step, planes, sharp),
        separate_planes=separate_planes_of(planes, sharp, pupil_diameter_mm=eye.pupil_diameter_mm,
                                           pitch_arcmin=pitch, step_dpt=step),
    )

def _blur_reach_px(eye: Eye, focus_m: float, depth: np.ndarray, pitch_arcmin: float) -> float:
    """How far this frame's largest blur reaches, px: the eye's largest wavefront slope at the
    nearest depth's defocus or at infinity's, plus the ray deposit's reach."""
    from vrr.pointspread.geometric import DEPOSIT_REACH_PX
    from vrr.pointspread.polynomial import tensor_polynomial

    finite = depth[np.isfinite(depth)]
    extremes = (math.inf,) if not finite.size else (float(finite.min()), math.inf)
    slope = max(tensor_polynomial(eye.wavefront_at(eye.defocus_dpt(d, focus_m))).max_slope_rad()
                for d in extremes)
    return slope / (pitch_arcmin * ARCMIN_RAD) + DEPOSIT_REACH_PX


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
