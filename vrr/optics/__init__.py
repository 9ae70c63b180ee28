"""Eye optics: Zernike polynomials, wavefronts, eyes and their files.

The PSF engine (:mod:`vrr.optics.psf`) builds on these.
"""

from vrr.optics.chromatic import chromatic_difference_dpt, chromatic_refraction_dpt
from vrr.optics.eye import Eye, hofstetter_amplitude_dpt, load_eye
from vrr.optics.eyefile import preset_names, read_eye_file
from vrr.optics.wavefront import Wavefront, c20_um_to_defocus, defocus_to_c20_um

_PSF_NAMES = ("psf_rgb", "PSFInfo", "clear_cache", "cache_stats")

__all__ = [
    "Eye",
    "Wavefront",
    "load_eye",
    "read_eye_file",
    "preset_names",
    "hofstetter_amplitude_dpt",
    "chromatic_refraction_dpt",
    "chromatic_difference_dpt",
    "defocus_to_c20_um",
    "c20_um_to_defocus",
    *_PSF_NAMES,
]


def __getattr__(name: str):
    # the PSF engine imports scipy.fft (~0.3 s): load it only when asked for
    if name in _PSF_NAMES:
        from vrr.optics import psf as _psf

        return getattr(_psf, name)
    raise AttributeError(f"module 'vrr.optics' has no attribute {name!r}")
