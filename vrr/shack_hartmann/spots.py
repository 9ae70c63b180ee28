"""Spot images: validation, detection and sub-pixel centroiding.

Positions are ``(row, col)`` in pixels, with the centre of pixel ``[i, j]`` at ``(i, j)``.

Background and noise
--------------------
The background under each spot is the median of its search window (a lenslet cell holds
mostly background), so a constant or slowly varying background cancels. The noise level is
estimated from differences of neighbouring pixels, ``σ = 1.4826 MAD(Δ) / √2``, which a smooth
background does not inflate.

Centroiding
-----------
Thresholded centre of mass with iterative windowing: start at the brightest (lightly
smoothed) pixel of the search window, then repeatedly take the centre of mass of
``max(I - b - k σ, 0)`` over a square window centred on the last estimate, shrinking the
window to ``window_px`` and iterating until the estimate moves less than 1e-4 px. The
threshold ``k σ`` keeps noise far from the spot from pulling the centroid; the final small
window keeps neighbouring spots out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import ndimage
from skimage.feature import peak_local_max

from vrr.checks import at_least

__all__ = ["as_image", "noise_sigma", "Detection", "find_spots", "centroid", "spot_sigma_px"]

#: Smoothing (Gaussian sigma, px) used only to locate peaks, never for the centroid itself.
_PEAK_SMOOTHING_PX = 1.0
#: Largest number of re-centring steps of the iterative window.
_MAX_ITERATIONS = 50
#: Convergence of the iterative window, px.
_CONVERGED_PX = 1e-4


def as_image(image: npt.ArrayLike, name: str = "image") -> npt.NDArray[np.float64]:
    """Validate a grayscale spot image and return it as float64.

    Accepts 2-D arrays of unsigned/signed integers (8- or 16-bit images, Pillow's 32-bit
    ``"I"`` mode) or floats. Refuses boolean, complex and object arrays, colour (3-D) arrays,
    images smaller than 3x3, and non-finite values.
    """
    array = np.asarray(image)
    if array.dtype == np.bool_ or not (
        np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)
    ):
        raise ValueError(
            f"{name} must be a grayscale array of integers or floats, got dtype {array.dtype}"
        )
    if array.ndim != 2:
        raise ValueError(
            f"{name} must be a 2-D grayscale image (H, W), got shape {array.shape}"
            + ("; convert colour images to grayscale first" if array.ndim == 3 else "")
        )
    if min(array.shape) < 3:
        raise ValueError(f"{name} must be at least 3x3 pixels, got shape {array.shape}")
    out = array.astype(np.float64)
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return out


def noise_sigma(image: npt.NDArray[np.float64]) -> float:
    """Robust estimate of the per-pixel noise standard deviation (see the module notes)."""
    diffs = np.concatenate([np.diff(image, axis=0).ravel(), np.diff(image, axis=1).ravel()])
    mad = np.median(np.abs(diffs - np.median(diffs)))
    return float(1.4826 * mad / math.sqrt(2.0))


def _window(shape: tuple[int, int], center: np.ndarray, half: float) -> tuple[slice, slice]:
    lo = np.ceil(center - half).astype(int)
    hi = np.floor(center + half).astype(int) + 1
    lo = np.maximum(lo, 0)
    hi = np.minimum(hi, shape)
    return slice(lo[0], hi[0]), slice(lo[1], hi[1])


def _com(image: np.ndarray, window: tuple[slice, slice], level: float) -> np.ndarray | None:
    """Centre of mass of ``max(image - level, 0)`` in ``window`` (image pixels), or None."""
    patch = np.maximum(image[window] - level, 0.0)
    if not patch.sum() > 0.0:
        return None
    offset = np.array([window[0].start, window[1].start], dtype=np.float64)
    return offset + np.array(ndimage.center_of_mass(patch))


@dataclass(frozen=True)
class Detection:
    """How a spot is told from the background (:func:`centroid`, :func:`find_spots`).

    A spot is present when its smoothed peak above the local background exceeds both
    ``detect_sigma`` times the smoothed noise and ``detect_fraction`` times a reference peak
    (:func:`centroid`: the 90th percentile of all the spots' peaks, so an empty cell of a
    noise-free image is missing; :func:`find_spots`: the brightest peak). The centre of mass
    is taken of what lies above ``b + threshold_sigma σ`` (``b`` local background, ``σ``
    noise).
    """

    threshold_sigma: float = 3.0
    detect_sigma: float = 6.0
    detect_fraction: float = 0.2

    def peak_level(self, smooth_sigma: float, reference_peak: float) -> float:
        """Height above the background a smoothed peak must exceed."""
        return max(self.detect_sigma * smooth_sigma, self.detect_fraction * reference_peak)


def _smoothed(data: np.ndarray) -> tuple[np.ndarray, float, float]:
    """The image smoothed for peak finding, its noise ``σ`` and the smoothed image's noise."""
    sigma = noise_sigma(data)
    # noise of a Gaussian-smoothed white-noise image: sigma / (2 sqrt(pi) s)
    return (ndimage.gaussian_filter(data, _PEAK_SMOOTHING_PX), sigma,
            sigma / (2.0 * math.sqrt(math.pi) * _PEAK_SMOOTHING_PX))


