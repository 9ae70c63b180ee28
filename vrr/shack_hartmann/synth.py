"""Forward model of a Hartmann-Shack sensor: a wavefront to a spot image.

Geometry
--------
The lenslet array is conjugate to the pupil at unit magnification, square lenslets of side
``lenslet_pitch_mm`` on a square grid aligned with the image axes. Image columns are OSA +x
and rows run downward (OSA −y), as in :func:`vrr.shack_hartmann.fit_images`; the pupil centre
sits at ``pupil_center_px`` ``(row, col)`` (default the image centre) and a lenslet centre at
``pupil centre + grid_offset_mm + k * pitch``. Only lenslets lying fully inside the pupil get
a spot (the convention of the fit).

Spots
-----
Each spot is displaced from its lenslet centre by ``f * <∇W>`` (the lenslet-averaged
gradient, exact for the centroid of a uniformly lit lenslet) toward +x / +y. Spot shapes:

``"gaussian"``
    A pixel-integrated Gaussian of standard deviation ``spot_sigma_px``.
``"diffraction"``
    The diffraction-limited image of an unaberrated square lenslet,
    ``sinc²(p u / λ f) sinc²(p v / λ f)`` (``λ`` the wavefront's wavelength), integrated over
    each pixel with 5 x 5 sub-samples and cut at the lenslet cell (±p/2). The aberration
    inside a lenslet, which would blur the spot without moving its centroid, is not drawn.

Peaks are 1 (before pixel integration) on ``background``; Gaussian read noise of
``noise_sigma`` and a fraction of dropped spots are optional.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt
from scipy.special import erf

from vrr.checks import fraction, non_negative, positive
from vrr.optics.wavefront import Wavefront
from vrr.shack_hartmann.fit import slope_matrix

__all__ = ["synthesize_spots", "lenslet_grid", "lenslet_slopes", "SPOT_SHAPES"]

SPOT_SHAPES = ("gaussian", "diffraction")


def lenslet_grid(
    pupil_diameter_mm: float,
    lenslet_pitch_mm: float,
    *,
    grid_offset_mm: tuple[float, float] = (0.0, 0.0),
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Centres ``(x_mm, y_mm)`` of the lenslets lying fully inside the pupil (OSA axes, mm).

    The grid holds a lenslet at ``grid_offset_mm`` from the pupil centre; ``(p/2, p/2)``
    puts the pupil centre on a lenslet corner instead.
    """
    radius = 0.5 * positive(pupil_diameter_mm, "pupil_diameter_mm")
    pitch = positive(lenslet_pitch_mm, "lenslet_pitch_mm")
    dx, dy = (float(v) for v in grid_offset_mm)
    if not (math.isfinite(dx) and math.isfinite(dy)):
        raise ValueError(f"grid_offset_mm must be finite, got {grid_offset_mm!r}")
    count = math.ceil(radius / pitch) + 2
    k = np.arange(-count, count + 1, dtype=np.float64)
    x, y = np.meshgrid(dx + k * pitch, dy + k * pitch)
    x, y = x.ravel(), y.ravel()
    half = 0.5 * pitch
    inside = np.hypot(np.abs(x) + half, np.abs(y) + half) <= radius
    return x[inside], y[inside]


