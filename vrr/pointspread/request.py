"""What the PSF engine is asked (:class:`PSFRequest`) and what it reports back (:class:`PSFInfo`).

A :class:`PSFRequest` is the engine's whole input: the total wavefront (defocus and chromatic
shift included, labelled with the wavelength it is computed at), the Stiles-Crawford ρ, the
pitch, the method and every numerical option. It is frozen and validated on construction, and
its :attr:`~PSFRequest.key` hashes every field (found by :func:`dataclasses.fields`, so a field
added later is in the key without anyone remembering to add it), vrr's version and the source
of :mod:`vrr.pointspread` (a change to the numerics never reads an old entry from a disk cache).
"""

from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from vrr.checks import finite, integer, non_negative, one_of, positive
from vrr.optics.eye import Eye
from vrr.optics.wavefront import Wavefront

__all__ = [
    "PSFRequest",
    "PSFInfo",
    "METHODS",
    "ENGINES",
    "DEFAULT_TOLERANCE",
    "MIN_RAYS",
    "MAX_RAYS",
    "MAX_SIZE_PX",
]

#: The methods a request may ask for; ``auto`` picks one (:func:`vrr.pointspread.choose_method`).
METHODS = ("auto", "wave", "geometric", "hybrid")
#: Transforms of the wave method: ``None`` lets the planner pick the cheaper.
ENGINES = ("fft", "mft")
#: Default bound on the energy falling outside an automatic field.
DEFAULT_TOLERANCE = 0.01
#: Fewest rays a geometric request may ask for.
MIN_RAYS = 1000
#: Most rays the geometric method traces by itself (bounds time and memory); a request may ask
#: for up to four times this.
MAX_RAYS = 16_000_000
#: Largest field, pixels per side (a guard against absurd requests; 20001 px = 167° at 0.5′).
MAX_SIZE_PX = 20001


@dataclass(frozen=True)
class PSFRequest:
    """One monochromatic PSF to compute; the engine's input and its cache key.

    Parameters
    ----------
    wavefront : Wavefront
        The total wavefront over the pupil, µm (defocus and chromatic shift included); the PSF
        is computed at its ``wavelength_nm``.
    stiles_crawford_rho : float, default 0
        Stiles-Crawford apodisation ρ, mm⁻² (:mod:`vrr.optics.pupil`).
    pitch_arcmin : float, default 0.5
        Angular size of one image pixel, arcmin.
    method : {"auto", "wave", "geometric", "hybrid"}
        See :mod:`vrr.pointspread`.
    size_px : int, optional
        Odd field side, pixels; default fitted to the PSF.
    tolerance : float, default 0.01
        Largest fraction of the energy an automatic field may leave outside, in (0, 1).
    n_rays : int, optional
        Geometric method: pupil samples (default ``max(10⁶, 16 per pixel of the blur disk)``).
    pupil_oversample : float, default 1
        Wave method: pupil samples per the planned sample (>= 1; 2 halves the pupil step).
    engine : {"fft", "mft"}, optional
        Wave method: the transform; default the cheaper by an operation count.

    Raises
    ------
    ValueError
        Naming the field, the bad value and what is allowed.
    """

    wavefront: Wavefront
    stiles_crawford_rho: float = 0.0
    pitch_arcmin: float = 0.5
    method: str = "auto"
    size_px: int | None = None
    tolerance: float = DEFAULT_TOLERANCE
    n_rays: int | None = None
    pupil_oversample: float = 1.0
    engine: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.wavefront, Wavefront):
            raise ValueError(
                f"wavefront must be a vrr.Wavefront, got {type(self.wavefront).__name__}"
            )
        rho = non_negative(self.stiles_crawford_rho, "stiles_crawford_rho")
        object.__setattr__(self, "stiles_crawford_rho", rho)
        object.__setattr__(self, "pitch_arcmin", positive(self.pitch_arcmin, "pitch_arcmin"))
        one_of(self.method, "method", METHODS)
        if self.size_px is not None:
            size = integer(self.size_px, "size_px", minimum=1, maximum=MAX_SIZE_PX, odd=True)
            object.__setattr__(self, "size_px", size)
        tolerance = positive(self.tolerance, "tolerance")
        if tolerance >= 1.0:
            raise ValueError(f"tolerance must lie in (0, 1), got {self.tolerance!r}")
        object.__setattr__(self, "tolerance", tolerance)
        if self.n_rays is not None:
            rays = integer(self.n_rays, "n_rays", minimum=MIN_RAYS, maximum=4 * MAX_RAYS)
            object.__setattr__(self, "n_rays", rays)
        oversample = finite(self.pupil_oversample, "pupil_oversample")
        if oversample < 1.0:
            raise ValueError(f"pupil_oversample must be >= 1, got {self.pupil_oversample!r}")
        object.__setattr__(self, "pupil_oversample", oversample)
        if self.engine is not None:
            one_of(self.engine, "engine", ENGINES)

    # ----------------------------------------------------------------- constructors
    @classmethod
    def from_optics(
        cls,
        optics: Wavefront | Eye,
        *,
        defocus_dpt: float = 0.0,
        wavelength_nm: float | None = None,
        **options: Any,
    ) -> PSFRequest:
        """The request for ``optics`` at a vergence error and wavelength.

        Parameters
        ----------
        optics : Wavefront or Eye
            A :class:`Wavefront` is used exactly as given, over its pupil, with no chromatic
            shift and no apodisation. An :class:`Eye` uses its viewing pupil, its chromatic
            shift relative to its reference wavelength (:meth:`Eye.wavefront_at`) and its
            Stiles-Crawford apodisation.
        defocus_dpt : float, default 0
            Vergence error ``Δ = 1/d − 1/f``, D (for an Eye, the effective error,
            :meth:`Eye.defocus_dpt`).
        wavelength_nm : float, optional
            Defaults to the wavefront's (Eye: reference) wavelength.
        **options
            The other fields of :class:`PSFRequest`.
        """
        delta = finite(defocus_dpt, "defocus_dpt")
        if isinstance(optics, Eye):
            wavelength = (
                optics.reference_wavelength_nm
                if wavelength_nm is None
                else positive(wavelength_nm, "wavelength_nm")
            )
            total = optics.wavefront_at(delta, wavelength)
            rho = optics.stiles_crawford_rho
        elif isinstance(optics, Wavefront):
            total = optics.with_defocus(delta)
            if wavelength_nm is not None:
                wavelength = positive(wavelength_nm, "wavelength_nm")
                if wavelength != total.wavelength_nm:
                    total = total.replace(wavelength_nm=wavelength)
            rho = 0.0
        else:
            raise ValueError(
                f"optics must be a vrr.Wavefront or vrr.Eye, got {type(optics).__name__}"
            )
        return cls(total, stiles_crawford_rho=rho, **options)

    def replace(self, **changes: Any) -> PSFRequest:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    # ----------------------------------------------------------------- derived
    @property
    def wavelength_nm(self) -> float:
        """The wavelength the PSF is computed at, nm."""
        return self.wavefront.wavelength_nm

    @property
    def key(self) -> str:
        """SHA-256 of every field, vrr's version and the engine's source (the cache key)."""
        fields = tuple(
            (field.name, _canonical(getattr(self, field.name)))
            for field in dataclasses.fields(self)
        )
        return hashlib.sha256(repr((_engine_version(), fields)).encode()).hexdigest()


