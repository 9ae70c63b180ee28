"""Intraocular scatter on the retinal image: the eye's glare spread as its own wide convolution.

The optical PSFs (:mod:`vrr.pointspread`) hold the image's core. The eye's glare spread
function (:class:`vrr.optics.scatter.GlareSpread`, CIE 146:2002) spans tens of degrees, so it is
applied once to the composited image, on two coarse pyramid levels:

1. the image (frame and any render margin, so light from outside the frame scatters in) is
   box-summed by ``s = 2^L`` into coarse pixels of at most :data:`COARSE_PITCH_ARCMIN`
   (:func:`vrr.layered.pyramid.downsample`), and that level again by :data:`WIDE_FACTOR` into
   the wide level (16′ for a 4′ coarse level);
2. the GSF is split in two by a smooth ramp in angle, ``GSF = (1 − w) GSF + w GSF`` with ``w``
   rising from 0 at :data:`SPLIT_WIDE_PX` ``[0]`` wide pixels to 1 at ``[1]`` (about 1° to
   3°, :func:`split_weight`): the near part is convolved on the coarse level, where it reaches
   only ``SPLIT_WIDE_PX[1] · WIDE_FACTOR`` pixels (so its FFT covers the image plus that
   reach, not twice the image), the wide part (out to the GSF's 100°) on the wide level. Each
   part's kernel is the GSF integrated over each of its pixels (:func:`scatter_kernel`):
   weight ``GSF(θ) · dΩ`` with ``dΩ = (sin θ / θ) dx dy`` (pixels are equal angles: an
   azimuthal-equidistant map about each source), pixels within :data:`_NEAR_PX` of the source
   sampled ``_SUBSAMPLES²`` times (the GSF and the ramp are steep there). FFTs in float64: the
   veil 10° from a lamp is ~1e-7 of the lamp's light, at float32's round-off;
3. the wide part comes back to the coarse level and the sum to the image's pitch bilinearly
   (:func:`vrr.layered.pyramid.upsample`). Bilinear interpolation at the pyramid's phases gives
   each coarse pixel weights that sum to ``s²`` (held edges included), so the return conserves
   the scattered light; only light scattered into the zero padding that rounds the image up
   to whole blocks (outside the image) leaves;
4. the result is ``(1 − f) · image + scattered``, with ``f`` the two kernels' sum over the
   whole GSF disk (0.1°–100°), so the light the eye spreads beyond the image leaves it and the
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

from vrr.checks import integer, positive
from vrr.layered.pyramid import downsample, upsample
from vrr.optics.scatter import GSF_DOMAIN_DEG, GlareSpread

__all__ = ["scatter_light", "scatter_kernel", "scatter_level", "split_weight", "eye_glare",
           "COARSE_PITCH_ARCMIN", "WIDE_FACTOR", "SPLIT_WIDE_PX"]

#: Coarsest pitch the scatter's near part is convolved at, arcmin: resolves the veil to 0.07°.
COARSE_PITCH_ARCMIN = 4.0
#: The wide part's level is this many times coarser than the near part's (16′ for 4′).
WIDE_FACTOR = 4
#: The split ramp (:func:`split_weight`) runs between these radii, in wide-level pixels. From 4:
#: bilinear interpolation of ``θ⁻²`` between samples ``h`` apart errs by ``≤ 3 (h/θ)²/4``, under
#: 5 % where the wide part starts and 0.5 % where it has taken over; the near part's reach
#: (12 wide = 48 coarse pixels) sets the near FFT's size.
SPLIT_WIDE_PX = (4.0, 12.0)
#: Pixels within this radius of the source (in the kernel's pixels) are integrated on a sub-grid.
_NEAR_PX = 16
#: Sub-samples per axis of a near pixel.
_SUBSAMPLES = 8
#: The parts of the GSF a kernel holds.
_PARTS = ("whole", "near", "wide")


def scatter_level(pitch_arcmin: float, coarse_pitch_arcmin: float = COARSE_PITCH_ARCMIN) -> int:
    """The block size ``s = 2^L``: the largest with ``s · pitch ≤ coarse_pitch_arcmin`` (≥ 1)."""
    pitch = positive(pitch_arcmin, "pitch_arcmin")
    ratio = positive(coarse_pitch_arcmin, "coarse_pitch_arcmin") / pitch
    return 1 if ratio < 2.0 else 2 ** int(math.floor(math.log2(ratio) + 1e-12))


def split_weight(theta_deg: npt.ArrayLike, wide_pitch_deg: float) -> npt.NDArray[np.float64]:
    """The wide part's share ``w(θ)`` of the GSF: 0 inside ``SPLIT_WIDE_PX[0]`` wide pixels,
    1 beyond ``SPLIT_WIDE_PX[1]``, a C¹ smoothstep in ``θ`` between (the near part is
    ``1 − w``, so the two sum to the GSF at every angle)."""
    lo, hi = (r * wide_pitch_deg for r in SPLIT_WIDE_PX)
    t = np.clip((np.asarray(theta_deg, dtype=np.float64) - lo) / (hi - lo), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _weights(glare: GlareSpread, dy: np.ndarray, dx: np.ndarray, pitch_deg: float,
             part: str) -> np.ndarray:
    """``GSF · dΩ`` (times the part's share) at offsets (pixel centres), float64."""
    theta = np.hypot(dy, dx) * pitch_deg
    rad = np.radians(theta)
    jacobian = np.where(rad > 0.0, np.sin(rad) / np.where(rad > 0.0, rad, 1.0), 1.0)
    out = glare.deg_sr(theta) * jacobian * math.radians(pitch_deg) ** 2
    if part == "near":
        out *= 1.0 - split_weight(theta, pitch_deg * WIDE_FACTOR)
    elif part == "wide":
        out *= split_weight(theta, pitch_deg)
    return out


def _quadrant(glare: GlareSpread, pitch_deg: float, n: int, part: str) -> np.ndarray:
    """Kernel weights at offsets ``0..n-1 × 0..n-1`` (one quadrant; the GSF is radial)."""
    dy, dx = np.meshgrid(np.arange(n, dtype=np.float64), np.arange(n, dtype=np.float64),
                         indexing="ij")
    out = _weights(glare, dy, dx, pitch_deg, part)
    near = min(n, _NEAR_PX + 1)
    sub = (np.arange(_SUBSAMPLES) + 0.5) / _SUBSAMPLES - 0.5
    oy, ox = np.meshgrid(sub, sub, indexing="ij")
    cy = dy[:near, :near, None, None] + oy
    cx = dx[:near, :near, None, None] + ox
    out[:near, :near] = _weights(glare, cy, cx, pitch_deg, part).mean(axis=(2, 3))
    return out


def _full_sum(quadrant: np.ndarray) -> float:
    """Sum over the whole plane of a radial kernel given by its quadrant (offsets ≥ 0)."""
    return float(4.0 * quadrant[1:, 1:].sum() + 2.0 * quadrant[0, 1:].sum()
                 + 2.0 * quadrant[1:, 0].sum() + quadrant[0, 0])


def _reach_px(pitch_arcmin: float, part: str) -> int:
    """Largest offset (px) at which the part's kernel is not zero."""
    if part == "near":
        return int(math.ceil(SPLIT_WIDE_PX[1] * WIDE_FACTOR))
    return int(math.ceil(GSF_DOMAIN_DEG[1] * 60.0 / pitch_arcmin))


@lru_cache(maxsize=8)
def _disk(glare: GlareSpread, pitch_arcmin: float, part: str) -> tuple[np.ndarray, float]:
    """The part's quadrant out to its reach (float32: 9 MB for the whole GSF at 4′) and its sum
    over the plane in float64 (cached; the key is the frozen GlareSpread, the pitch and the
    part: all the inputs)."""
    quadrant = _quadrant(glare, pitch_arcmin / 60.0, _reach_px(pitch_arcmin, part) + 1, part)
    total = _full_sum(quadrant)
    quadrant = quadrant.astype(np.float32)
    quadrant.setflags(write=False)
    return quadrant, total


def scatter_kernel(glare: GlareSpread, pitch_arcmin: float, shape: tuple[int, int], *,
                   part: str = "whole") -> tuple[npt.NDArray[np.float64], float]:
    """The GSF (or its near or wide part, :func:`split_weight`) on a grid of ``pitch_arcmin``
    for an image of ``shape`` (px).

    Returns
    -------
    kernel : (2 ny − 1, 2 nx − 1) float64
        Share of a pixel's light scattered to each offset (centred; cut to the offsets an
        image of ``shape`` can hold and to the part's reach).
    fraction : float
        Its sum over the whole GSF disk (0.1°–100°): the share taken from the core.
    """
    if part not in _PARTS:
        raise ValueError(f"part must be one of {_PARTS}, got {part!r}")
    quadrant, fraction = _disk(glare, float(pitch_arcmin), part)
    h, w = shape
    ny, nx = min(h, quadrant.shape[0]), min(w, quadrant.shape[1])
    q = quadrant[:ny, :nx].astype(np.float64)
    half = np.concatenate([q[:0:-1], q], axis=0)
    kernel = np.concatenate([half[:, :0:-1], half], axis=1)
    return kernel, fraction


@lru_cache(maxsize=8)
def _kernel_spectrum(glare: GlareSpread, pitch_arcmin: float, shape: tuple[int, int],
                     part: str):
    """FFT size and the kernel's spectrum, the kernel wrapped about (0, 0). A circular
    convolution of size ``N ≥ h + r`` equals the linear one on the image for a kernel that
    reaches ``r ≤ h − 1`` pixels: an output pixel's wrapped offsets ``i − j ± N`` all lie beyond
    ``r``. The near part's small reach is what keeps its FFT near the image's size."""
    kernel, _ = scatter_kernel(glare, pitch_arcmin, shape, part=part)
    ky, kx = kernel.shape[0] // 2, kernel.shape[1] // 2
    size = (sfft.next_fast_len(shape[0] + ky, real=True),
            sfft.next_fast_len(shape[1] + kx, real=True))
    wrapped = np.zeros(size)
    wrapped[:ky + 1, :kx + 1] = kernel[ky:, kx:]
    wrapped[size[0] - ky:, :kx + 1] = kernel[:ky, kx:]
    wrapped[:ky + 1, size[1] - kx:] = kernel[ky:, :kx]
    wrapped[size[0] - ky:, size[1] - kx:] = kernel[:ky, :kx]
    spectrum = sfft.rfft2(wrapped)
    spectrum.setflags(write=False)
    return size, spectrum


def _convolve(stack: np.ndarray, glare: GlareSpread, pitch_arcmin: float,
              part: str) -> np.ndarray:
    """``(m, h, w)`` light convolved with the part's kernel, float64, ≥ 0 (FFT round-off)."""
    h, w = stack.shape[1:]
    size, spectrum = _kernel_spectrum(glare, pitch_arcmin, (h, w), part)
    out = np.empty(stack.shape)
    for channel, light in zip(out, stack, strict=True):
        # one channel at a time, one thread: a channel's spectrum stays in the core's cache
        # (all three at once ran 3-10x slower). The rows beyond the image are zero: transform
        # its rows, then the columns, and back only the image's rows.
        rows = sfft.rfft(light.astype(np.float64), n=size[1], axis=-1)
        spectra = sfft.fft(rows, n=size[0], axis=-2, overwrite_x=True)
        spectra *= spectrum
        back = sfft.ifft(spectra, axis=-2, overwrite_x=True)[:h]
        channel[...] = sfft.irfft(back, n=size[1], axis=-1)[:, :w]
    return np.maximum(out, 0.0, out=out)


def _scattered(coarse: np.ndarray, glare: GlareSpread, pitch_arcmin: float) -> np.ndarray:
    """Light scattered from ``(3, h, w)`` coarse light (sums) of ``pitch_arcmin``, float32."""
    h, w = coarse.shape[1:]
    near = _convolve(coarse, glare, pitch_arcmin, "near")
    wide_in = downsample(coarse, WIDE_FACTOR) * np.float32(WIDE_FACTOR**2)
    wide = _convolve(wide_in, glare, pitch_arcmin * WIDE_FACTOR, "wide")
    shape = (wide.shape[1] * WIDE_FACTOR, wide.shape[2] * WIDE_FACTOR)
    back = upsample((wide * (1.0 / WIDE_FACTOR**2)).astype(np.float32), WIDE_FACTOR, shape)
    near += back[:, :h, :w]
    return near.astype(np.float32)


def scatter_light(image: npt.ArrayLike, glare: GlareSpread, *, pitch_arcmin: float,
                  coarse_pitch_arcmin: float = COARSE_PITCH_ARCMIN,
                  margin_px: int = 0) -> npt.NDArray[np.float32]:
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
        Coarsest pitch of the near part's level (:func:`scatter_level`).
    margin_px : int, default 0
        Margin of ``image`` beyond the frame on every side, px: its light scatters into the
        frame, and only the frame is returned (the margin's own result is not computed).

    Returns
    -------
    (H − 2 margin_px, W − 2 margin_px, 3) float32
        ``(1 − f) image + GSF * image`` over the frame; its total equals the input's where the
        image holds the GSF's 100° disk, less the light scattered beyond the image otherwise.
    """
    rgb = np.asarray(image, dtype=np.float32)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"image must be an (H, W, 3) image, got shape {rgb.shape}")
    if not isinstance(glare, GlareSpread):
        raise ValueError(f"glare must be a vrr.optics.GlareSpread, got {type(glare).__name__}")
    m = integer(margin_px, "margin_px", minimum=0)
    if 2 * m >= min(rgb.shape[:2]):
        raise ValueError(f"margin_px must leave a frame inside the {rgb.shape[1]}x"
                         f"{rgb.shape[0]} image, got {margin_px!r}")
    s = scatter_level(pitch_arcmin, coarse_pitch_arcmin)
    h, w = rgb.shape[:2]
    stack = np.moveaxis(rgb, -1, 0)
    coarse = downsample(stack, s) * np.float32(s * s) if s > 1 else np.ascontiguousarray(stack)
    pitch = float(pitch_arcmin * s)
    scattered = _scattered(coarse, glare, pitch)
    if s > 1:
        scattered *= np.float32(1.0 / (s * s))
    fraction = _disk(glare, pitch, "near")[1] + _disk(glare, pitch * WIDE_FACTOR, "wide")[1]
    out = rgb[m:h - m, m:w - m] * np.float32(1.0 - fraction)
    out += np.moveaxis(_frame_of(scattered, s, m, out.shape[:2]), 0, -1)
    return out


def _frame_of(coarse: np.ndarray, s: int, margin: int, frame: tuple[int, int]) -> np.ndarray:
    """The frame's pixels of ``coarse`` brought up by ``s`` (bilinear): only the blocks the
    frame and its bilinear neighbours cover are interpolated (a wide margin costs nothing
    here). A block cut off at the crop lies outside the frame, so the held edge falls there."""
    if s == 1:
        return coarse[:, margin:margin + frame[0], margin:margin + frame[1]]
    lo = max(margin // s - 1, 0)
    hi = [min(n, (margin + f - 1) // s + 2) for n, f in zip(coarse.shape[1:], frame, strict=True)]
    fine = upsample(coarse[:, lo:hi[0], lo:hi[1]], s, ((hi[0] - lo) * s, (hi[1] - lo) * s))
    start = margin - lo * s
    return fine[:, start:start + frame[0], start:start + frame[1]]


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