def centroid(
    image: npt.ArrayLike,
    guesses_rc: npt.ArrayLike,
    *,
    window_px: float,
    search_px: float | None = None,
    detection: Detection = Detection(),
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
    """Sub-pixel spot centroids near given positions, and which spots are present.

    Parameters
    ----------
    image : array_like, shape (H, W)
        Grayscale spot image (see :func:`as_image`).
    guesses_rc : array_like, shape (K, 2)
        Where to look, ``(row, col)`` px (e.g. reference spot positions).
    window_px : float
        Half-width of the final centroid window, px (about 4 spot sigmas).
    search_px : float, optional
        Half-width of the square searched for each spot, px (half the lenslet spacing, the
        sensor's dynamic range). Default ``2 * window_px``.
    detection : Detection, optional
        When a spot is present, and the level subtracted before the centre of mass.

    Returns
    -------
    positions : ndarray of float64, shape (K, 2)
        Centroids ``(row, col)``; the guess where the spot is missing.
    found : ndarray of bool, shape (K,)
        Whether each spot was found.
    """
    data = as_image(image)
    guesses = np.asarray(guesses_rc, dtype=np.float64).reshape(-1, 2)
    if not np.all(np.isfinite(guesses)):
        raise ValueError("guesses_rc must be finite (row, col) positions")
    window_px = at_least(window_px, "window_px", 1.0)
    search = 2.0 * window_px if search_px is None else at_least(search_px, "search_px", window_px)
    smooth, sigma, smooth_sigma = _smoothed(data)
    peaks = np.zeros(len(guesses))
    starts = guesses.copy()
    backgrounds = np.zeros(len(guesses))
    for i, guess in enumerate(guesses):
        window = _window(data.shape, guess, search)
        patch = smooth[window]
        if patch.size == 0:
            continue
        backgrounds[i] = float(np.median(data[window]))
        k = int(np.argmax(patch))
        r, c = divmod(k, patch.shape[1])
        starts[i] = (window[0].start + r, window[1].start + c)
        peaks[i] = patch[r, c] - backgrounds[i]
    reference_peak = float(np.percentile(peaks, 90)) if peaks.size else 0.0
    found = (peaks > detection.peak_level(smooth_sigma, reference_peak)) & (peaks > 0.0)
    positions = guesses.copy()
    for i in np.flatnonzero(found):
        level = backgrounds[i] + detection.threshold_sigma * sigma
        center = starts[i]
        half = search
        for _ in range(_MAX_ITERATIONS):
            half = max(window_px, 0.6 * half)
            new = _com(data, _window(data.shape, center, half), level)
            if new is None:
                break
            moved = float(np.max(np.abs(new - center)))
            center = new
            if half == window_px and moved < _CONVERGED_PX:
                break
        if _com(data, _window(data.shape, center, window_px), level) is None:
            found[i] = False
            continue
        positions[i] = center
    return positions, found


def spot_sigma_px(
    image: npt.ArrayLike, positions_rc: npt.ArrayLike, *, half_px: float
) -> float:
    """Median RMS radius per axis of the spots at ``positions_rc`` (a Gaussian's sigma), px.

    Second moment of the background-subtracted, 3σ-thresholded intensity within ``half_px``.
    """
    data = as_image(image)
    sigma = noise_sigma(data)
    values = []
    for center in np.asarray(positions_rc, dtype=np.float64).reshape(-1, 2):
        window = _window(data.shape, center, half_px)
        patch = data[window] - float(np.median(data[_window(data.shape, center, 2 * half_px)]))
        patch = np.maximum(patch - 3.0 * sigma, 0.0)
        total = patch.sum()
        if total <= 0.0:
            continue
        rows = np.arange(window[0].start, window[0].stop) - center[0]
        cols = np.arange(window[1].start, window[1].stop) - center[1]
        r2 = rows[:, None] ** 2 + cols[None, :] ** 2
        values.append(math.sqrt(float(np.sum(patch * r2)) / total / 2.0))
    return float(np.median(values)) if values else 0.0


def find_spots(
    image: npt.ArrayLike,
    *,
    spacing_px: float,
    window_px: float | None = None,
    detection: Detection = Detection(),
) -> npt.NDArray[np.float64]:
    """Detect and centroid the spots of a Hartmann-Shack image (e.g. the reference).

    Parameters
    ----------
    image : array_like, shape (H, W)
        Grayscale spot image.
    spacing_px : float
        Expected spot spacing (lenslet pitch on the sensor), px; peaks closer than half of
        it are merged.
    window_px : float, optional
        Final centroid half-window, px. Default: 4 times the measured spot sigma, between
        2 px and a quarter of the spacing.
    detection : Detection, optional
        As in :func:`centroid`, the reference peak being the brightest (smoothed) one.

    Returns
    -------
    ndarray of float64, shape (K, 2)
        Spot centroids ``(row, col)``, sorted by grid row (rows within half a spacing count
        as one), then column.

    Raises
    ------
    ValueError
        If the image is malformed or no spot stands out of the background.
    """
    data = as_image(image)
    spacing = at_least(spacing_px, "spacing_px", 4.0)
    smooth, _, smooth_sigma = _smoothed(data)
    background = float(np.median(data))
    heights = smooth - background
    top = float(heights.max())
    # a flat image smooths to round-off ripples: demand a peak well above float64 noise
    if top <= 1e-9 * max(float(np.abs(data).max()), np.finfo(np.float64).tiny):
        raise ValueError("no spots found: the image is flat")
    level = detection.peak_level(smooth_sigma, top)
    # local maxima above the level, brightest first, none within half a spacing of a brighter
    # one (flat-topped spots give one peak)
    chosen = peak_local_max(
        heights, min_distance=max(1, int(0.5 * spacing)), threshold_abs=level,
        exclude_border=False, p_norm=2,
    )
    if chosen.size == 0:
        raise ValueError("no spots found: nothing stands out of the background")
    guesses = np.array(chosen, dtype=np.float64)
    if window_px is None:
        sigma_px = spot_sigma_px(data, guesses, half_px=0.25 * spacing)
        window_px = min(max(4.0 * sigma_px, 2.0), 0.25 * spacing)
    positions, found = centroid(
        data, guesses, window_px=window_px, search_px=max(window_px, 0.25 * spacing),
        detection=detection,
    )
    positions = positions[found]
    if positions.size == 0:
        raise ValueError("no spots found: nothing stands out of the background")
    # sort by grid row (spots of one row differ in row by sub-pixel amounts), then column
    grid_row = np.round((positions[:, 0] - positions[:, 0].min()) / spacing)
    order = np.lexsort((positions[:, 1], grid_row))
    return positions[order]
