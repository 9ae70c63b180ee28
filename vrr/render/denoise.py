"""Opt-in denoising of a pinhole render's colour with Intel Open Image Denoise (``pyoidn``).

For figures only: :func:`vrr.render.render_scene` (``denoise=True``, ``vrr render --denoise``)
denoises the colour of a pinhole render, never its depth, a render through the ray-traced eye
(a truth) or anything measured, and only when asked. OIDN's ``RT`` filter (HDR) is given the
colour and two auxiliary images rendered with Mitsuba's ``aov`` integrator at
:data:`AOV_SPP` samples per pixel with the colour's sensor (so their edges are antialiased as
the colour's are): the first surface's albedo and its shading normal. The EXR header records
it (``vrr.denoised``); the noise estimate (``vrr.noise_psnr_db``) stays that of the render
before denoising, since a denoised image's halves are no longer independent estimates.

``pyoidn`` is an optional dependency (``pip install 'vrr[denoise]'``): the pyoidn wheels bundle
the OIDN 2.x libraries for Linux x86-64, Python 3.8+.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["denoise_colour", "render_aovs", "oidn_version", "denoise_note", "AOV_SPP"]

#: Samples per pixel of the albedo and normal images the denoiser is guided by.
AOV_SPP = 16


def _pyoidn():
    try:
        import pyoidn
    except ImportError:
        raise ValueError("denoising needs Intel Open Image Denoise's Python package: "
                         "pip install 'vrr[denoise]' (or pip install pyoidn)") from None
    return pyoidn


def oidn_version() -> str:
    """The installed ``pyoidn``'s version (raises ``ValueError`` if it is not installed)."""
    from importlib.metadata import version

    _pyoidn()
    return version("pyoidn")


def denoise_note(denoise: bool, *, through_eye: bool, layers: int) -> str | None:
    """The ``vrr.denoised`` note of a render asked to be denoised, or ``None``.

    Raises
    ------
    ValueError
        For a ``denoise`` that is not a boolean, a render through the ray-traced eye (a truth),
        more than one layer, or ``pyoidn`` not installed (checked before anything renders).
    """
    if not isinstance(denoise, (bool, np.bool_)):
        raise ValueError(f"denoise must be True or False, got {denoise!r}")
    if not denoise:
        return None
    if through_eye:
        raise ValueError("denoise is for figures: a render through the ray-traced eye is a "
                         "truth and is never denoised; drop denoise or the eye")
    if layers > 1:
        raise ValueError("denoise takes one layer (the first surface's colour); use layers=1")
    return (f"Intel Open Image Denoise (pyoidn {oidn_version()}), colour only, RT filter, HDR, "
            f"albedo and normal AOVs at {AOV_SPP} spp")


def render_aovs(scene, sensor, seed: int = 0) -> tuple[npt.NDArray[np.float32],
                                                          npt.NDArray[np.float32]]:
    """Albedo and shading normal (world frame) of the first surface, ``(H, W, 3)`` each."""
    import mitsuba as mi

    integrator = mi.load_dict({"type": "aov", "aovs": "albedo:albedo,nn:sh_normal"})
    image = np.array(mi.render(scene, sensor=sensor, integrator=integrator, spp=AOV_SPP,
                               seed=seed), dtype=np.float32)
    return image[..., 0:3], image[..., 3:6]


def denoise_colour(rgb: npt.ArrayLike, albedo: npt.ArrayLike, normal: npt.ArrayLike
                   ) -> npt.NDArray[np.float32]:
    """OIDN's HDR ``RT`` filter on linear ``rgb`` guided by ``albedo`` and ``normal``.

    Parameters
    ----------
    rgb : array_like, (H, W, 3)
        Linear colour, >= 0 (radiance; HDR).
    albedo, normal : array_like, (H, W, 3)
        Albedo in [0, 1] and unit normals (:func:`render_aovs`).

    Returns
    -------
    ndarray, float32, (H, W, 3)

    Raises
    ------
    ValueError
        If ``pyoidn`` is not installed, the shapes differ, an input holds NaN or inf, or the
        colour is negative.
    """
    pyoidn = _pyoidn()
    images = [np.ascontiguousarray(a, dtype=np.float32) for a in (rgb, albedo, normal)]
    if any(a.shape != images[0].shape for a in images) or images[0].ndim != 3:
        raise ValueError(f"rgb, albedo and normal must be (H, W, 3) of one shape, got "
                         f"{[a.shape for a in images]}")
    if not all(np.all(np.isfinite(a)) for a in images):
        raise ValueError("rgb, albedo and normal must be finite to denoise")
    if np.any(images[0] < 0.0):
        raise ValueError("rgb must be >= 0 to denoise (OIDN's HDR filter)")
    return np.asarray(pyoidn.denoise(*images, hdr=True), dtype=np.float32)
