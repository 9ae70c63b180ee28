"""Virtual eyes drawn from a normal population's aberration statistics (Thibos et al. 2002).

The table ``vrr/data/populations/thibos2002_6mm.csv`` holds the mean and standard deviation of
each OSA/ANSI Zernike coefficient (µm, 6 mm pupil, ``j = 3 … 27``) over the 200 normal, healthy,
cyclopleged eyes of the Indiana Aberration Study: L. N. Thibos, X. Hong, A. Bradley and X. Cheng,
"Statistical variation of aberration structure and image quality in a normal population of
healthy eyes", J. Opt. Soc. Am. A 19(12), 2329-2348 (2002), doi:10.1364/JOSAA.19.002329. Right
eyes were mirrored into left-eye orientation before averaging, so the sampled eyes are in that
orientation. Piston and tilt (``j = 0 … 2``) are not reported and are zero.

Sampling assumption
-------------------
Each coefficient is drawn **independently** from a normal distribution with the table's mean
and SD: ``c_j = mean_j + sd_j z_j``, ``z_j ~ N(0, 1)`` i.i.d. This reproduces every
coefficient's mean and variance but none of the correlations between coefficients: the
Indiana data have some (Thibos, Bradley & Hong, "A statistical model of the aberration structure
of normal, well-corrected eyes", Ophthalmic Physiol. Opt. 22, 427-433 (2002), model the vector
as a multivariate normal with a full covariance, e.g. defocus correlated with spherical
aberration), but that covariance matrix is not in the table, so it is not modelled here.

Eye ``i`` of a seed is the same whatever ``N`` is (the draws are made row by row), so a sweep
over 100 eyes and another over 2000 share their first 100 eyes.

A requested pupil smaller than 6 mm rescales each sampled 6 mm wavefront exactly
(:meth:`vrr.optics.wavefront.Wavefront.rescaled`); the coefficients at the new pupil are then
not distributed as the table says (they are the same eyes seen through a smaller pupil).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from vrr.checks import integer, positive
from vrr.io.csv_table import read_csv_table
from vrr.optics import zernike as zk
from vrr.optics.wavefront import Wavefront
from vrr.resources import data_dir

__all__ = ["THIBOS2002_FILE", "THIBOS2002_PUPIL_MM", "thibos2002_statistics", "sample_population"]

#: The packaged table (see the module notes for its source).
THIBOS2002_FILE = "populations/thibos2002_6mm.csv"
#: Pupil diameter the table's coefficients refer to, mm.
THIBOS2002_PUPIL_MM = 6.0


def thibos2002_statistics() -> tuple[
    npt.NDArray[np.int64], npt.NDArray[np.float64], npt.NDArray[np.float64]
]:
    """The table's ANSI indices ``j``, means and standard deviations (µm, 6 mm pupil).

    Each row's ``n, m`` is checked against ``j`` (OSA/ANSI), so a corrupted table is an error.
    """
    path = data_dir() / THIBOS2002_FILE
    table = read_csv_table(path, what="coefficient", columns="ansi_j,n,m,mean_um,sd_um")
    columns = [table.column((name,)) for name in ("ansi_j", "n", "m", "mean_um", "sd_um")]
    if table.header is None or None in columns:
        raise ValueError(f"{path}: header must name ansi_j, n, m, mean_um, sd_um")
    js, means, sds = [], [], []
    for line, cells in table.rows:
        j, n, m, mean, sd = (table.number(line, cells[c], name) for c, name in
                             zip(columns, ("ansi_j", "n", "m", "mean_um", "sd_um"), strict=True))
        if zk.ansi_to_nm(int(j)) != (int(n), int(m)):
            raise ValueError(f"{path}: line {line}: j = {j:g} is not (n, m) = ({n:g}, {m:g})")
        if sd < 0:
            raise ValueError(f"{path}: line {line}: sd_um must be >= 0, got {sd:g}")
        js.append(int(j))
        means.append(mean)
        sds.append(sd)
    return np.array(js, dtype=np.int64), np.array(means), np.array(sds)


def sample_population(
    count: int, *, seed: int, pupil_diameter_mm: float | None = None
) -> list[Wavefront]:
    """``count`` wavefronts sampled from the Thibos et al. (2002) statistics (module notes).

    Parameters
    ----------
    count : int
        Number of eyes, >= 1.
    seed : int
        Seed of :func:`numpy.random.default_rng`; the same seed gives the same eyes.
    pupil_diameter_mm : float, optional
        Pupil of the returned wavefronts, mm, at most 6 (default 6, the table's): each 6 mm
        sample is rescaled exactly to it.

    Returns
    -------
    list of Wavefront
        At ``wavelength_nm = 555`` (vrr's reference; the table states none).

    Raises
    ------
    ValueError
        For ``count < 1``, a non-integer seed, or a pupil larger than 6 mm (no extrapolation).
    """
    count = integer(count, "count", minimum=1)
    seed = integer(seed, "seed", minimum=0)
    pupil = THIBOS2002_PUPIL_MM if pupil_diameter_mm is None else positive(
        pupil_diameter_mm, "pupil_diameter_mm")
    if pupil > THIBOS2002_PUPIL_MM:
        raise ValueError(
            f"pupil_diameter_mm must be at most {THIBOS2002_PUPIL_MM:g} (the table's pupil; a "
            f"wavefront cannot be extrapolated), got {pupil:g}"
        )
    js, means, sds = thibos2002_statistics()
    draws = means + sds * np.random.default_rng(seed).standard_normal((count, js.size))
    eyes = []
    for row in draws:
        wavefront = Wavefront(dict(zip(js.tolist(), row.tolist(), strict=True)),
                              THIBOS2002_PUPIL_MM)
        eyes.append(wavefront.rescaled(pupil))
    return eyes
