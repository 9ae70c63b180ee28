"""Geometric-plus-diffraction PSF kernel: the ray histogram convolved with the pupil's Airy.

Where the blur is many times the diffraction scale the wave PSF is, to a good approximation,
the pupil's slope histogram (where each part of the pupil sends its light,
:mod:`~vrr.pointspread.geometric`) blurred by the diffraction pattern of the clear pupil
(Airy, with the same Stiles-Crawford apodisation). What the approximation misses is the Fresnel
ringing of the blur's edge; ``vrr bench psf`` measures its L1 error against the converged wave
PSF, and :func:`vrr.pointspread.choose_method` picks this kernel only where that error is small.
Its cost grows with the blur's area only through the rays splatted (a fixed number per pixel
of the blur disk) and one FFT convolution, where the wave method's grows with the area times
the square of the pupil sampling.

The diffraction pattern is a wave PSF of the aberration-free pupil (:func:`diffraction_kernel`),
memoised per pupil, wavelength, apodisation, pitch and tolerance: every plane of an eye shares
it.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from vrr.pointspread.geometric import geometric_intensity
from vrr.pointspread.polynomial import TensorPolynomial

__all__ = ["RAYS_PER_PIXEL", "MIN_RAYS", "diffraction_kernel", "hybrid_intensity"]

#: Rays per pixel of the blur disk. The stratified (jittered-grid) histogram's noise at 4 rays
#: per pixel is about 1e-2 in L1 once the diffraction pattern smooths it (``vrr bench psf``).
RAYS_PER_PIXEL = 4
#: Fewest rays (a small blur still gets a well-filled histogram).
MIN_RAYS = 20_000


@lru_cache(maxsize=64)
def diffraction_kernel(
    pupil_diameter_mm: float,
    wavelength_nm: float,
    rho_per_mm2: float,
    pitch_arcmin: float,
    tolerance: float,
) -> tuple[np.ndarray, float]:
    """The clear pupil's pixel-integrated PSF (patient's view, sums to 1) and its light outside.

    Read-only; memoised (a pure function of its arguments) so the planes of an eye share it.
    """
    from vrr.optics.wavefront import Wavefront
    from vrr.pointspread.engine import evaluate
    from vrr.pointspread.request import PSFRequest

    request = PSFRequest(
        Wavefront({}, pupil_diameter_mm, wavelength_nm),
        stiles_crawford_rho=rho_per_mm2,
        pitch_arcmin=pitch_arcmin,
        method="wave",
        tolerance=tolerance,
    )
    image, info = evaluate(request)
    image.flags.writeable = False
    return image, info.energy_outside


def hybrid_intensity(
    poly: TensorPolynomial,
    *,
    n_px: int,
    pitch_rad: float,
    n_samples: int,
    kernel: np.ndarray,
    rho_per_mm2: float = 0.0,
) -> tuple[np.ndarray, float, int]:
    """Ray histogram of ``n_px - kernel_side + 1`` pixels convolved with ``kernel``.

    Returns the ``n_px × n_px`` intensity (``[s_y, s_x]``, OSA axes), the fraction of the rays'
    weight inside the histogram's field and the rays traced. ``kernel`` is in the patient's
    view; the histogram is in OSA order, so the kernel is flipped on both axes to match.
    """
    side = n_px - kernel.shape[0] + 1
    histogram, inside, rays = geometric_intensity(
        poly, n_px=side, pitch_rad=pitch_rad, n_samples=n_samples, rho_per_mm2=rho_per_mm2
    )
    import scipy.signal  # ~1 s to import; only this kernel needs it

    image = scipy.signal.fftconvolve(histogram, kernel[::-1, ::-1], mode="full")
    return image, inside, rays
