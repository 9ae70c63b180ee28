"""Eye optics: Zernike polynomials, wavefronts, prescriptions, eyes, the pupil, eye files.

The first step of the pipeline; the PSF engine (:mod:`vrr.pointspread`) builds on it. Modules:
:mod:`~vrr.optics.zernike` (OSA/ANSI polynomials), :mod:`~vrr.optics.wavefront` (the
:class:`Wavefront` and vrr's sign conventions, stated once), :mod:`~vrr.optics.prescription`
(spectacle prescriptions and power vectors), :mod:`~vrr.optics.eye` (an :class:`Eye`: viewing
pupil, focusing, chromatic aberration), :mod:`~vrr.optics.chromatic` (Thibos's chromatic eye),
:mod:`~vrr.optics.pupil` (Stiles-Crawford apodisation, disk quadrature),
:mod:`~vrr.optics.strehl` (the Strehl ratio from the pupil integral) and
:mod:`~vrr.optics.eyefile` (TOML/CSV eye files and the presets) and
:mod:`~vrr.optics.population` (virtual eyes sampled from Thibos et al. 2002's statistics) and
:mod:`~vrr.optics.scatter` (intraocular scatter: the CIE 146 glare spread function) and
:mod:`~vrr.optics.pupil_size` (the pupil from the adapting luminance, Watson & Yellott 2012) and
:mod:`~vrr.optics.line_of_sight` (where the eye's aberrations move the image, and the eye for
an input rendered along that line).
"""

from vrr.optics.chromatic import chromatic_difference_dpt, chromatic_refraction_dpt
from vrr.optics.eye import Eye, hofstetter_amplitude_dpt
from vrr.optics.eyefile import eye_to_toml, load_eye, preset_names, read_eye_file, write_eye_file
from vrr.optics.line_of_sight import eye_for_shifted_view, line_of_sight_arcmin
from vrr.optics.pupil import disk_quadrature, stiles_crawford_amplitude
from vrr.optics.scatter import GlareSpread
from vrr.optics.strehl import marechal_strehl, strehl_ratio
from vrr.optics.wavefront import Wavefront, c20_um_to_defocus, defocus_to_c20_um

__all__ = [
    "Eye",
    "Wavefront",
    "load_eye",
    "read_eye_file",
    "write_eye_file",
    "eye_to_toml",
    "preset_names",
    "hofstetter_amplitude_dpt",
    "chromatic_refraction_dpt",
    "chromatic_difference_dpt",
    "defocus_to_c20_um",
    "c20_um_to_defocus",
    "disk_quadrature",
    "stiles_crawford_amplitude",
    "strehl_ratio",
    "marechal_strehl",
    "GlareSpread",
    "line_of_sight_arcmin",
    "eye_for_shifted_view",
]
