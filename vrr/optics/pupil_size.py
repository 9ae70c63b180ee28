"""Pupil diameter from the adapting luminance: Watson & Yellott's (2012) unified formula.

Watson, A. B. & Yellott, J. I. (2012), "A unified formula for light-adapted pupil size",
Journal of Vision 12(10):12. With the corneal flux density ``F = L a M(e)`` (luminance ``L``
in cd/m², field area ``a`` in deg², ``M(1) = 0.1`` for one eye, ``M(2) = 1`` for both), the
Stanley–Davies diameter::

    D_SD = 7.75 − 5.75 · (F/846)^0.41 / ((F/846)^0.41 + 2)          [mm]

and the age ``y`` (years) adjustment about the reference age ``y0 = 28.58``::

    D_U = D_SD + (y − y0) · (0.02132 − 0.009562 · D_SD)

vrr takes ``L`` as the mean luminance of the frame (light sources included: the pupil responds
to the flux at the cornea) or a stated adapting luminance, and ``a`` as the frame's field, seen
with both eyes (:func:`adapting_luminance_cd_m2`). :func:`adapted_pupil` is the rule every
``--pupil auto`` applies (``vrr simulate``, ``vrr render`` through the eye, the night figure):
the unified diameter for the eye's age, capped at the eye's measured pupil, where its
wavefront ends.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from vrr.checks import integer, non_negative, positive

__all__ = ["unified_pupil_mm", "luminance_cd_m2", "adapting_luminance_cd_m2", "adapted_pupil",
           "frame_field_deg2", "AdaptedPupil", "REFERENCE_AGE_YEARS", "UNITS_CD_M2"]

#: Watson & Yellott's reference age: no age adjustment at it.
REFERENCE_AGE_YEARS = 28.58
#: The ``vrr.units`` value of colour in cd/m² (an EXR's attribute, a scene's ``units`` default).
UNITS_CD_M2 = "cd/m^2"
#: Rec. 709 / sRGB luminance weights of linear R, G, B.
_LUMA = np.array([0.2126, 0.7152, 0.0722])


def luminance_cd_m2(rgb: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Luminance ``Y`` of linear RGB in cd/m² (``(…, 3)`` → ``(…)``; Rec. 709 weights)."""
    image = np.asarray(rgb, dtype=np.float64)
    if image.shape[-1:] != (3,):
        raise ValueError(f"rgb must end in 3 colour channels, got shape {image.shape}")
    return image @ _LUMA


def unified_pupil_mm(luminance_cd_m2: float, field_deg2: float, age_years: float | None = None,
                     *, eyes: int = 2) -> float:
    """Watson & Yellott's (2012) light-adapted pupil diameter, mm (module notes).

    Parameters
    ----------
    luminance_cd_m2 : float
        Adapting luminance, cd/m², ≥ 0.
    field_deg2 : float
        Area of the adapting field, deg², > 0.
    age_years : float, optional
        Age; ``None`` is the reference age 28.58 (no adjustment).
    eyes : {1, 2}
        One eye or both.
    """
    luminance = non_negative(luminance_cd_m2, "luminance_cd_m2")
    area = positive(field_deg2, "field_deg2")
    n_eyes = integer(eyes, "eyes", minimum=1)
    if n_eyes > 2:
        raise ValueError(f"eyes must be 1 or 2, got {eyes!r}")
    age = REFERENCE_AGE_YEARS if age_years is None else non_negative(age_years, "age_years")
    flux = luminance * area * (0.1 if n_eyes == 1 else 1.0)
    term = (flux / 846.0) ** 0.41
    d_sd = 7.75 - 5.75 * term / (term + 2.0)
    return float(d_sd + (age - REFERENCE_AGE_YEARS) * (0.02132 - 0.009562 * d_sd))


def adapting_luminance_cd_m2(rgb: npt.ArrayLike | None = None, *, units: str | None = None,
                             stated_cd_m2: float | None = None, what: str = "the input",
                             hint: str = "give --adapting CD_M2 or --pupil MM"
                             ) -> tuple[float, str]:
    """The adapting luminance of ``--pupil auto``, cd/m², and where it came from.

    ``stated_cd_m2`` (``--adapting``) when given; else the mean luminance of ``rgb`` when its
    ``units`` are :data:`UNITS_CD_M2`.

    Raises
    ------
    ValueError
        When neither is known (colour not in cd/m² and nothing stated), naming ``what``.
    """
    if stated_cd_m2 is not None:
        return non_negative(stated_cd_m2, "--adapting"), "stated"
    if units != UNITS_CD_M2 or rgb is None:
        raise ValueError(f"--pupil auto needs the adapting luminance: {what} is not in cd/m^2 "
                         f"(vrr.units, as 'vrr render night-road' writes); {hint}")
    mean = float(np.mean(luminance_cd_m2(rgb)))
    if not math.isfinite(mean):
        raise ValueError(f"--pupil auto: the mean luminance of {what} is {mean} (inf or NaN "
                         f"pixels); {hint}")
    return mean, "mean"


@dataclass(frozen=True)
class AdaptedPupil:
    """The pupil :func:`adapted_pupil` chose, with what it was chosen from."""

    pupil_diameter_mm: float  #: the viewing pupil (the unified one, capped at the measured)
    unified_mm: float  #: Watson & Yellott's diameter before the cap
    adapting_cd_m2: float
    field_deg2: float
    age_years: float | None
    source: str  #: where the adapting luminance came from: "stated", or the frame's "mean"

    def describe(self) -> str:
        """One line: ``5.83 mm (Watson & Yellott 2012: ...)``."""
        age = ("reference age 28.58" if self.age_years is None else f"age {self.age_years:g}")
        capped = ("" if self.pupil_diameter_mm == self.unified_mm else
                  f"; capped at the measured {self.pupil_diameter_mm:g} mm")
        return (f"{self.unified_mm:.2f} mm (Watson & Yellott 2012: {self.source} luminance "
                f"{self.adapting_cd_m2:.3g} cd/m^2 over {self.field_deg2:.0f} deg^2, both eyes, "
                f"{age}{capped})")


def frame_field_deg2(height_px: int, width_px: int, pitch_arcmin: float) -> float:
    """The field of a frame of ``height_px × width_px`` pixels at ``pitch_arcmin``, deg²
    (the ``a`` of :func:`unified_pupil_mm`)."""
    return height_px * width_px * (pitch_arcmin / 60.0) ** 2


def adapted_pupil(eye, adapting_cd_m2: float, field_deg2: float, *, source: str = "stated",
                  warn: bool = True) -> AdaptedPupil:
    """``--pupil auto``'s viewing pupil for ``eye`` (a :class:`vrr.Eye`): Watson & Yellott's
    diameter for its age (:func:`unified_pupil_mm`), capped at its measured pupil.

    Warns
    -----
    UserWarning
        With ``warn``, when the cap applies (the eye's wavefront is not known beyond it).
    """
    unified = unified_pupil_mm(adapting_cd_m2, field_deg2, eye.age_years)
    measured = eye.wavefront.pupil_diameter_mm
    if unified > measured and warn:
        warnings.warn(f"--pupil auto gives {unified:.2f} mm, larger than the eye's measured "
                      f"{measured:g} mm; simulating at {measured:g} mm", stacklevel=2)
    return AdaptedPupil(min(unified, measured), unified, float(adapting_cd_m2),
                        float(field_deg2), eye.age_years, source)
