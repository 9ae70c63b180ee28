"""Numbers a figure shows about a PSF: MTF in cycles/degree, the diffraction limit, EE(r′).

Conventions: a PSF is float64, odd-sized, centred on pixel ``(n // 2, n // 2)`` and sums to 1
(:mod:`vrr.pointspread`); its pixels are ``pitch_arcmin`` apart and pixel-integrated, so its MTF
carries the pixel's ``sinc`` besides the eye's optics.

MTF: ``|DFT(psf)|`` zero-padded to at least :data:`MTF_PAD_PX` samples (exact samples of the
transform of the finite PSF, only finer), at frequencies ``k / (N p)`` cycles/degree for a
pitch of ``p`` degrees; the radial MTF is its azimuthal mean in rings one frequency step wide.

Diffraction limit of a clear circular pupil of diameter ``D`` at wavelength ``λ``: cutoff
``ν_c = D / λ`` cycles/radian (× π/180 per degree) and
``MTF(ν) = (2/π) (acos s − s sqrt(1 − s²))`` with ``s = ν/ν_c`` (Goodman, *Introduction to
Fourier Optics*, 6.3).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from vrr.checks import positive

__all__ = [
    "MTF_PAD_PX",
    "cutoff_cpd",
    "diffraction_mtf",
    "mtf_2d",
    "radial_mtf",
    "encircled_energy",
]

#: Smallest transform length for an MTF (finer frequency sampling than a small PSF's own).
MTF_PAD_PX = 256
#: Sub-samples per pixel side when a pixel is cut by the encircled-energy circle.
_EE_SUBSAMPLES = 64


def cutoff_cpd(pupil_diameter_mm: float, wavelength_nm: float) -> float:
    """Diffraction cutoff ``D / λ`` of a circular pupil, cycles/degree."""
    d = positive(pupil_diameter_mm, "pupil_diameter_mm") * 1e-3
    lam = positive(wavelength_nm, "wavelength_nm") * 1e-9
    return d / lam * math.pi / 180.0


def diffraction_mtf(frequency_cpd: npt.ArrayLike, cutoff: float) -> npt.NDArray[np.float64]:
    """Aberration-free MTF of a circular pupil with cutoff ``cutoff`` (c/deg); 0 beyond it."""
    s = np.clip(np.abs(np.asarray(frequency_cpd, dtype=np.float64)) / positive(cutoff, "cutoff"),
                0.0, 1.0)
    return (2.0 / np.pi) * (np.arccos(s) - s * np.sqrt(1.0 - s * s))


def _check_psf(psf: npt.ArrayLike) -> np.ndarray:
    image = np.asarray(psf, dtype=np.float64)
    if image.ndim != 2 or image.shape[0] != image.shape[1] or image.shape[0] % 2 == 0:
        raise ValueError(f"psf must be a square odd-sized 2-D array, got shape {image.shape}")
    if not np.all(np.isfinite(image)):
        raise ValueError("psf must be finite")
    return image


def mtf_2d(
    psf: npt.ArrayLike, pitch_arcmin: float, *, size_px: int = MTF_PAD_PX
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """The 2-D MTF, centred (zero frequency in the middle), and its frequency axis, c/deg.

    Returns ``(frequencies (N,), mtf (N, N))``; ``mtf[i, j]`` is at ``(f_y, f_x) =
    (frequencies[i], frequencies[j])`` in image axes (columns to the patient's right). The
    MTF is normalised to 1 at zero frequency. The transform has ``max(size_px, n)`` samples
    (``n`` the PSF's size), so PSFs of different sizes given one ``size_px`` at least as large
    as each share one frequency axis.
    """
    image = _check_psf(psf)
    pitch_deg = positive(pitch_arcmin, "pitch_arcmin") / 60.0
    n = max(int(size_px), image.shape[0])
    padded = np.zeros((n, n))
    padded[: image.shape[0], : image.shape[1]] = image
    otf = np.abs(np.fft.fftshift(np.fft.fft2(padded)))
    total = otf[n // 2, n // 2]
    if total <= 0.0:
        raise ValueError("psf must have positive total energy")
    frequencies = np.fft.fftshift(np.fft.fftfreq(n, d=pitch_deg))
    return frequencies, otf / total


def radial_mtf(
    psf: npt.ArrayLike, pitch_arcmin: float, *, size_px: int = MTF_PAD_PX
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Azimuthal mean of the MTF up to the Nyquist frequency: ``(frequency c/deg, mtf)``
    (``size_px`` as for :func:`mtf_2d`)."""
    frequencies, mtf = mtf_2d(psf, pitch_arcmin, size_px=size_px)
    step = frequencies[1] - frequencies[0]
    fy, fx = np.meshgrid(frequencies, frequencies, indexing="ij")
    ring = np.rint(np.hypot(fx, fy) / step).astype(np.int64)
    n_rings = int(np.rint(np.max(np.abs(frequencies)) / step)) + 1
    sums = np.bincount(ring.ravel(), weights=mtf.ravel(), minlength=n_rings)[:n_rings]
    counts = np.bincount(ring.ravel(), minlength=n_rings)[:n_rings]
    return np.arange(n_rings) * step, sums / np.maximum(counts, 1)


def encircled_energy(psf: npt.ArrayLike, pitch_arcmin: float, radius_arcmin: float) -> float:
    """Fraction of the PSF's light within ``radius_arcmin`` of its centre pixel's centre.

    A pixel counts by the fraction of its square inside the circle: 1 or 0 where the whole
    square is in or out, else measured on a :data:`_EE_SUBSAMPLES` × :data:`_EE_SUBSAMPLES`
    grid (an area error below ``1 / _EE_SUBSAMPLES`` of each cut pixel).
    """
    image = _check_psf(psf)
    pitch = positive(pitch_arcmin, "pitch_arcmin")
    radius = positive(radius_arcmin, "radius_arcmin") / pitch
    n = image.shape[0]
    c = np.abs(np.arange(n, dtype=np.float64) - n // 2)
    near = np.maximum(c - 0.5, 0.0)
    far = c + 0.5
    inner = near[:, None] ** 2 + near[None, :] ** 2  # squared distance of the nearest corner
    outer = far[:, None] ** 2 + far[None, :] ** 2
    fraction = (outer <= radius * radius).astype(np.float64)
    cut = np.nonzero((inner < radius * radius) & (outer > radius * radius))
    offsets = (np.arange(_EE_SUBSAMPLES) + 0.5) / _EE_SUBSAMPLES - 0.5
    rows = c[cut[0]][:, None, None] + offsets[None, :, None]
    cols = c[cut[1]][:, None, None] + offsets[None, None, :]
    fraction[cut] = np.mean(rows * rows + cols * cols <= radius * radius, axis=(1, 2))
    return float(np.sum(image * fraction) / np.sum(image))
