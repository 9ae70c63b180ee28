"""The numbers of one eye's optics figure (``vrr psf``): PSFs, MTFs, EE(1′), through-focus Strehl.

:func:`eye_numbers` computes them with the public engine (:func:`vrr.psf`) and
:func:`vrr.optics.strehl.strehl_ratio`; :func:`write_numbers_csv` writes them as one tidy table
(``quantity, defocus_dpt, abscissa, unit, value``) and :func:`psf_stack` as one array
``(k, n, n)`` (the PSFs at the requested defocus values, each centred in the largest field).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from vrr.checks import finite, positive
from vrr.figures.metrics import MTF_PAD_PX, cutoff_cpd, encircled_energy, radial_mtf
from vrr.io.atomic import atomic_path
from vrr.optics.eye import Eye
from vrr.optics.strehl import strehl_ratio
from vrr.optics.wavefront import Wavefront

__all__ = ["EyeNumbers", "eye_numbers", "write_numbers_csv", "psf_stack", "EE_RADIUS_ARCMIN",
           "THROUGH_FOCUS_STEP_DPT"]

#: Radius of the encircled energy reported, arcmin (about the 20/20 letter's stroke width).
EE_RADIUS_ARCMIN = 1.0
#: Spacing of the through-focus curve, D (each point is one pupil integral, about 0.1 s).
THROUGH_FOCUS_STEP_DPT = 0.1
#: How far the through-focus curve runs beyond the requested defocus values, D.
_THROUGH_FOCUS_MARGIN_DPT = 0.5


@dataclass
class EyeNumbers:
    """Everything ``vrr psf`` draws for one eye (see :func:`eye_numbers`)."""

    eye: Eye
    wavelength_nm: float
    pitch_arcmin: float
    defocus_dpt: list[float]
    psfs: list[npt.NDArray[np.float64]]
    methods: list[str]
    ee: list[float]
    mtf_frequency_cpd: npt.NDArray[np.float64]
    mtfs: list[npt.NDArray[np.float64]]
    diffraction_mtf: npt.NDArray[np.float64]
    cutoff_cpd: float
    through_focus_dpt: npt.NDArray[np.float64]
    strehl: npt.NDArray[np.float64]


def eye_numbers(
    eye: Eye,
    defocus_dpt: list[float],
    *,
    wavelength_nm: float | None = None,
    pitch_arcmin: float = 0.5,
    through_focus: bool = True,
) -> EyeNumbers:
    """PSFs, radial MTFs and EE(1′) at each defocus, and Strehl through focus, for ``eye``.

    Parameters
    ----------
    eye : Eye
        The eye, at its viewing pupil (chromatic shift and Stiles-Crawford included).
    defocus_dpt : list of float
        Effective vergence errors ``Δ`` (:meth:`Eye.defocus_dpt`), D; at least one.
    wavelength_nm : float, optional
        Default the eye's reference wavelength.
    pitch_arcmin : float, default 0.5
        PSF pixel pitch, arcmin.
    through_focus : bool, default True
        Compute the Strehl ratio through focus (else ``strehl`` is empty).

    Notes
    -----
    The diffraction limit is the MTF of the same pupil without aberrations computed the same
    way (same pixels, same wavelength), so the two curves differ only by the aberrations.
    """
    import vrr

    if not isinstance(eye, Eye):
        raise ValueError(f"eye must be a vrr.Eye, got {type(eye).__name__}")
    values = [finite(d, "defocus_dpt") for d in defocus_dpt]
    if not values:
        raise ValueError("defocus_dpt needs at least one value")
    wavelength = eye.reference_wavelength_nm if wavelength_nm is None else positive(
        wavelength_nm, "wavelength_nm")
    pitch = positive(pitch_arcmin, "pitch_arcmin")
    psfs, methods, ee = [], [], []
    for delta in values:
        image, info = vrr.psf(eye, defocus_dpt=delta, wavelength_nm=wavelength,
                              pitch_arcmin=pitch, return_info=True)
        psfs.append(image)
        methods.append(info.method)
        ee.append(encircled_energy(image, pitch, EE_RADIUS_ARCMIN))
    clear = vrr.psf(Wavefront({}, eye.pupil_diameter_mm, wavelength), pitch_arcmin=pitch,
                    method="wave")
    # one transform size for every curve, so they share the frequency axis they are drawn on
    # (a PSF wider than MTF_PAD_PX would otherwise get a longer one)
    size = max([MTF_PAD_PX, clear.shape[0]] + [p.shape[0] for p in psfs])
    frequency, diffraction = radial_mtf(clear, pitch, size_px=size)
    mtfs = [radial_mtf(image, pitch, size_px=size)[1] for image in psfs]
    low = min(values) - _THROUGH_FOCUS_MARGIN_DPT
    high = max(values) + _THROUGH_FOCUS_MARGIN_DPT
    steps = int(math.ceil((high - low) / THROUGH_FOCUS_STEP_DPT)) if through_focus else -1
    grid = np.round(low + THROUGH_FOCUS_STEP_DPT * np.arange(steps + 1), 9)
    strehl = np.array([
        strehl_ratio(eye.wavefront_at(float(d), wavelength),
                     stiles_crawford_rho=eye.stiles_crawford_rho)
        for d in grid
    ], dtype=np.float64)
    return EyeNumbers(
        eye=eye, wavelength_nm=wavelength, pitch_arcmin=pitch, defocus_dpt=values, psfs=psfs,
        methods=methods, ee=ee, mtf_frequency_cpd=frequency, mtfs=mtfs,
        diffraction_mtf=diffraction, cutoff_cpd=cutoff_cpd(eye.pupil_diameter_mm, wavelength),
        through_focus_dpt=grid, strehl=strehl,
    )


def psf_stack(numbers: EyeNumbers) -> npt.NDArray[np.float64]:
    """The PSFs as one ``(k, n, n)`` float64 array, each centred in the largest field."""
    n = max(p.shape[0] for p in numbers.psfs)
    stack = np.zeros((len(numbers.psfs), n, n))
    for k, image in enumerate(numbers.psfs):
        start = (n - image.shape[0]) // 2
        stack[k, start:start + image.shape[0], start:start + image.shape[0]] = image
    return stack


def write_numbers_csv(numbers: EyeNumbers, path: Path) -> Path:
    """One tidy table: EE, radial MTF (to Nyquist) and its diffraction limit, Strehl."""
    rows: list[tuple[str, float | str, float | str, str, float]] = []
    for delta, ee in zip(numbers.defocus_dpt, numbers.ee, strict=True):
        rows.append(("ee", delta, EE_RADIUS_ARCMIN, "radius_arcmin", ee))
    for delta, curve in zip(numbers.defocus_dpt, numbers.mtfs, strict=True):
        rows += [("mtf", delta, float(f), "cycles_per_degree", float(m))
                 for f, m in zip(numbers.mtf_frequency_cpd, curve, strict=True)]
    rows += [("mtf_diffraction_limit", "", float(f), "cycles_per_degree", float(m))
             for f, m in zip(numbers.mtf_frequency_cpd, numbers.diffraction_mtf, strict=True)]
    rows += [("strehl", float(d), "", "", float(s))
             for d, s in zip(numbers.through_focus_dpt, numbers.strehl, strict=True)]
    with atomic_path(path) as temp, open(temp, "w", newline="") as handle:
        writer = csv.writer(handle)
        handle.write(f"# vrr psf: eye {numbers.eye.name or '?'}, pupil "
                     f"{numbers.eye.pupil_diameter_mm:g} mm, {numbers.wavelength_nm:g} nm, "
                     f"pitch {numbers.pitch_arcmin:g} arcmin\n")
        writer.writerow(("quantity", "defocus_dpt", "abscissa", "unit", "value"))
        for quantity, delta, x, unit, value in rows:
            writer.writerow((quantity, _text(delta), _text(x), unit, repr(float(value))))
    return path


def _text(value: float | str) -> str:
    return value if isinstance(value, str) else repr(round(float(value), 10))
