"""From a Hartmann-Shack spot image and its reference to a :class:`~vrr.optics.Wavefront`.

Image conventions
-----------------
Image columns increase toward OSA +x and rows run downward (OSA −y), the usual device
convention. A spot moves by ``f ∂W/∂x`` toward +x (columns increase) and by ``f ∂W/∂y``
toward +y (rows decrease). A sensor imaged through a mirror shows the array flipped: pass
``flip_x=True`` (left-right mirror) and/or ``flip_y=True`` (top-bottom); this is exactly
the same as passing ``image[:, ::-1]`` / ``image[::-1, :]`` for both images, with
``pupil_center_px`` still given in the images as they come.

The lenslet centres are the reference spots (a flat wavefront's spots sit on the lenslet
axes). Only lenslets whose square lies fully inside the pupil are used (within a quarter
pixel, so that reference-centroid noise does not flip a lenslet in and out); a spot expected
there but not found is reported missing. A spot is searched for within half a lenslet
spacing of its reference, the dynamic range of the sensor.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal, TypedDict, Unpack, overload

import numpy as np
import numpy.typing as npt

from vrr.checks import positive
from vrr.io.atomic import atomic_path
from vrr.optics.wavefront import Wavefront
from vrr.shack_hartmann.fit import FitReport, fit_slopes, median_spacing
from vrr.shack_hartmann.spots import as_image, centroid, find_spots, spot_sigma_px

__all__ = ["fit_images", "read_spot_image", "write_spot_image"]

#: Allowed mismatch between the measured reference spot spacing and pitch / pixel.
_SPACING_TOLERANCE = 0.15
#: Slack on "fully inside the pupil", px: a quarter pixel is far above the reference
#: centroid noise (~0.01 px) and far below a grid's typical step in corner radius.
_INSIDE_SLACK_PX = 0.25


class _FitImageOptions(TypedDict, total=False):
    """The optional keyword arguments of :func:`fit_images` (for the overloads)."""

    max_order: int
    pupil_center_px: tuple[float, float] | None
    flip_x: bool
    flip_y: bool
    window_px: float | None
    wavelength_nm: float


@overload
def fit_images(
    spots: npt.ArrayLike, reference: npt.ArrayLike, *, pixel_pitch_um: float,
    focal_length_mm: float, lenslet_pitch_mm: float, pupil_diameter_mm: float,
    return_report: Literal[False] = ..., **options: Unpack[_FitImageOptions],
) -> Wavefront: ...
@overload
def fit_images(
    spots: npt.ArrayLike, reference: npt.ArrayLike, *, pixel_pitch_um: float,
    focal_length_mm: float, lenslet_pitch_mm: float, pupil_diameter_mm: float,
    return_report: Literal[True], **options: Unpack[_FitImageOptions],
) -> tuple[Wavefront, FitReport]: ...


def fit_images(
    spots: npt.ArrayLike,
    reference: npt.ArrayLike,
    *,
    pixel_pitch_um: float,
    focal_length_mm: float,
    lenslet_pitch_mm: float,
    pupil_diameter_mm: float,
    max_order: int = 6,
    pupil_center_px: tuple[float, float] | None = None,
    flip_x: bool = False,
    flip_y: bool = False,
    window_px: float | None = None,
    wavelength_nm: float = 555.0,
    return_report: bool = False,
) -> Wavefront | tuple[Wavefront, FitReport]:
    """Fit a wavefront to a Hartmann-Shack spot image against its reference image.

    Parameters
    ----------
    spots, reference : array_like, shape (H, W)
        Grayscale images (integers or floats) of the eye's spots and of a flat wavefront.
    pixel_pitch_um : float
        Sensor pixel pitch, µm.
    focal_length_mm : float
        Lenslet focal length, mm.
    lenslet_pitch_mm : float
        Lenslet pitch, mm (lenslet array conjugate to the pupil at unit magnification).
    pupil_diameter_mm : float
        Pupil to fit over, mm.
    max_order : int, default 6
        Highest Zernike radial order.
    pupil_center_px : (float, float), optional
        Pupil centre ``(row, col)`` in the images, px; default the image centre.
    flip_x, flip_y : bool
        Undo a mirrored sensor (see the module notes).
    window_px : float, optional
        Final centroid half-window, px; default 4 times the reference spots' sigma.
    wavelength_nm : float, default 555
        Wavelength label of the returned wavefront.
    return_report : bool, default False
        Also return the :class:`~vrr.shack_hartmann.FitReport`.

    Returns
    -------
    Wavefront or (Wavefront, FitReport)

    Raises
    ------
    ValueError
        For a malformed image (dtype, shape, non-finite), images of different shapes, a
        reference without spots or whose spot spacing does not match
        ``lenslet_pitch_mm / pixel_pitch_um``, no spot inside the pupil, and every refusal
        of :func:`~vrr.shack_hartmann.fit_slopes`.
    """
    image = as_image(spots, "spots")
    ref = as_image(reference, "reference")
    if image.shape != ref.shape:
        raise ValueError(
            f"spots and reference must have the same shape, got {image.shape} and {ref.shape}"
        )
    pixel_um = positive(pixel_pitch_um, "pixel_pitch_um")
    focal_mm = positive(focal_length_mm, "focal_length_mm")
    pitch = positive(lenslet_pitch_mm, "lenslet_pitch_mm")
    diameter = positive(pupil_diameter_mm, "pupil_diameter_mm")
    height, width = image.shape
    center_r, center_c = _pupil_center(pupil_center_px, image.shape)
    if flip_x:
        image, ref, center_c = image[:, ::-1], ref[:, ::-1], width - 1 - center_c
    if flip_y:
        image, ref, center_r = image[::-1, :], ref[::-1, :], height - 1 - center_r
    spacing_px = pitch * 1e3 / pixel_um
    if spacing_px < 4.0:
        raise ValueError(
            f"lenslet_pitch_mm / pixel_pitch_um gives {spacing_px:.3g} px per lenslet; "
            "at least 4 are needed to separate spots"
        )
    ref_rc, x, y = _reference_lenslets(
        ref, (center_r, center_c), spacing_px=spacing_px, pixel_um=pixel_um, pitch_mm=pitch,
        diameter_mm=diameter, window_px=window_px,
    )
    # the centroid window follows the reference spots' size (4 sigma holds >99.9 % of a Gaussian)
    if window_px is None:
        sigma = spot_sigma_px(ref, ref_rc, half_px=0.25 * spacing_px)
        window_px = min(max(4.0 * sigma, 2.0), 0.25 * spacing_px)
    positions, found = centroid(image, ref_rc, window_px=window_px, search_px=0.5 * spacing_px)
    if not np.any(found):
        raise ValueError(
            f"spots: none of the {ref_rc.shape[0]} spots expected inside the pupil was found"
        )
    shift = (positions - ref_rc)[found]
    # displacement = f * slope: columns toward +x, rows downward = -y
    slope_x = shift[:, 1] * pixel_um / (focal_mm * 1e3)
    slope_y = -shift[:, 0] * pixel_um / (focal_mm * 1e3)
    return fit_slopes(
        x[found], y[found], slope_x, slope_y,
        pupil_diameter_mm=diameter, max_order=max_order, lenslet_pitch_mm=pitch,
        wavelength_nm=wavelength_nm, n_missing=int(np.count_nonzero(~found)),
        return_report=return_report,  # type: ignore[call-overload]
    )


def _pupil_center(pupil_center_px: object, shape: tuple[int, ...]) -> tuple[float, float]:
    if pupil_center_px is None:
        return 0.5 * (shape[0] - 1), 0.5 * (shape[1] - 1)
    try:
        center_r, center_c = (float(v) for v in pupil_center_px)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise ValueError(f"pupil_center_px must be (row, col), got {pupil_center_px!r}") from None
    if not (math.isfinite(center_r) and math.isfinite(center_c)):
        raise ValueError(f"pupil_center_px must be finite, got {pupil_center_px!r}")
    return center_r, center_c


def _reference_lenslets(
    ref: np.ndarray, center_rc: tuple[float, float], *, spacing_px: float, pixel_um: float,
    pitch_mm: float, diameter_mm: float, window_px: float | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reference spots ``(row, col)`` of the lenslets inside the pupil, and their centres (mm)."""
    center_r, center_c = center_rc
    pitch, diameter = pitch_mm, diameter_mm
    try:
        ref_rc = find_spots(ref, spacing_px=spacing_px, window_px=window_px)
    except ValueError as exc:
        raise ValueError(f"reference: {exc}") from None
    _check_spacing(ref_rc, spacing_px)
    mm_per_px = pixel_um * 1e-3
    x = (ref_rc[:, 1] - center_c) * mm_per_px
    y = -(ref_rc[:, 0] - center_r) * mm_per_px
    half = 0.5 * pitch
    slack_mm = _INSIDE_SLACK_PX * mm_per_px
    inside = np.hypot(np.abs(x) + half, np.abs(y) + half) <= 0.5 * diameter + slack_mm
    if not np.any(inside):
        raise ValueError(
            f"no reference spot's lenslet lies inside the {diameter:g} mm pupil centred at "
            f"(row, col) = ({center_r:g}, {center_c:g}) px; check pupil_diameter_mm, "
            "pupil_center_px and pixel_pitch_um"
        )
    return ref_rc[inside], x[inside], y[inside]


