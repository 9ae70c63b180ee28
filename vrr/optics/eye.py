"""A person's eye for simulation: wavefront, viewing pupil, focusing, chromatic, Stiles-Crawford.

Focusing
--------
vrr simulates an object at distance ``d`` seen while the eye focuses at distance ``f``. The
quantity every PSF is computed from is the *effective vergence error* ``Δ_eff`` (dioptres,
positive when the object is effectively nearer than the plane in focus), returned by
:meth:`Eye.defocus_dpt`; :meth:`Eye.wavefront_at` then sets ``c(2,0) = -Δ_eff R^2 / (4 sqrt 3)``
plus the chromatic shift, keeping every other coefficient as measured.

``focusing="ideal"`` (the RAYS tuned lens)
    The eye's own defocus ``c(2,0)`` is nulled at ``f`` at the reference wavelength:
    ``Δ_eff = 1/d − 1/f``. Astigmatism and higher orders stay. Nulling ``c(2,0)`` is the
    minimum-RMS focus.
``focusing="natural"``
    The eye's own refraction (Zernike refraction ``M = -4 sqrt 3 c(2,0) / R^2`` over the
    viewing pupil) plus accommodation ``A`` clamped to ``[0, amplitude]``. The eye is sharp at
    proximity ``A − M``; it accommodates ``A = clamp(1/f + M, 0, amplitude)``, and
    ``Δ_eff = 1/d − (A − M)``. The amplitude is ``accommodation_amplitude_dpt`` or, from
    ``age_years``, Hofstetter's average ``18.5 − 0.3 · age`` (never below 0). Focusing at
    infinity with no accommodation reproduces the measured wavefront.

Chromatic aberration
--------------------
``chromatic`` is one of :data:`CHROMATIC_MODES`:

``"luminance"`` (default)
    What a person perceives: the eye's longitudinal chromatic aberration (Thibos et al. 1992,
    :mod:`vrr.optics.chromatic`) blurs the image, but the PSF engine puts one polychromatic,
    photopic-weighted (CIE V(λ)) PSF in all three colour channels, so a grey scene stays grey
    and only the sharpness loss the LCA causes is shown. People do not see their own LCA as
    colour fringes (sparse short-wavelength cones and neural compensation).
``"retinal"``
    The physical retinal image: each sRGB channel gets its own PSF through its wavelengths,
    with their chromatic defocus (the colour fringes of the optical image, for scientists).
``"none"``
    No chromatic aberration: every wavelength focuses as the reference wavelength.

``True`` means ``"retinal"`` and ``False`` means ``"none"`` (vrr 0.2's boolean). With
``"luminance"`` or ``"retinal"`` :meth:`Eye.wavefront_at` adds the chromatic-eye refraction
difference relative to the wavefront's wavelength to ``Δ_eff``.

Stiles-Crawford: the retina accepts light through pupil radius ``r`` (mm) with relative
efficiency ``10^(-ρ r^2)`` (:mod:`vrr.optics.pupil`); :meth:`Eye.pupil_amplitude` is the
eye's pupil function's modulus.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from vrr.checks import finite, non_negative, one_of, positive
from vrr.optics.chromatic import chromatic_difference_dpt
from vrr.optics.pupil import stiles_crawford_amplitude
from vrr.optics.scatter import DEFAULT_PIGMENTATION, GlareSpread
from vrr.optics.wavefront import Wavefront, c20_um_to_defocus, defocus_to_c20_um

__all__ = ["Eye", "FOCUSING_MODES", "CHROMATIC_MODES", "chromatic_mode", "hofstetter_amplitude_dpt"]

FOCUSING_MODES = ("ideal", "natural")
#: How the eye's chromatic aberration is shown; see the module notes.
CHROMATIC_MODES = ("luminance", "retinal", "none")


def chromatic_mode(value: object, name: str = "chromatic") -> str:
    """``value`` as one of :data:`CHROMATIC_MODES` (``True`` -> ``"retinal"``, ``False`` ->
    ``"none"``).

    Examples
    --------
    >>> chromatic_mode(True), chromatic_mode("luminance")
    ('retinal', 'luminance')
    """
    if isinstance(value, (bool, np.bool_)):
        return "retinal" if value else "none"
    if isinstance(value, str) and value in CHROMATIC_MODES:
        return value
    allowed = ", ".join(repr(mode) for mode in CHROMATIC_MODES)
    raise ValueError(f"{name} must be one of {allowed} (or true/false), got {value!r}")


def hofstetter_amplitude_dpt(age_years: float) -> float:
    """Hofstetter's average amplitude of accommodation ``18.5 − 0.3 · age`` (D, at least 0)."""
    return max(0.0, 18.5 - 0.3 * age_years)


