"""Independent references for planar layered scenes: analytic disk PSFs and a ray-gather eye.

These are not how :func:`vrr.simulate` works; they are how it is checked. :func:`wave_edge_lines`
is the wave-optics truth for the same kind of scene (a card edge over a wall, diffraction
included). Both use the thin-lens
geometry of an aberration-free eye: a ray through pupil point ``u`` (metres) toward pixel
direction ``φ`` crosses the plane at distance ``z`` at angle ``φ + u (1/z − v_s)`` seen from the
eye (``v_s`` the sharp vergence), so a point's light spreads over a disk of angular diameter
``p · |Δ|`` (RAYS §6.1: the blur on the object has the pupil's diameter).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from vrr.layered.planes import blur_angle_rad
from vrr.units import ARCMIN_RAD

__all__ = ["disk_psf", "pupil_samples", "ray_gather", "wave_edge_lines"]


def disk_psf(
    defocus_dpt: float, pupil_diameter_mm: float, pitch_arcmin: float, *, supersample: int = 8
) -> npt.NDArray[np.float64]:
    """Geometric defocus PSF of an aberration-free eye: a uniform disk, pixel-integrated.

    Diameter ``pupil · |Δ|`` radians; the area of the disk inside each pixel (``supersample²``
    points per pixel), normalised to 1. A disk smaller than a pixel is a delta.
    """
    radius_px = 0.5 * blur_angle_rad(pupil_diameter_mm, defocus_dpt) / (pitch_arcmin * ARCMIN_RAD)
    n = 2 * int(math.ceil(radius_px + 0.5)) + 1 if radius_px > 0.5 / supersample else 1
    if n == 1:
        return np.ones((1, 1))
    x = (np.arange(n * supersample) + 0.5) / supersample - n / 2
    inside = (x[:, None] ** 2 + x[None, :] ** 2) <= radius_px**2
    kernel = inside.reshape(n, supersample, n, supersample).sum(axis=(1, 3)).astype(np.float64)
    return kernel / kernel.sum()


def pupil_samples(count: int, pupil_diameter_mm: float) -> npt.NDArray[np.float64]:
    """``count`` evenly spread points on the pupil disk (Vogel sunflower), metres, (count, 2)."""
    i = np.arange(count) + 0.5
    r = np.sqrt(i / count) * 0.5 * pupil_diameter_mm * 1e-3
    theta = i * math.pi * (3.0 - math.sqrt(5.0))
    return np.stack([r * np.cos(theta), r * np.sin(theta)], axis=-1)


def _bilinear(image: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """``image`` (H, W) or (H, W, C) sampled bilinearly at fractional pixels, edge-clamped."""
    if image.ndim == 2:
        return ndimage.map_coordinates(image, [rows, cols], order=1, mode="nearest")
    return np.stack([_bilinear(image[..., c], rows, cols) for c in range(image.shape[2])], -1)


def ray_gather(
    layers: Sequence[tuple[float, np.ndarray, np.ndarray]],
    *,
    pupil_diameter_mm: float,
    sharp_dpt: float,
    pitch_arcmin: float,
    samples: int = 1024,
    ray_angles: Callable[[np.ndarray, float], np.ndarray] | None = None,
) -> npt.NDArray[np.float32]:
    """Ray-traced view of fronto-parallel textured layers through an aberration-free eye, or
    through the eye whose rays ``ray_angles`` gives.

    Parameters
    ----------
    layers : sequence of (distance_m, rgb (H, W, 3), coverage (H, W))
        Front to back; each layer's texture is given on the image's angular pixel grid as seen
        from the pupil centre (bilinear between pixels, edge-clamped outside). The last layer
        should cover everything (a wall).
    pupil_diameter_mm, sharp_dpt, pitch_arcmin : float
        Eye pupil, in-focus vergence (D) and pixel pitch.
    samples : int
        Pupil rays per pixel.
    ray_angles : callable, optional
        ``ray_angles(points_m, defocus_dpt) -> (samples, 2)``: the angle (rad, pupil x and y)
        by which the ray through each pupil point (:func:`pupil_samples`, metres) misses a
        layer at ``defocus_dpt`` from the sharp vergence, for an aberrated eye (its wavefront's
        slopes); default the thin lens's ``u · defocus``.

    Returns
    -------
    (H, W, 3) float32
        The pupil average of what each ray hits first (true partial occlusion).
    """
    h, w = layers[0][1].shape[:2]
    rows, cols = np.mgrid[0:h, 0:w].astype(np.float64)
    pitch = pitch_arcmin * ARCMIN_RAD
    total = np.zeros((h, w, 3))
    points = pupil_samples(samples, pupil_diameter_mm)
    angles = []
    for distance, _, _ in layers:
        delta = (0.0 if math.isinf(distance) else 1.0 / distance) - sharp_dpt
        angles.append(points * delta if ray_angles is None else
                      np.asarray(ray_angles(points, delta), dtype=np.float64))
    for k in range(samples):
        transmitted = np.ones((h, w))
        colour = np.zeros((h, w, 3))
        for (_, rgb, coverage), angle in zip(layers, angles, strict=True):
            # pupil x (patient's left) and y (up) -> image columns (patient's right) and rows
            # (down);
            # the sign is irrelevant for a symmetric pupil but kept consistent
            dc, dr = -angle[k, 0] / pitch, -angle[k, 1] / pitch
            alpha = _bilinear(coverage, rows + dr, cols + dc)
            colour += (transmitted * alpha)[..., None] * _bilinear(rgb, rows + dr, cols + dc)
            transmitted *= 1.0 - alpha
        total += colour
    return (total / samples).astype(np.float32)


def wave_edge_lines(
    card_cols: np.ndarray,
    *,
    width: int,
    card_m: float,
    wall_m: float,
    pupil_diameter_mm: float,
    wavelength_nm: float,
    pitch_arcmin: float,
    grid: int = 256,
    oversample: int = 3,
) -> tuple[np.ndarray, np.ndarray]:
    """Exact pupil integral for a straight vertical card edge over a wall, focused on the wall.

    An aberration-free eye focused on the wall (``v_s = 1/wall_m``) looks at a card at
    ``card_m`` covering the columns ``card_cols`` (a boolean ``(width,)`` mask, one contiguous
    run touching a frame edge) and at a wall behind it. Each object point radiates a spherical
    wave; through pupil point ``u`` (metres) a wall point at column ``φ'`` passes the card plane
    at the angle ``φ' + u_x (1/card_m − 1/wall_m)`` (the thin-lens geometry of
    :func:`ray_gather`), so the card blocks the pupil where that angle falls on the card: the
    wall point's PSF is ``|FT(P · M_φ' · e^{ikW})|²`` with the pupil ``P``, that shadow mask
    ``M_φ'`` and ``W`` zero (in focus), normalised by the *unmasked* pupil's energy (blocked
    light is lost, not redistributed). A card point has the full pupil and the defocus
    ``W = Δ |u|² / 2``, ``Δ = 1/card_m − 1/wall_m``. The card is treated as a thin screen whose
    shadow on the pupil is geometric (its Fresnel number ``a² / (λ z)`` is about 20 for a 3 mm
    pupil at 0.5 m), which is the approximation every layered method shares.

    For textures that vary only along the columns the image of a row is
    ``Σ_φ' wall(φ') L_wall,φ'(φ − φ') + Σ_φ' card(φ') L_card(φ − φ')`` with the line-spread
    functions ``L`` (PSFs summed over rows); this returns them.

    Returns
    -------
    wall_lines : (width, n) float64
        ``wall_lines[φ']``: line-spread function of the wall point at column ``φ'`` (centre at
        index ``n // 2``), summing to the fraction of its light the card lets through.
    card_line : (n,) float64
        The card's line-spread function (sums to 1).
    """
    pitch = pitch_arcmin * ARCMIN_RAD
    wavelength = wavelength_nm * 1e-9
    fine = pitch / oversample
    du = wavelength / (grid * fine)  # pupil sampling giving a PSF pitch of ``fine``
    radius = 0.5 * pupil_diameter_mm * 1e-3
    if oversample % 2 == 0:
        raise ValueError(f"oversample must be odd, got {oversample}")
    if grid * du < 2.2 * radius:
        raise ValueError("grid too small for the pupil at this pitch; raise grid")
    u = (np.arange(grid) - grid // 2) * du
    ux, uy = np.meshgrid(u, u)
    pupil = (ux**2 + uy**2) <= radius**2
    k = 2.0 * math.pi / wavelength
    delta = 1.0 / card_m - 1.0 / wall_m

    def line(field: np.ndarray) -> np.ndarray:
        amplitude = np.fft.fftshift(np.fft.fft2(np.fft.ifftshift(field)))
        intensity = np.abs(amplitude) ** 2
        # rows summed (a line), fine columns binned into pixels around the centre pixel (an
        # odd ``oversample`` keeps the centre fine column in the middle of the centre pixel)
        profile = intensity.sum(axis=0)
        n = grid // oversample
        centre = grid // 2
        start = centre - (n // 2) * oversample - oversample // 2
        idx = (np.arange(n * oversample) + start) % grid
        return profile[idx].reshape(n, oversample).sum(axis=1)

    energy = line(pupil.astype(complex)).sum()
    card_line = line(pupil * np.exp(1j * k * 0.5 * delta * (ux**2 + uy**2))) / energy
    cols = np.flatnonzero(card_cols)
    card_on_left = cols[0] == 0
    edge = (cols[-1] + 0.5) if card_on_left else (cols[0] - 0.5)  # column of the edge
    wall_lines = np.empty((width, card_line.size))
    for col in range(width):
        crossing = col + ux * delta / pitch  # column where the ray crosses the card plane
        blocked = crossing < edge if card_on_left else crossing > edge
        wall_lines[col] = line((pupil & ~blocked).astype(complex)) / energy
    return wall_lines, card_line