def lenslet_slopes(
    wavefront: Wavefront,
    x_mm: npt.ArrayLike,
    y_mm: npt.ArrayLike,
    *,
    lenslet_pitch_mm: float | None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Slopes ``(∂W/∂x, ∂W/∂y)`` in radians at lenslets: averaged over the square when a pitch
    is given (exact), else the point gradient (:meth:`Wavefront.slopes`)."""
    x = np.asarray(x_mm, dtype=np.float64).reshape(-1)
    y = np.asarray(y_mm, dtype=np.float64).reshape(-1)
    if lenslet_pitch_mm is None:
        return wavefront.slopes(x, y)
    matrix = slope_matrix(
        x, y, pupil_diameter_mm=wavefront.pupil_diameter_mm,
        max_order=max(wavefront.max_order, 1), lenslet_pitch_mm=lenslet_pitch_mm,
    )
    c = np.zeros(matrix.shape[1])
    c[: wavefront.coefficients_um.size] = wavefront.coefficients_um
    s = matrix @ c
    return s[: x.size], s[x.size :]


#: A 1-D spot profile: (centre, pixel coordinates) -> values, and its reach in px.
Profile = tuple[Callable[[float, np.ndarray], np.ndarray], int]


def _gaussian_profiler(sigma: float) -> Profile:
    """Pixel-integrated unit-peak Gaussian of ``sigma`` px."""
    scale = 1.0 / (math.sqrt(2.0) * sigma)

    def profile(center: float, coords: np.ndarray) -> np.ndarray:
        upper = erf((coords + 0.5 - center) * scale)
        lower = erf((coords - 0.5 - center) * scale)
        # integral of exp(-t^2 / 2 s^2) over a pixel, peak 1
        return 0.5 * (upper - lower) * math.sqrt(2.0 * math.pi) * sigma

    return profile, math.ceil(6.0 * sigma) + 1


def _sinc2_profiler(zero_px: float, half_px: float) -> Profile:
    """Pixel-averaged ``sinc²(t / zero_px)`` (5 sub-samples) cut at ``|t| <= half_px``."""
    sub = (np.arange(5) + 0.5) / 5.0 - 0.5

    def profile(center: float, coords: np.ndarray) -> np.ndarray:
        t = coords[:, None] + sub[None, :] - center
        return (np.sinc(t / zero_px) ** 2 * (np.abs(t) <= half_px)).mean(axis=1)

    return profile, math.ceil(half_px) + 1


def _add_spots(image: np.ndarray, rows: np.ndarray, cols: np.ndarray, profile: Profile) -> None:
    """Add separable spots ``p(r) p(c)`` centred at ``(rows, cols)`` into ``image`` in place."""
    function, reach = profile
    height, width = image.shape
    for r, c in zip(rows, cols, strict=True):
        r0, c0 = round(r), round(c)
        rr = np.arange(max(r0 - reach, 0), min(r0 + reach + 1, height), dtype=np.float64)
        cc = np.arange(max(c0 - reach, 0), min(c0 + reach + 1, width), dtype=np.float64)
        if rr.size and cc.size:
            patch = np.outer(function(r, rr), function(c, cc))
            image[int(rr[0]) : int(rr[-1]) + 1, int(cc[0]) : int(cc[-1]) + 1] += patch


def synthesize_spots(
    wavefront: Wavefront,
    *,
    shape_px: tuple[int, int],
    pixel_pitch_um: float,
    focal_length_mm: float,
    lenslet_pitch_mm: float,
    pupil_center_px: tuple[float, float] | None = None,
    grid_offset_mm: tuple[float, float] = (0.0, 0.0),
    spot: str = "gaussian",
    spot_sigma_px: float = 1.5,
    background: float = 0.0,
    noise_sigma: float = 0.0,
    drop_fraction: float = 0.0,
    flip_x: bool = False,
    flip_y: bool = False,
    rng: np.random.Generator | int | None = None,
) -> npt.NDArray[np.float64]:
    """Render the Hartmann-Shack spot image of a wavefront (see the module notes).

    Parameters
    ----------
    wavefront : Wavefront
        The eye's wavefront; its pupil is the pupil imaged onto the lenslets. A zero
        wavefront gives the reference image.
    shape_px : (int, int)
        Image size ``(H, W)``, px.
    pixel_pitch_um, focal_length_mm, lenslet_pitch_mm : float
        Sensor pixel pitch (µm), lenslet focal length (mm) and lenslet pitch (mm).
    pupil_center_px : (float, float), optional
        Pupil centre ``(row, col)`` in the returned image, px; default the image centre
        ``((H-1)/2, (W-1)/2)``.
    grid_offset_mm : (float, float), default (0, 0)
        Offset ``(x, y)`` of a lenslet centre from the pupil centre, mm (OSA axes).
    spot : {"gaussian", "diffraction"}
        Spot shape.
    spot_sigma_px : float, default 1.5
        Gaussian spot sigma, px.
    background, noise_sigma : float
        Constant background level and standard deviation of additive Gaussian noise.
    drop_fraction : float, default 0
        Fraction of the spots (chosen at random) left out, as if blocked by lashes or
        scattering, in [0, 1).
    flip_x, flip_y : bool
        Mirror the image left-right / top-bottom (a sensor seen through a mirror);
        :func:`~vrr.shack_hartmann.fit_images` takes the same flags to undo it.
    rng : numpy Generator or int seed, optional
        Randomness for the noise and the dropped spots.

    Returns
    -------
    ndarray of float64, shape (H, W)
        The image; spot peaks are about ``1 + background`` before noise.
    """
    if not isinstance(wavefront, Wavefront):
        raise ValueError(f"wavefront must be a vrr Wavefront, got {type(wavefront).__name__}")
    try:
        height, width = (int(v) for v in shape_px)
    except (TypeError, ValueError):
        raise ValueError(f"shape_px must be (H, W), got {shape_px!r}") from None
    if height < 3 or width < 3:
        raise ValueError(f"shape_px must be at least (3, 3), got {shape_px!r}")
    pixel_um = positive(pixel_pitch_um, "pixel_pitch_um")
    focal_mm = positive(focal_length_mm, "focal_length_mm")
    pitch = positive(lenslet_pitch_mm, "lenslet_pitch_mm")
    if spot not in SPOT_SHAPES:
        raise ValueError(f"spot must be one of {', '.join(SPOT_SHAPES)}, got {spot!r}")
    drop_fraction = fraction(drop_fraction, "drop_fraction")
    noise_sigma = non_negative(noise_sigma, "noise_sigma")
    generator = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    if pupil_center_px is None:
        center_r, center_c = 0.5 * (height - 1), 0.5 * (width - 1)
    else:
        center_r, center_c = (float(v) for v in pupil_center_px)
        # the centre is given in the output (mirrored) image; render unmirrored, then flip
        center_c = width - 1 - center_c if flip_x else center_c
        center_r = height - 1 - center_r if flip_y else center_r
    x, y = lenslet_grid(wavefront.pupil_diameter_mm, pitch, grid_offset_mm=grid_offset_mm)
    sx, sy = lenslet_slopes(wavefront, x, y, lenslet_pitch_mm=pitch)
    mm_to_px = 1e3 / pixel_um
    # displacement on the sensor: f * slope (mm), toward +x (columns) and +y (up: rows decrease)
    cols = center_c + (x + focal_mm * sx) * mm_to_px
    rows = center_r - (y + focal_mm * sy) * mm_to_px
    if drop_fraction > 0.0:
        keep = np.ones(x.size, dtype=bool)
        keep[generator.choice(x.size, round(drop_fraction * x.size), replace=False)] = False
        rows, cols = rows[keep], cols[keep]
    image = np.full((height, width), float(background), dtype=np.float64)
    if spot == "gaussian":
        profile = _gaussian_profiler(positive(spot_sigma_px, "spot_sigma_px"))
    else:
        zero_px = wavefront.wavelength_nm * 1e-6 * focal_mm / pitch * mm_to_px
        profile = _sinc2_profiler(zero_px, 0.5 * pitch * mm_to_px)
    _add_spots(image, rows, cols, profile)
    if noise_sigma > 0.0:
        image += generator.normal(0.0, float(noise_sigma), image.shape)
    if flip_x:
        image = image[:, ::-1]
    if flip_y:
        image = image[::-1, :]
    return np.ascontiguousarray(image)
