"""Intraocular scatter on the retinal image: the eye's glare spread as its own wide convolution.

The optical PSFs (:mod:`vrr.pointspread`) hold the image's core. The eye's glare spread
function (:class:`vrr.optics.scatter.GlareSpread`, CIE 146:2002) spans tens of degrees, so it is
applied once to the composited image, on a coarse pyramid level:

1. the image (frame and any render margin, so light from outside the frame scatters in) is
   box-summed by ``s = 2^L`` into coarse pixels of at most :data:`COARSE_PITCH_ARCMIN`
   (:func:`vrr.layered.pyramid.downsample`);
2. the coarse light is convolved (FFT, float64) with the GSF integrated over each coarse pixel
   (:func:`scatter_kernel`): weight ``GSF(θ) · dΩ`` with ``dΩ = (sin θ / θ) dx dy`` (pixels
   are equal angles: an azimuthal-equidistant map about each source), pixels within
   :data:`_NEAR_PX` of the source sampled ``_SUBSAMPLES²`` times (the GSF is steep there);
3. the scattered light is interpolated back bilinearly (:func:`vrr.layered.pyramid.upsample`)
   and each coarse block rescaled to hold exactly its coarse light;
4. the result is ``(1 − f) · image + scattered``, with ``f`` the kernel's sum over the whole
   GSF disk (0.1°–100°), so the light the eye spreads beyond the image leaves it and the
   total is conserved whenever the image holds the disk.

What it leaves out: light scattered to beyond the image does not come back; the scatter is
the same in every colour channel (CIE 146 is photopic, wavelength-independent to first order);
the GSF is the same in every direction and at every retinal position.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import numpy.typing as npt
import scipy.fft as sfft

from vrr.checks import positive
from vrr.layered.pyramid import downsample, upsample
from vrr.optics.scatter import GSF_DOMAIN_DEG, GlareSpread

__all__ = ["scatter_light", "scatter_kernel", "scatter_level", "eye_glare",
           "COARSE_PITCH_ARCMIN"]

#: Coarsest pitch the scatter is convolved at, arcmin: the veil is resolved to about 0.07°.
COARSE_PITCH_ARCMIN = 4.0
#: Pixels within this radius of the source (coarse px) are integrated on a sub-grid.
_NEAR_PX = 16
#: Sub-samples per axis of a near pixel.
_SUBSAMPLES = 8


def scatter_level(pitch_arcmin: float, coarse_pitch_arcmin: float = COARSE_PITCH_ARCMIN) -> int:
    """The block size ``s = 2^L``: the largest with ``s · pitch ≤ coarse_pitch_arcmin`` (≥ 1)."""
    pitch = positive(pitch_arcmin, "pitch_arcmin")
    ratio = positive(coarse_pitch_arcmin, "coarse_pitch_arcmin") / pitch
    return 1 if ratio < 2.0 else 2 ** int(math.floor(math.log2(ratio) + 1e-12))


def _weights(glare: GlareSpread, dy: np.ndarray, dx: np.ndarray,
             pitch_deg: float) -> np.ndarray:
    """``GSF · dΩ`` at offsets (pixel centres), float64."""
    theta = np.hypot(dy, dx) * pitch_deg
    rad = np.radians(theta)
    jacobian = np.where(rad > 0.0, np.sin(rad) / np.where(rad > 0.0, rad, 1.0), 1.0)
    return glare.deg_sr(theta) * jacobian * math.radians(pitch_deg) ** 2


def _quadrant(glare: GlareSpread, pitch_deg: float, ny: int, nx: int) -> np.ndarray:
    """Kernel weights at offsets ``0..ny-1 × 0..nx-1`` (one quadrant; the GSF is radial)."""
    dy, dx = np.meshgrid(np.arange(ny, dtype=np.float64), np.arange(nx, dtype=np.float64),
                         indexing="ij")
    out = _weights(glare, dy, dx, pitch_deg)
    near_y, near_x = min(ny, _NEAR_PX + 1), min(nx, _NEAR_PX + 1)
    sub = (np.arange(_SUBSAMPLES) + 0.5) / _SUBSAMPLES - 0.5
    oy, ox = np.meshgrid(sub, sub, indexing="ij")
    cy = dy[:near_y, :near_x, None, None] + oy
    cx = dx[:near_y, :near_x, None, None] + ox
    out[:near_y, :near_x] = _weights(glare, cy, cx, pitch_deg).mean(axis=(2, 3))
    return out


def _full_sum(quadrant: np.ndarray) -> float:
    """Sum over the whole plane of a radial kernel given by its quadrant (offsets ≥ 0)."""
    return float(4.0 * quadrant[1:, 1:].sum() + 2.0 * quadrant[0, 1:].sum()
                 + 2.0 * quadrant[1:, 0].sum() + quadrant[0, 0])


@lru_cache(maxsize=4)
def _disk(glare: GlareSpread, pitch_arcmin: float) -> tuple[np.ndarray, float]:
    """The quadrant out to the GSF's 100° (float32: 9 MB at 4′) and its sum over the plane in
    float64 (cached per eye and pitch; the key is the frozen GlareSpread and the pitch, all the
    inputs)."""
    pitch_deg = pitch_arcmin / 60.0
    n = int(math.ceil(GSF_DOMAIN_DEG[1] / pitch_deg)) + 1
    quadrant = _quadrant(glare, pitch_deg, n, n)
    total = _full_sum(quadrant)
    quadrant = quadrant.astype(np.float32)
    quadrant.setflags(write=False)
    return quadrant, total


def scatter_kernel(glare: GlareSpread, pitch_arcmin: float,
                   shape: tuple[int, int]) -> tuple[npt.NDArray[np.float64], float]:
    """The GSF on a grid of ``pitch_arcmin`` for an image of ``shape`` (coarse px).

    Returns
    -------
    kernel : (2 h − 1, 2 w − 1) float64
        Share of a pixel's light scattered to each offset (centred; cut to the offsets an
        image of ``shape`` can hold).
    fraction : float
        Its sum over the whole GSF disk (0.1°–100°): the share taken from the core.
    """
    quadrant, fraction = _disk(glare, float(pitch_arcmin))
    h, w = shape
    ny, nx = min(h, quadrant.shape[0]), min(w, quadrant.shape[1])
    q = quadrant[:ny, :nx].astype(np.float64)
    half = np.concatenate([q[:0:-1], q], axis=0)
    kernel = np.concatenate([half[:, :0:-1], half], axis=1)
    return kernel, fraction


@lru_cache(maxsize=8)
def _kernel_spectrum(glare: GlareSpread, pitch_arcmin: float, shape: tuple[int, int]):
    """FFT size and the kernel's spectrum, the kernel wrapped about (0, 0) (a circular
    convolution of size >= 2 h - 1 equals the linear one on the image: the kernel reaches
    at most h - 1 pixels, so nothing wraps back into it)."""
    kernel, _ = scatter_kernel(glare, pitch_arcmin, shape)
    h, w = shape
    size = (sfft.next_fast_len(2 * h - 1, real=True), sfft.next_fast_len(2 * w - 1, real=True))
    ky, kx = kernel.shape[0] // 2, kernel.shape[1] // 2
    wrapped = np.zeros(size)
    wrapped[:ky + 1, :kx + 1] = kernel[ky:, kx:]
    wrapped[size[0] - ky:, :kx + 1] = kernel[:ky, kx:]
    wrapped[:ky + 1, size[1] - kx:] = kernel[ky:, :kx]
    wrapped[size[0] - ky:, size[1] - kx:] = kernel[:ky, :kx]
    spectrum = sfft.rfft2(wrapped, workers=-1)
    spectrum.setflags(write=False)
    return size, spectrum


def scatter_light(image: npt.ArrayLike, glare: GlareSpread, *, pitch_arcmin: float,
                  coarse_pitch_arcmin: float = COARSE_PITCH_ARCMIN) -> npt.NDArray[np.float32]:
    """``image`` seen through the eye's intraocular scatter (module notes).

    Parameters
    ----------
    image : (H, W, 3) array
        Linear retinal image (after the optical PSFs), the render margin included.
    glare : GlareSpread
        The eye's glare spread (``eye.glare_spread``).
    pitch_arcmin : float
        Pixel pitch, arcmin.
    coarse_pitch_arcmin : float, default 4
        Coarsest pitch of the scatter's level (:func:`scatter_level`).

    Returns
    -------
    (H, W, 3) float32
        ``(1 − f) image + GSF * image``; its total equals the input's where the image holds
        the GSF's 100° disk, less the light scattered beyond the image otherwise.
    """
    rgb = np.asarray(image, dtype=np.float32)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"image must be an (H, W, 3) image, got shape {rgb.shape}")
    if not isinstance(glare, GlareSpread):
        raise ValueError(f"glare must be a vrr.optics.GlareSpread, got {type(glare).__name__}")
    s = scatter_level(pitch_arcmin, coarse_pitch_arcmin)
    h, w = rgb.shape[:2]
    stack = np.moveaxis(rgb, -1, 0)
    coarse = (downsample(stack, s) if s > 1 else stack).astype(np.float64) * (s * s)
    hc, wc = coarse.shape[1:]
    size, spectrum = _kernel_spectrum(glare, pitch_arcmin * s, (hc, wc))
    full = sfft.irfft2(sfft.rfft2(coarse, s=size, workers=-1) * spectrum, s=size, workers=-1)
    scattered = np.maximum(full[:, :hc, :wc], 0.0)  # FFT round-off
    if s == 1:
        fine = scattered.astype(np.float32)
    else:
        # bilinear back up, then each coarse block rescaled to hold exactly its coarse light
        fine = upsample((scattered / (s * s)).astype(np.float32), s, (hc * s, wc * s))
        blocks = downsample(fine, s).astype(np.float64) * (s * s)
        ratio = np.divide(scattered, blocks, out=np.zeros_like(blocks), where=blocks > 0.0)
        fine.reshape(3, hc, s, wc, s)[...] *= ratio.astype(np.float32)[:, :, None, :, None]
        fine = fine[:, :h, :w]
    fraction = _disk(glare, float(pitch_arcmin * s))[1]
    out = rgb * np.float32(1.0 - fraction)
    out += np.moveaxis(fine, 0, -1)
    return out


def eye_glare(eye, scatter: bool | None) -> GlareSpread | None:
    """The glare spread to apply for ``eye``: its own unless ``scatter`` is ``False``.

    ``None`` (the default of :func:`vrr.simulate`) applies an eye's scatter when it has one.

    Raises
    ------
    ValueError
        For ``scatter=True`` and an eye that states neither an age nor a straylight value, or a
        ``scatter`` that is not a boolean.
    """
    if scatter is not None and not isinstance(scatter, (bool, np.bool_)):
        raise ValueError(f"scatter must be True, False or None, got {scatter!r}")
    glare = getattr(eye, "glare_spread", None)
    if scatter and glare is None:
        raise ValueError("scatter=True needs an eye with age_years or straylight_log_s (its "
                         "intraocular scatter); this eye states neither")
    return None if scatter is False else glare