def _canonical(value: object) -> object:
    """A stable text form of a field value (exact for floats and coefficient arrays)."""
    if isinstance(value, Wavefront):
        return (
            "Wavefront",
            value.coefficients_um.tobytes().hex(),
            repr(value.pupil_diameter_mm),
            repr(value.wavelength_nm),
        )
    if isinstance(value, float):
        return repr(value)
    if value is None or isinstance(value, (int, str)):
        return value
    raise TypeError(f"PSFRequest field of type {type(value).__name__} has no cache form")


@cache
def _engine_version() -> tuple[str, str]:
    """vrr's version and a digest of the PSF engine's source files."""
    from vrr import __version__

    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return __version__, digest.hexdigest()[:16]


@dataclass(frozen=True)
class PSFInfo:
    """How a PSF was computed (returned with ``return_info=True``)."""

    method: str  #: "wave", "geometric" or "hybrid"
    requested: str  #: the method asked for ("auto", "wave", "geometric")
    reason: str  #: why this method (the auto criterion's numbers)
    engine: str  #: "fft", "mft", "rays" or "rays+fft" (hybrid)
    size_px: int  #: field side, pixels
    pitch_arcmin: float
    wavelength_nm: float
    pupil_diameter_mm: float
    energy_outside: float  #: fraction of the light outside the field
    tolerance: float
    pupil_samples: int  #: wave: pupil samples across the diameter; geometric: grid cells
    oversample: int  #: wave: angular sub-samples per pixel (1 for geometric)
    fft_size: int  #: wave + fft engine: transform size (0 otherwise)
    rays: int  #: geometric: rays traced (0 for wave)
    geometric_radius_arcmin: float  #: max ``|∇W|`` over the pupil
    diffraction_arcmin: float  #: λ / D
    rms_waves: float  #: RMS wavefront error (all terms but piston) in waves
    negative_clipped: float  #: round-off negative mass set to 0 (fraction of the total)
    seconds: float  #: compute time (of the original computation when from the cache)
    from_cache: bool = False
