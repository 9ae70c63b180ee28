"""Intraocular scatter: the eye's glare spread function (CIE 146:2002) and the straylight parameter.

The CIE General Disability Glare equation (CIE 146:2002, Vos & van den Berg), valid for glare
angles ``0.1° ≤ θ ≤ 100°``, gives the equivalent veiling luminance ``L_veil`` (cd/m²) that a
point glare source producing the illuminance ``E_glare`` (lx) at the eye casts at angle ``θ``
(degrees) from it::

    L_veil / E_glare = 10 / θ³ + (5 / θ² + 0.1 p / θ) · F + 0.0025 p        [sr⁻¹]
    F = 1 + (A / 62.5)⁴

with age ``A`` (years) and pigmentation ``p`` (0 for very dark eyes, 0.5 brown, 1 blue-green
Caucasian eyes). Between 1° and 30° it is close to the age-adjusted Stiles–Holladay form
``10 (1 + (A/70)⁴) / θ²``. ``L_veil / E_glare`` is the glare spread function (GSF): the fraction
of the light entering the eye scattered into each steradian at angle ``θ``.

The straylight parameter
    ``s(θ) = θ² L_veil / E_glare`` (deg²/sr), reported by a clinical straylight meter as
    ``log₁₀ s``. The Oculus C-Quant measures it with a flickering ring 5°–10° from the test
    field (Franssen, Coppens & van den Berg 2006, IOVS 47:768), so vrr's ``log s`` is the ring's
    solid-angle mean of ``s(θ)`` over 5°–10° (:data:`METER_RING_DEG`).
A measured ``log s`` scales the GSF
    The age factor ``F`` multiplies the part of the equation that grows with age and with
    cataract (the wide-angle ``θ⁻²`` and ``p θ⁻¹`` terms, Vos & van den Berg's lens and wall
    straylight); the ``θ⁻³`` term (the optical tail near the PSF) and the fundus term do not.
    An age alone gives ``F = 1 + (A/62.5)⁴``: for ages 25 and 70, p = 0.5, ``log s`` 0.84 and
    1.18, near the C-Quant norms (about 0.9 and 1.25). A ``straylight_log_s`` at or below the
    norm of the stated age (or, with no age, of age 70) sets ``F`` so that the ring mean is
    ``10^log_s``. Above it, the excess is cataract straylight: the age's ``F`` plus an excess
    ``ΔF`` whose term flattens below 1°, ``(5/θ² + 0.1 p/θ) ΔF θ²/(θ² + 1°²)``. The meters
    measure at 3.5°–28° and the Stiles–Holladay form holds from 1°; a ``θ⁻²`` excess carried
    down to 0.1° would scatter more than all the light for ``log s`` 1.8 (vrr's assumption, not
    CIE's: it changes the veil only within about 2° of a source).
Scattered fraction
    ``∫ GSF(θ) dΩ = 2π ∫_{0.1°}^{100°} GSF(θ) sin θ dθ`` over the equation's domain: the
    share of the light that the eye spreads beyond 0.1° (:attr:`GlareSpread.scattered_fraction`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from vrr.checks import finite, non_negative, positive

__all__ = [
    "GlareSpread",
    "cie_general_deg_sr",
    "age_factor",
    "GSF_DOMAIN_DEG",
    "METER_RING_DEG",
    "MAX_PIGMENTATION",
    "DEFAULT_PIGMENTATION",
    "EXCESS_KNEE_DEG",
]

#: Glare angles over which the CIE General equation holds, degrees.
GSF_DOMAIN_DEG = (0.1, 100.0)
#: The straylight meter's test ring, degrees from its centre (Oculus C-Quant).
METER_RING_DEG = (5.0, 10.0)
#: Largest pigmentation factor accepted (CIE 146 uses 0 ... 1; very light eyes slightly above 1).
MAX_PIGMENTATION = 1.5
#: CIE 146's pigmentation of brown-eyed Caucasians, used when an eye file states none.
DEFAULT_PIGMENTATION = 0.5


def age_factor(age_years: float) -> float:
    """CIE 146's age factor ``F = 1 + (A / 62.5)⁴`` of the General equation."""
    return 1.0 + (non_negative(age_years, "age_years") / 62.5) ** 4


