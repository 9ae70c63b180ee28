"""Image quality against a reference: PSNR and SSIM (scikit-image), written once for all of vrr.

Two ways to compare, for two questions:

* :func:`psnr_db` on linear values, with a stated peak: how close two renders are as data
  (the ray-traced eye against Mitsuba's thin lens, a simulation against its reference);
* :func:`display_scores` on what a person would be shown: both images exposed as they are,
  clipped to white and sRGB-encoded (:func:`vrr.io.png.srgb_encode`), then PSNR (peak 1) and
  SSIM. This is how the Krueger et al. validation and ``vrr bench`` score simulations.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["psnr_db", "display_scores"]


def psnr_db(reference: npt.ArrayLike, test: npt.ArrayLike, *, peak: float | None = None) -> float:
    """Peak signal-to-noise ratio ``10 log10(peak² / MSE)`` of ``test`` against ``reference``, dB.

    Parameters
    ----------
    reference, test : array_like, same shape
        Linear values.
    peak : float, optional
        The signal's peak; default the reference's maximum.

    Returns
    -------
    float
        ``inf`` for identical images.

    Examples
    --------
    >>> round(psnr_db([0.0, 1.0], [0.0, 0.9]), 2)
    23.01
    """
    from skimage.metrics import peak_signal_noise_ratio

    a = np.asarray(reference, dtype=np.float64)
    b = np.asarray(test, dtype=np.float64)
    if a.shape != b.shape:
        raise ValueError(f"test must have the reference's shape {a.shape}, got {b.shape}")
    top = float(np.max(a)) if peak is None else float(peak)
    if not np.any(a != b):
        return float("inf")  # scikit-image would divide by zero (and warn)
    return float(peak_signal_noise_ratio(a, b, data_range=top))


def display_scores(test: npt.ArrayLike, truth: npt.ArrayLike) -> tuple[float, float]:
    """``(PSNR dB, SSIM)`` of two linear ``(H, W, 3)`` images as displayed (see module notes)."""
    from skimage.metrics import structural_similarity

    from vrr.io.png import srgb_encode

    a = srgb_encode(np.clip(np.asarray(truth, dtype=np.float64), 0.0, 1.0))
    b = srgb_encode(np.clip(np.asarray(test, dtype=np.float64), 0.0, 1.0))
    psnr = psnr_db(a, b, peak=1.0)
    ssim = float(structural_similarity(a, b, channel_axis=-1, data_range=1.0))
    return psnr, ssim
