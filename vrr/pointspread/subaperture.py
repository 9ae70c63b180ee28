"""Sub-aperture PSFs: the geometric PSF split by where in the pupil its rays pass.

The pupil's bounding square is cut into ``g × g`` cells; the rays through cell ``a`` (the same
jittered, apodised ray grid as :mod:`vrr.pointspread.geometric`, each sent to ``s = +∇W(u)``)
make that sub-aperture's PSF ``K_a``, normalised to 1, with weight ``π_a`` its share of the
light. ``Σ_a π_a K_a`` is the full geometric PSF. A layered composite run once per
sub-aperture (each with its own, smaller and shifted, PSFs) and summed with the weights
approaches exact partial occlusion as ``g`` grows: within a small sub-aperture, what a nearer
surface hides hardly depends on where the ray passes (:func:`vrr.layered.simulate`,
``subapertures=``).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from vrr.optics.pupil import stiles_crawford_amplitude
from vrr.pointspread.geometric import jittered_axes, splat
from vrr.pointspread.polynomial import TensorPolynomial
from vrr.pointspread.request import PSFRequest
from vrr.units import ARCMIN_RAD

__all__ = ["subaperture_psfs"]

#: Rays per sub-aperture cell side (the cell's own grid is this many samples across).
RAYS_PER_CELL_SIDE = 160


def subaperture_psfs(
    optics,
    *,
    defocus_dpt: float,
    grid: int,
    size_px: int,
    pitch_arcmin: float = 0.5,
    seed: int = 0,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Weights ``(K,)`` and PSFs ``(K, size_px, size_px)`` of the ``grid × grid`` sub-apertures.

    Parameters
    ----------
    optics : Wavefront or Eye
        As :func:`vrr.psf` (an Eye at its reference wavelength).
    defocus_dpt : float
        Vergence error, D.
    grid : int
        Cells per side of the pupil's square (``grid = 1``: the whole pupil).
    size_px : int
        Odd side of each PSF, pixels (as the full PSF's).

    Returns
    -------
    weights : (K,) float64
        Each non-empty sub-aperture's share of the light (summing to 1).
    psfs : (K, n, n) float64
        Each normalised to 1, in the patient's view (as :func:`vrr.psf`).
    """
    if size_px % 2 == 0 or size_px < 1:
        raise ValueError(f"size_px must be odd and >= 1, got {size_px}")
    request = PSFRequest.from_optics(optics, defocus_dpt=defocus_dpt, pitch_arcmin=pitch_arcmin,
                                     method="geometric", size_px=size_px)
    poly = TensorPolynomial(request.wavefront)
    radius = poly.radius_mm
    pitch = pitch_arcmin * ARCMIN_RAD
    cells = grid * RAYS_PER_CELL_SIDE
    x, y = jittered_axes(radius, cells, np.random.default_rng(seed))
    gx, gy = poly.grid_slopes(x, y)  # [iy, ix]
    r2 = x[None, :] ** 2 + y[:, None] ** 2
    inside = r2 <= radius * radius
    weight = np.ones_like(r2)
    if request.stiles_crawford_rho > 0.0:
        weight = stiles_crawford_amplitude(r2, request.stiles_crawford_rho) ** 2
    cell = (np.arange(cells) // RAYS_PER_CELL_SIDE)
    label = cell[:, None] * grid + cell[None, :]
    centre = size_px // 2
    total = float(weight[inside].sum())
    weights, psfs = [], []
    for a in range(grid * grid):
        keep = inside & (label == a)
        if not keep.any():
            continue
        image = np.zeros(size_px * size_px)
        splat(image, centre + gy[keep] / pitch, centre + gx[keep] / pitch, weight[keep], size_px)
        image = image.reshape(size_px, size_px)
        light = float(image.sum())
        weights.append(float(weight[keep].sum()) / total)
        # OSA-ordered [s_y, s_x] -> patient's view: both axes flipped, as vrr.psf; a field
        # too small for this sub-aperture's rays leaves its PSF empty
        psfs.append(image[::-1, ::-1] / (light if light > 0.0 else 1.0))
    w = np.array(weights)
    return w / w.sum(), np.ascontiguousarray(np.stack(psfs))

