"""Longitudinal chromatic aberration of the human eye.

The "chromatic eye" of Thibos, Ye, Zhang & Bradley (1992, Applied Optics 31:3594), fitted to
measurements of many eyes: the refractive error at wavelength ``λ`` (µm) is

    Rx(λ) = p − q / (λ − c),   p = 1.68524, q = 0.63346, c = 0.21410,

in dioptres, with the usual sign of a refraction (negative = myopic: the eye is too strong for
that wavelength). vrr only uses differences relative to the wavefront's reference wavelength:
relative to 550 nm the eye is about 0.80 D myopic at 450 nm and 0.43 D hyperopic at 650 nm.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["chromatic_refraction_dpt", "chromatic_difference_dpt"]

_P = 1.68524
_Q = 0.63346
_C_UM = 0.21410

#: Wavelength range over which the fit was made and vrr accepts wavelengths, nm.
WAVELENGTH_RANGE_NM = (380.0, 800.0)


def _check_wavelength(wavelength_nm: npt.ArrayLike, name: str) -> np.ndarray:
    values = np.asarray(wavelength_nm, dtype=np.float64)
    low, high = WAVELENGTH_RANGE_NM
    if not np.all(np.isfinite(values)) or np.any(values < low) or np.any(values > high):
        raise ValueError(f"{name} must lie in [{low:g}, {high:g}] nm, got {wavelength_nm!r}")
    return values


def chromatic_refraction_dpt(wavelength_nm: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Thibos et al. (1992) refractive error of the chromatic eye at ``wavelength_nm``, D."""
    wavelength_um = _check_wavelength(wavelength_nm, "wavelength_nm") * 1e-3
    return _P - _Q / (wavelength_um - _C_UM)


def chromatic_difference_dpt(
    wavelength_nm: npt.ArrayLike, reference_nm: float
) -> npt.NDArray[np.float64]:
    """Refraction at ``wavelength_nm`` minus refraction at ``reference_nm``, D.

    Negative means the eye is more myopic at that wavelength than at the reference (short
    wavelengths). As a vergence error (see :mod:`vrr.optics.wavefront`) this difference adds
    directly to ``Δ``: a myopic shift acts like an object farther than the focus.
    """
    _check_wavelength(reference_nm, "reference wavelength_nm")
    return chromatic_refraction_dpt(wavelength_nm) - chromatic_refraction_dpt(reference_nm)
