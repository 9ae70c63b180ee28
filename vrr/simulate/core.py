"""``vrr.simulate``: an RGB-D image and an eye in, what that person sees out.

Pipeline: depth → vergence ``1/Z`` (:mod:`.stratify`) → dioptric planes on a lattice anchored at
the sharp vergence → one PSF per plane and channel (``vrr.psf_rgb``, cached by the PSF engine)
→ blur each plane over its bounding box (:mod:`.convolve`) → composite (:mod:`.composite`).

Defocus sign: a plane at vergence ``v`` seen by an eye whose sharp vergence is ``v_s`` uses
``psf_rgb(eye, defocus_dpt=v − v_s)``; ``v_s = −eye.defocus_dpt(inf, f)``, so for an "ideal"
eye ``v − v_s = 1/d − 1/f`` and a "natural" eye focuses as its accommodation allows
(:meth:`vrr.Eye.defocus_dpt`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from vrr.checks import positive
from vrr.optics.eye import Eye
from vrr.simulate.composite import COMPOSITING_MODES, composite, exempt_planes_for
from vrr.simulate.stratify import jnd_step_dpt, plane_vergences, vergence_from_depth

__all__ = ["simulate", "prepare", "sharp_vergence_dpt", "planes_for", "METHODS"]

METHODS = ("auto", "wave", "geometric")

#: warnings from the depth conversion point at simulate()'s caller (stratify, prepare, simulate)
_CALLER_OF_SIMULATE = 4

KernelProvider = Callable[[float], npt.NDArray[np.float64]]


def _focus(value) -> float:
    if isinstance(value, (str, bytes, bool)):
        raise ValueError(f"focus_distance_m must be a number > 0 (inf allowed), got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"focus_distance_m must be a number > 0 (inf allowed), got {value!r}") from None
    if not number > 0.0:
        raise ValueError(f"focus_distance_m must be > 0 metres (inf for infinity), got {value!r}")
    return number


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


def sharp_vergence_dpt(eye: Eye, focus_distance_m: float) -> float:
    """Vergence that is in focus when ``eye`` tries to focus at ``focus_distance_m``, D."""
    return -eye.defocus_dpt(math.inf, focus_distance_m)


def planes_for(
    eye: Eye, focus_distance_m: float, *, step_dpt: float | str = 0.25, max_dpt: float = 10.0
) -> npt.NDArray[np.float64]:
    """The plane vergences :func:`simulate` uses for this eye and focus, D, ascending."""
    step = _step(step_dpt, eye)
    return plane_vergences(sharp_vergence_dpt(eye, focus_distance_m), step, max_dpt)


def _step(step_dpt, eye: Eye) -> float:
    if isinstance(step_dpt, str):
        if step_dpt != "auto":
            raise ValueError(f"step_dpt must be a number > 0 or 'auto', got {step_dpt!r}")
        return jnd_step_dpt(eye.pupil_diameter_mm)
    return positive(step_dpt, "step_dpt")


def _engine_kernels(eye: Eye, pitch_arcmin: float, method: str) -> KernelProvider:
    def kernels(defocus_dpt: float) -> npt.NDArray[np.float64]:
        from vrr.optics.psf import psf_rgb  # the PSF engine (imported on first use)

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
    max_dpt: float = 10.0,
    compositing: str = "occlusion",
    method: str = "auto",
    behind: Sequence[tuple[npt.ArrayLike, npt.ArrayLike]] | None = None,
    kernels: KernelProvider | None = None,
    progress: bool | None = None,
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
        (:func:`vrr.simulate.stratify.jnd_step_dpt`).
    max_dpt : float, default 10
        Nearest vergence represented, D (RAYS: 10 D = 0.1 m). Nearer pixels are clamped to it,
        with a warning.
    compositing : {"occlusion", "sum"}, default "occlusion"
        ``"sum"`` is the RAYS composite ``Σ PSF_k * layer_k``; ``"occlusion"`` composites the
        blurred planes back to front with their blurred coverage (:mod:`vrr.simulate.composite`).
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

    Returns
    -------
    (H, W, 3) float32
        Linear HDR colour, same shape as ``rgb``; never NaN.

    Raises
    ------
    ValueError
        For a shape mismatch, a depth that is NaN, zero or negative, a non-positive focus,
        pitch, step or max_dpt, or an unknown mode, naming the argument.
    MemoryError
        When the planned work would not fit in the available memory (with sizes).
    """
    prepared = prepare(
        rgb, depth_m, eye, focus_distance_m=focus_distance_m, pitch_arcmin=pitch_arcmin,
        step_dpt=step_dpt, max_dpt=max_dpt, compositing=compositing, method=method,
        behind=behind, kernels=kernels,
    )
    return composite(**prepared, progress=progress)


def prepare(
    rgb, depth_m, eye, *, focus_distance_m, pitch_arcmin=0.5, step_dpt=0.25, max_dpt=10.0,
    compositing="occlusion", method="auto", behind=None, kernels=None,
) -> dict:
    """Validate :func:`simulate`'s arguments and return :func:`.composite.composite`'s."""
    image = _image(rgb, "rgb")
    depth = _depth(depth_m, image.shape[:2], "depth_m")
    if not isinstance(eye, Eye):
        raise ValueError(f"eye must be a vrr.Eye (see vrr.load_eye), got {type(eye).__name__}")
    focus = _focus(focus_distance_m)
    pitch = positive(pitch_arcmin, "pitch_arcmin")
    max_v = positive(max_dpt, "max_dpt")
    step = _step(step_dpt, eye)
    if compositing not in COMPOSITING_MODES:
        raise ValueError(f"compositing must be one of {COMPOSITING_MODES}, got {compositing!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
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

    sharp = sharp_vergence_dpt(eye, focus)
    planes = plane_vergences(sharp, step, max_v)
    provider = kernels if kernels is not None else _engine_kernels(eye, pitch, method)

    def kernel_of_plane(j: int) -> npt.NDArray[np.float64]:
        # rounded so that the same defocus hits the PSF cache from any focus distance
        return provider(round(float(planes[j] - sharp), 9))

    return dict(
        rgb=image, vergence_dpt=vergence, planes_dpt=planes, kernel_of_plane=kernel_of_plane,
        compositing=compositing, behind=layers, exempt_planes=exempt_planes_for(step),
    )