def glare_spread_of(age_years: float | None, pigmentation: float | None,
                    straylight_log_s: float | None) -> GlareSpread | None:
    """The :class:`GlareSpread` an eye's age, pigmentation and straylight give (None: neither)."""
    p = DEFAULT_PIGMENTATION if pigmentation is None else pigmentation
    if straylight_log_s is not None:
        return GlareSpread.from_log_s(straylight_log_s, p, age_years=age_years)
    if age_years is not None:
        return GlareSpread.from_age(age_years, p)
    GlareSpread(1.0, p)  # an eye without scatter still refuses a bad pigmentation
    return None


def _proximity_dpt(distance_m: float, name: str) -> float:
    distance = positive(distance_m, name, allow_inf=True)
    return 0.0 if math.isinf(distance) else 1.0 / distance


@dataclass(frozen=True)
class Eye:
    """A person's eye: measured wavefront plus how it is used for viewing.

    Parameters
    ----------
    wavefront : Wavefront
        The measured wavefront (its wavelength is the eye's reference wavelength).
    pupil_diameter_mm : float, optional
        Viewing pupil, mm, 1-10. Defaults to the measured pupil; smaller, or larger for a
        wavefront without higher orders (rescaled exactly, :meth:`Wavefront.rescaled`).
    focusing : {"ideal", "natural"}
        How the eye focuses; see the module notes.
    age_years : float, optional
        Age, for the accommodation amplitude of ``"natural"`` focusing.
    accommodation_amplitude_dpt : float, optional
        Accommodation amplitude, D (overrides the age estimate).
    stiles_crawford_rho : float, default 0
        Stiles-Crawford coefficient ρ, mm⁻² (intensity ``10^(-ρ r^2)``); 0 disables it.
    chromatic : {"luminance", "retinal", "none"} or bool, default "luminance"
        How its longitudinal chromatic aberration is shown (module notes); ``True`` is
        ``"retinal"``, ``False`` ``"none"``.
    pigmentation : float, optional
        CIE 146 pigmentation ``p`` of the intraocular scatter (0 very dark, 0.5 brown, 1
        blue-green eyes; default 0.5), :mod:`vrr.optics.scatter`.
    straylight_log_s : float, optional
        Measured straylight parameter ``log s`` (a straylight meter's reading); with
        ``age_years`` or alone it gives the eye its glare spread (:attr:`glare_spread`).
    name : str, optional
        A label (preset or file name).
    """

    wavefront: Wavefront
    pupil_diameter_mm: float | None = None
    focusing: str = "ideal"
    age_years: float | None = None
    accommodation_amplitude_dpt: float | None = None
    stiles_crawford_rho: float = 0.0
    chromatic: str = "luminance"
    name: str = ""
    pigmentation: float | None = None
    straylight_log_s: float | None = None
    _viewing: Wavefront = field(init=False, repr=False, compare=False)
    _glare: GlareSpread | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.wavefront, Wavefront):
            raise ValueError(
                f"wavefront must be a vrr.Wavefront, got {type(self.wavefront).__name__}")
        measured = self.wavefront.pupil_diameter_mm
        pupil = measured if self.pupil_diameter_mm is None else self.pupil_diameter_mm
        # a larger pupil than the measured one only without higher orders (Wavefront.rescaled)
        viewing = self.wavefront.rescaled(pupil)
        object.__setattr__(self, "pupil_diameter_mm", viewing.pupil_diameter_mm)
        one_of(self.focusing, "focusing", FOCUSING_MODES)
        for name in ("age_years", "accommodation_amplitude_dpt"):
            value = getattr(self, name)
            if value is None:
                continue
            object.__setattr__(self, name, non_negative(value, name))
        if self.age_years is not None and self.age_years > 130:
            raise ValueError(f"age_years must be at most 130, got {self.age_years!r}")
        if (
            self.focusing == "natural"
            and self.age_years is None
            and self.accommodation_amplitude_dpt is None
        ):
            raise ValueError(
                "focusing='natural' needs age_years or accommodation_amplitude_dpt to know how "
                "far the eye can accommodate"
            )
        rho = non_negative(self.stiles_crawford_rho, "stiles_crawford_rho")
        object.__setattr__(self, "stiles_crawford_rho", rho)
        object.__setattr__(self, "chromatic", chromatic_mode(self.chromatic))
        object.__setattr__(self, "_viewing", viewing)
        for name in ("pigmentation", "straylight_log_s"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, finite(value, name))
        object.__setattr__(self, "_glare", glare_spread_of(
            self.age_years, self.pigmentation, self.straylight_log_s))

    # ----------------------------------------------------------------- constructors
    @classmethod
    def from_file(cls, path: str | Path, *, pupil_diameter_mm: float | None = None) -> Eye:
        """Read an eye file (TOML, or aberrometer CSV); see :mod:`vrr.optics.eyefile`."""
        from vrr.optics.eyefile import read_eye_file

        return read_eye_file(path, pupil_diameter_mm=pupil_diameter_mm)

    # ----------------------------------------------------------------- properties
    @property
    def reference_wavelength_nm(self) -> float:
        """The wavelength the wavefront refers to; chromatic shifts are relative to it."""
        return self.wavefront.wavelength_nm

    @property
    def viewing_wavefront(self) -> Wavefront:
        """The measured wavefront rescaled to the viewing pupil."""
        return self._viewing

    @property
    def glare_spread(self) -> GlareSpread | None:
        """The eye's intraocular scatter (CIE 146 GSF), or None for an eye that states neither
        an age nor a straylight value."""
        return self._glare

    @property
    def amplitude_dpt(self) -> float:
        """Accommodation amplitude, D (inf for ``"ideal"`` focusing, which has no limit)."""
        if self.accommodation_amplitude_dpt is not None:
            return self.accommodation_amplitude_dpt
        if self.age_years is not None:
            return hofstetter_amplitude_dpt(self.age_years)
        return math.inf

    @property
    def refraction_dpt(self) -> float:
        """Spherical equivalent ``M`` of the viewing wavefront (Zernike refraction), D."""
        return c20_um_to_defocus(self._viewing.coefficient(2, 0), self.pupil_diameter_mm)

    # ----------------------------------------------------------------- focusing
    def accommodation_dpt(self, focus_distance_m: float) -> float:
        """Accommodation the eye exerts when trying to focus at ``focus_distance_m``, D.

        ``"ideal"``: the vergence of the focus plane (the tuned lens reaches any distance).
        ``"natural"``: ``clamp(1/f + M, 0, amplitude)``.
        """
        proximity = _proximity_dpt(focus_distance_m, "focus_distance_m")
        if self.focusing == "ideal":
            return proximity
        return min(max(proximity + self.refraction_dpt, 0.0), self.amplitude_dpt)

    def in_focus_distance_m(self, focus_distance_m: float) -> float:
        """Distance that is actually sharp when trying to focus at ``focus_distance_m``, m.

        ``inf`` for infinity; for a myope focusing beyond the far point this is the far point.
        A hyperope whose sharp plane lies "beyond infinity" gets ``inf`` too (and a negative
        :meth:`defocus_dpt` at infinity shows the residual error).
        """
        if self.focusing == "ideal":
            _proximity_dpt(focus_distance_m, "focus_distance_m")
            return float(focus_distance_m)
        proximity = self.accommodation_dpt(focus_distance_m) - self.refraction_dpt
        return 1.0 / proximity if proximity > 0.0 else math.inf

    def defocus_dpt(self, object_distance_m: float, focus_distance_m: float) -> float:
        """Effective vergence error ``Δ_eff`` for an object at ``d`` while focusing at ``f``, D.

        At the reference wavelength; :meth:`wavefront_at` adds the chromatic shift.
        """
        object_proximity = _proximity_dpt(object_distance_m, "object_distance_m")
        if self.focusing == "ideal":
            return object_proximity - _proximity_dpt(focus_distance_m, "focus_distance_m")
        sharp = self.accommodation_dpt(focus_distance_m) - self.refraction_dpt
        return object_proximity - sharp

    def chromatic_defocus_dpt(self, wavelength_nm: float | None = None) -> float:
        """Chromatic vergence shift at ``wavelength_nm`` relative to the reference, D."""
        if wavelength_nm is None or self.chromatic == "none":
            return 0.0
        return float(chromatic_difference_dpt(wavelength_nm, self.reference_wavelength_nm))

    def wavefront_at(
        self, defocus_dpt: float = 0.0, wavelength_nm: float | None = None
    ) -> Wavefront:
        """Total wavefront over the viewing pupil for an effective vergence error ``Δ_eff``.

        Parameters
        ----------
        defocus_dpt : float
            Effective vergence error (as from :meth:`defocus_dpt`), D.
        wavelength_nm : float, optional
            Wavelength to simulate; defaults to the reference wavelength. The returned
            wavefront is labelled with it and carries the chromatic shift unless ``chromatic``
            is ``"none"``.

        Returns
        -------
        Wavefront
            ``c(2,0) = -(Δ_eff + ΔRx(λ)) R^2 / (4 sqrt 3)``, all other coefficients as measured.
        """
        delta = finite(defocus_dpt, "defocus_dpt")
        wavelength = self.reference_wavelength_nm if wavelength_nm is None else wavelength_nm
        delta += self.chromatic_defocus_dpt(wavelength)
        c20 = defocus_to_c20_um(delta, self.pupil_diameter_mm)
        return self._viewing.replace({4: c20}, wavelength_nm=wavelength)

    def pupil_amplitude(
        self, x_mm: npt.ArrayLike, y_mm: npt.ArrayLike
    ) -> npt.NDArray[np.float64]:
        """Pupil amplitude: ``sqrt(10^(-ρ r^2))`` inside the viewing pupil, 0 outside."""
        x = np.asarray(x_mm, dtype=np.float64)
        y = np.asarray(y_mm, dtype=np.float64)
        r2 = x * x + y * y
        inside = r2 <= (0.5 * self.pupil_diameter_mm) ** 2
        return np.where(inside, stiles_crawford_amplitude(r2, self.stiles_crawford_rho), 0.0)
