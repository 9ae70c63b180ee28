"""Pupil diameter from the adapting luminance: Watson & Yellott's (2012) unified formula.

Watson, A. B. & Yellott, J. I. (2012), "A unified formula for light-adapted pupil size",
Journal of Vision 12(10):12. With the corneal flux density ``F = L a M(e)`` (luminance ``L``
in cd/m², field area ``a`` in deg², ``M(1) = 0.1`` for one eye, ``M(2) = 1`` for both), the
Stanley–Davies diameter::

    D_SD = 7.75 − 5.75 · (F/846)^0.41 / ((F/846)^0.41 + 2)          [mm]

and the age ``y`` (years) adjustment about the reference age ``y0 = 28.58``::

    D_U = D_SD + (y − y0) · (0.02132 − 0.009562 · D_SD)

vrr takes ``L`` as the mean luminance of the frame (light sources included: the pupil responds
to the flux at the cornea) and ``a`` as the frame's field, seen with both eyes.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from vrr.checks import integer, non_negative, positive

__all__ = ["unified_pupil_mm", "luminance_cd_m2", "REFERENCE_AGE_YEARS"]

#: Watson & Yellott's reference age: no age adjustment at it.
REFERENCE_AGE_YEARS = 28.58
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
