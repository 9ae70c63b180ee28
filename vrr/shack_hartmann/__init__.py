"""Hartmann-Shack aberrometry input: spot images to slopes to a Zernike :class:`Wavefront`.

The pipeline of RAYS (Barsky et al.): centroid each lenslet's spot against a reference image
of a flat wavefront (:mod:`~vrr.shack_hartmann.spots`), turn the displacements into slopes,
fit OSA/ANSI Zernike coefficients by modal least squares with lenslet-averaged gradients
(:mod:`~vrr.shack_hartmann.fit`); :mod:`~vrr.shack_hartmann.images` runs the whole chain on a
spot image and its reference, :mod:`~vrr.shack_hartmann.slope_files` reads and writes slope CSV
files, and :mod:`~vrr.shack_hartmann.synth` is the forward model.
"""

from vrr.shack_hartmann.fit import MAX_CONDITION, FitReport, fit_slopes, slope_matrix
from vrr.shack_hartmann.images import fit_images, read_spot_image, write_spot_image
from vrr.shack_hartmann.slope_files import read_slopes_csv, write_slopes_csv
from vrr.shack_hartmann.spots import Detection, centroid, find_spots
from vrr.shack_hartmann.synth import lenslet_grid, lenslet_slopes, synthesize_spots

__all__ = [
    "fit_slopes",
    "fit_images",
    "find_spots",
    "centroid",
    "Detection",
    "synthesize_spots",
    "lenslet_grid",
    "lenslet_slopes",
    "slope_matrix",
    "read_spot_image",
    "write_spot_image",
    "read_slopes_csv",
    "write_slopes_csv",
    "FitReport",
    "MAX_CONDITION",
]