def _check_spacing(ref_rc: np.ndarray, spacing_px: float) -> None:
    if ref_rc.shape[0] < 2:
        raise ValueError("reference: only one spot found; a lenslet grid needs more")
    measured = median_spacing(ref_rc[:, 0], ref_rc[:, 1])
    if abs(measured / spacing_px - 1.0) > _SPACING_TOLERANCE:
        raise ValueError(
            f"reference: spots are {measured:.3g} px apart but lenslet_pitch_mm / "
            f"pixel_pitch_um give {spacing_px:.3g} px; check the pitch, the pixel size and "
            "that the reference belongs to this sensor"
        )


def read_spot_image(path: str | Path) -> npt.NDArray[np.float64]:
    """Read an 8- or 16-bit grayscale image (PNG or any format Pillow reads) as float64.

    Raises
    ------
    ValueError
        If the file is not a readable grayscale image (colour, palette, or with alpha), or too
        big for the memory budget (:class:`vrr.memory.MemoryBudgetError`).
    FileNotFoundError
        If it does not exist.
    """
    import warnings

    from PIL import Image

    from vrr.memory import require

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"spot image {str(path)!r} does not exist")
    try:
        with warnings.catch_warnings():
            # vrr's own memory budget decides what is too big (below), not Pillow's pixel count
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(path) as img:
                mode = img.mode
                if mode not in ("L", "I;16", "I;16B", "I;16L", "I", "F"):
                    raise ValueError(
                        f"{path}: spot images must be 8- or 16-bit grayscale, got mode {mode!r}; "
                        "convert to grayscale first"
                    )
                width, height = img.size
                # the decoded image, its float64 copy and the spot finder's work arrays
                require(width * height * 8 * 4, f"reading spot image {str(path)!r} "
                        f"({width}x{height} px)", "use a smaller image")
                array = np.array(img)
    except ValueError:
        raise
    except (OSError, SyntaxError, EOFError, IndexError, TypeError, KeyError, ZeroDivisionError,
            Image.DecompressionBombError) as exc:
        # Pillow's decoders fail in many ways on a damaged file (UnidentifiedImageError is an
        # OSError): all of them mean the same to the user
        raise ValueError(f"{path}: not an image file Pillow can read ({exc})") from None
    return as_image(array, str(path))


def write_spot_image(path: str | Path, image: npt.ArrayLike, *, bits: int = 16) -> None:
    """Write a spot image as 8- or 16-bit grayscale PNG, scaled so its maximum is full scale.

    Negative values (noise below a zero background) are clipped to 0. Written atomically.
    """
    data = as_image(image)
    if bits not in (8, 16):
        raise ValueError(f"bits must be 8 or 16, got {bits!r}")
    from PIL import Image

    full = float(2**bits - 1)
    top = float(data.max())
    scaled = np.clip(data, 0.0, None) * (full / top if top > 0.0 else 0.0)
    values = np.round(scaled).astype(np.uint8 if bits == 8 else np.uint16)
    with atomic_path(path) as temp:
        Image.fromarray(values).save(temp, format="PNG")