def cie_general_deg_sr(
    theta_deg: npt.ArrayLike, factor: float, pigmentation: float
) -> npt.NDArray[np.float64]:
    """``L_veil / E_glare`` of the CIE General equation at ``theta_deg`` (sr⁻¹; module notes).

    ``factor`` is ``F`` (:func:`age_factor` of an age, or fitted to a straylight value).
    Angles outside :data:`GSF_DOMAIN_DEG` are evaluated as written (no clipping): callers limit
    the domain.
    """
    theta = np.asarray(theta_deg, dtype=np.float64)
    p = pigmentation
    return 10.0 / theta**3 + (5.0 / theta**2 + 0.1 * p / theta) * factor + 0.0025 * p


def _ring_means(pigmentation: float) -> tuple[float, float]:
    """``(a, b)`` with the meter ring's mean ``s = a + b F`` (solid-angle weight ``θ dθ``)."""
    t1, t2 = METER_RING_DEG
    p = pigmentation
    area = (t2**2 - t1**2) / 2.0
    fixed = 10.0 * (t2 - t1) + 0.0025 * p * (t2**4 - t1**4) / 4.0
    scaled = 5.0 * (t2**2 - t1**2) / 2.0 + 0.1 * p * (t2**3 - t1**3) / 3.0
    return fixed / area, scaled / area


@lru_cache(maxsize=4)
def _log_gauss(n: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes (deg) and weights (rad) over the GSF domain in ``ln θ``.

    Cached, read-only: every :class:`vrr.Eye` with an age integrates its scattered fraction, and
    the 400 nodes cost ~50 ms to make.
    """
    x, w = np.polynomial.legendre.leggauss(n)
    lo, hi = (math.log(t) for t in GSF_DOMAIN_DEG)
    u = 0.5 * (hi - lo) * x + 0.5 * (hi + lo)
    theta = np.exp(u)
    weight = 0.5 * (hi - lo) * w * theta * (math.pi / 180.0)
    theta.setflags(write=False)
    weight.setflags(write=False)
    return theta, weight


#: Angle below which the cataract excess flattens (see the module notes), degrees.
EXCESS_KNEE_DEG = 1.0
#: Base age (years) of a straylight value given without an age.
_UNSTATED_AGE_YEARS = 70.0


def _ring_excess(pigmentation: float, n: int = 64) -> float:
    """The meter ring's mean of ``θ² (5/θ² + 0.1 p/θ) θ²/(θ² + knee²)`` (Gauss-Legendre)."""
    t1, t2 = METER_RING_DEG
    x, w = np.polynomial.legendre.leggauss(n)
    theta = 0.5 * (t2 - t1) * x + 0.5 * (t2 + t1)
    weight = 0.5 * (t2 - t1) * w * theta
    term = (5.0 + 0.1 * pigmentation * theta) * theta**2 / (theta**2 + EXCESS_KNEE_DEG**2)
    return float(np.sum(weight * term) / np.sum(weight))


@lru_cache(maxsize=16)
def _cdf_table(glare: GlareSpread) -> np.ndarray:
    """``(θ, CDF)`` of ``GSF 2π sin θ`` on 4096 log-spaced angles (trapezoids in ``ln θ``)."""
    theta = np.geomspace(*GSF_DOMAIN_DEG, 4096)
    density = glare.deg_sr(theta) * 2.0 * np.pi * np.sin(np.radians(theta)) * np.radians(theta)
    steps = 0.5 * (density[1:] + density[:-1]) * np.diff(np.log(theta))
    cdf = np.concatenate([[0.0], np.cumsum(steps)])
    table = np.stack([theta, cdf / cdf[-1]])
    table.setflags(write=False)
    return table


@dataclass(frozen=True)
class GlareSpread:
    """An eye's wide-angle scatter: the CIE General GSF, its age factor and a cataract excess.

    Made with :meth:`from_age` or :meth:`from_log_s` (or ``vrr.Eye(...).glare_spread``).

    Parameters
    ----------
    age_factor : float
        ``F`` of the module notes (``1 + (A/62.5)⁴`` for a normal eye of age ``A``), > 0.
    pigmentation : float, default 0.5
        CIE pigmentation ``p`` in ``[0, MAX_PIGMENTATION]``.
    cataract_factor : float, default 0
        The excess ``ΔF ≥ 0`` over the age's straylight (module notes).
    """

    age_factor: float
    pigmentation: float = DEFAULT_PIGMENTATION
    cataract_factor: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "age_factor", positive(self.age_factor, "age_factor"))
        excess = non_negative(self.cataract_factor, "cataract_factor")
        object.__setattr__(self, "cataract_factor", excess)
        p = non_negative(self.pigmentation, "pigmentation")
        if p > MAX_PIGMENTATION:
            raise ValueError(f"pigmentation must lie in [0, {MAX_PIGMENTATION:g}] (CIE 146: 0 "
                             f"very dark, 0.5 brown, 1 blue-green eyes), got {self.pigmentation!r}")
        object.__setattr__(self, "pigmentation", p)
        if self.scattered_fraction >= 1.0:
            raise ValueError(f"this straylight scatters {self.scattered_fraction:.0%} of the "
                             f"light beyond 0.1 deg (at most 100 %); lower straylight_log_s "
                             f"(a dense cataract reads about 1.9)")

    @classmethod
    def from_age(cls, age_years: float, pigmentation: float = DEFAULT_PIGMENTATION) -> GlareSpread:
        """The CIE normal eye of ``age_years``."""
        return cls(age_factor(age_years), pigmentation)

    @classmethod
    def from_log_s(cls, straylight_log_s: float, pigmentation: float = DEFAULT_PIGMENTATION,
                   age_years: float | None = None) -> GlareSpread:
        """The GSF whose straylight-meter reading is ``straylight_log_s`` (module notes).

        Raises
        ------
        ValueError
            If ``log s`` is below what the equation's fixed terms alone give (no positive
            ``F``), or above 3.
        """
        log_s = finite(straylight_log_s, "straylight_log_s")
        p = non_negative(pigmentation, "pigmentation")
        if log_s > 3.0:
            raise ValueError(f"straylight_log_s must be at most 3 (a dense cataract reads about "
                             f"2), got {straylight_log_s!r}")
        fixed, scaled = _ring_means(p)
        target = 10.0**log_s
        base = age_factor(_UNSTATED_AGE_YEARS if age_years is None else age_years)
        if target > fixed + scaled * base:
            return cls(base, p, (target - fixed - scaled * base) / _ring_excess(p))
        factor = (target - fixed) / scaled
        if factor <= 0.0:
            raise ValueError(f"straylight_log_s must be > {math.log10(fixed):.3f} (the CIE "
                             f"equation's age-independent straylight at p = {p:g}), "
                             f"got {straylight_log_s!r}")
        return cls(factor, p)

    def deg_sr(self, theta_deg: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``L_veil / E_glare`` at ``theta_deg`` (sr⁻¹); 0 outside :data:`GSF_DOMAIN_DEG`."""
        theta = np.asarray(theta_deg, dtype=np.float64)
        inside = (theta >= GSF_DOMAIN_DEG[0]) & (theta <= GSF_DOMAIN_DEG[1])
        t = np.where(inside, theta, 1.0)
        p = self.pigmentation
        value = cie_general_deg_sr(t, self.age_factor, p)
        if self.cataract_factor:
            knee = t**2 / (t**2 + EXCESS_KNEE_DEG**2)
            value = value + (5.0 / t**2 + 0.1 * p / t) * self.cataract_factor * knee
        return np.where(inside, value, 0.0)

    @property
    def straylight_log_s(self) -> float:
        """``log₁₀ s`` a straylight meter reads (the ring mean of ``θ² GSF``; module notes)."""
        fixed, scaled = _ring_means(self.pigmentation)
        excess = self.cataract_factor * _ring_excess(self.pigmentation)
        return math.log10(fixed + scaled * self.age_factor + excess)

    def sample_deg(self, u: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Scatter angles (deg) distributed as ``GSF(θ) 2π sin θ`` over 0.1°–100°, from
        uniform ``u`` in ``[0, 1)`` (inverse CDF, tabulated on 4096 log-spaced angles).

        For a renderer that scatters a ray with probability :attr:`scattered_fraction` (the
        ray-traced eye's hook; ``φ`` uniform): the rays then carry this GSF.
        """
        table = _cdf_table(self)
        return np.interp(np.asarray(u, dtype=np.float64), table[1], table[0])

    @property
    def scattered_fraction(self) -> float:
        """Share of the light spread beyond 0.1°: ``2π ∫ GSF sin θ dθ`` over 0.1°–100°."""
        theta, weight = _log_gauss()
        solid = 2.0 * math.pi * np.sin(np.radians(theta))
        return float(np.sum(weight * solid * self.deg_sr(theta)))
