"""A person's wavefront aberration, and its conventions (stated once for all of vrr).

Conventions
-----------
Pupil axes (OSA/ANSI Z80.28, Thibos et al. 2002)
    Looking at the patient: x to the examiner's right (the patient's LEFT), y up, z out of the
    eye toward the examiner. ``theta`` runs counter-clockwise from +x as the examiner sees it.
    This is the camera frame of a Mitsuba sensor at the eye looking out, so the patient's view
    is exactly Mitsuba's image of that sensor: OSA +x appears on the image's LEFT and +y UP.
Zernike modes
    OSA/ANSI single index ``j`` from 0, unit-RMS normalised (a coefficient is its RMS
    contribution, micrometres); see :mod:`vrr.optics.zernike`.
Sign of the wavefront
    ``W`` is positive where the wavefront leads (arrives early at the pupil plane). A positive
    defocus coefficient ``c(2,0)`` is myopia (the eye is too strong: its exiting wavefront is
    too convergent, so the edges lead).
Refraction
    Power vectors ``M = -4 sqrt(3) c(2,0) / R^2``, ``J0 = -2 sqrt(6) c(2,2) / R^2``,
    ``J45 = -2 sqrt(6) c(2,-2) / R^2`` (dioptres; ``c`` in micrometres, ``R`` the pupil radius in
    millimetres; Thibos, Wheeler & Horner 1997). A prescription is the correcting lens, so a
    myope's sphere is negative while ``c(2,0)`` is positive. Cylinder axis in TABO degrees:
    counter-clockwise from the examiner's right, 0-180.
Vergence error
    ``Δ = 1/d − 1/f`` (dioptres) for an object at distance ``d`` seen focusing at ``f``:
    positive when the object is nearer than the focus. It changes the wavefront by
    ``c(2,0) -= Δ R^2 / (4 sqrt(3))`` (:func:`defocus_to_c20_um`).
Slopes
    ``∂W/∂x, ∂W/∂y`` in radians (µm per mm times 1e-3). A point source's light lands at
    object-space angles ``s = +∇W_tot(u)`` in the OSA axes (see :mod:`vrr.pointspread`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from vrr.checks import finite, non_negative, positive, pupil_diameter
from vrr.optics import prescription
from vrr.optics import zernike as zk
from vrr.optics.pupil import disk_quadrature

__all__ = ["Wavefront", "defocus_to_c20_um", "c20_um_to_defocus"]

#: Largest radial order accepted (the recurrence is stable far beyond; this bounds memory).
MAX_ORDER = 60

_SQRT3 = math.sqrt(3.0)
_SQRT6 = math.sqrt(6.0)


def defocus_to_c20_um(defocus_dpt: float, pupil_diameter_mm: float) -> float:
    """Change of ``c(2,0)`` (µm) caused by a vergence error ``Δ`` (D) over a pupil.

    ``Δc20 = -Δ R^2 / (4 sqrt(3))`` with ``R`` in mm, so a nearer object (``Δ > 0``) makes the
    eye relatively hyperopic (``c(2,0)`` decreases). The same relation turns a spherical
    equivalent ``M`` into ``c(2,0)``.
    """
    radius = 0.5 * pupil_diameter_mm
    return -defocus_dpt * radius * radius / (4.0 * _SQRT3)


def c20_um_to_defocus(c20_um: float, pupil_diameter_mm: float) -> float:
    """Inverse of :func:`defocus_to_c20_um`: the vergence error equivalent to ``c(2,0)``."""
    radius = 0.5 * pupil_diameter_mm
    return -c20_um * 4.0 * _SQRT3 / (radius * radius)


def _astigmatism_to_c22_um(j_dpt: float, pupil_diameter_mm: float) -> float:
    """``c(2,±2)`` (µm) of a power-vector component ``J0`` or ``J45`` (D): ``-J R^2 / (2 sqrt
    6)``."""
    radius = 0.5 * pupil_diameter_mm
    return -j_dpt * radius * radius / (2.0 * _SQRT6)


def _c22_um_to_astigmatism(c22_um: float, pupil_diameter_mm: float) -> float:
    """Inverse of :func:`_astigmatism_to_c22_um`."""
    radius = 0.5 * pupil_diameter_mm
    return -2.0 * _SQRT6 * c22_um / (radius * radius)


def _pupil_coordinates(
    x_mm: npt.ArrayLike, y_mm: npt.ArrayLike, radius_mm: float
) -> tuple[np.ndarray, np.ndarray]:
    x, y = np.broadcast_arrays(np.asarray(x_mm, dtype=np.float64),
                               np.asarray(y_mm, dtype=np.float64))
    for array, name in ((x, "x_mm"), (y, "y_mm")):
        if not np.all(np.isfinite(array)):
            raise ValueError(f"{name} must be finite (no NaN or inf)")
    return x / radius_mm, y / radius_mm


def _coefficient_array(coefficients: object) -> np.ndarray:
    if isinstance(coefficients, Mapping):
        items = {}
        for key, value in coefficients.items():
            try:
                j = int(key)
            except (TypeError, ValueError):
                raise ValueError(
                    f"coefficients_um keys must be ANSI indices j >= 0, got {key!r}"
                ) from None
            if isinstance(key, float) and key != j or j < 0:
                raise ValueError(f"coefficients_um keys must be ANSI indices j >= 0, got {key!r}")
            items[j] = finite(value, f"coefficients_um[{j}]")
        size = max(items, default=-1) + 1
        array = np.zeros(size, dtype=np.float64)
        for j, value in items.items():
            array[j] = value
    elif isinstance(coefficients, (str, bytes)):
        raise ValueError("coefficients_um must be a mapping {j: µm} or a sequence by j")
    else:
        try:
            array = np.array(coefficients, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(
                "coefficients_um must be a mapping {j: µm} or a sequence of numbers by j, "
                f"got {coefficients!r}"
            ) from None
        bad = np.flatnonzero(~np.isfinite(array))
        if bad.size:
            raise ValueError(f"coefficients_um[{bad[0]}] must be finite, got {array[bad[0]]!r}")
    # pad to a complete radial order so every mode of the top order is present
    order = zk.ansi_to_nm(max(array.size - 1, 0))[0]
    if order > MAX_ORDER:
        raise ValueError(f"coefficients_um reaches radial order {order}; at most {MAX_ORDER}")
    full = np.zeros(zk.num_terms(order), dtype=np.float64)
    full[: array.size] = array
    full.flags.writeable = False
    return full


@dataclass(frozen=True)
class Wavefront:
    """Wavefront aberration of an eye over a circular pupil, as OSA/ANSI Zernike coefficients.

    Parameters
    ----------
    coefficients_um : mapping {int: float} or sequence of float
        Zernike coefficients in micrometres, keyed (or indexed) by ANSI ``j`` from 0.
    pupil_diameter_mm : float
        Diameter of the pupil the coefficients are defined over, mm (> 0).
    wavelength_nm : float, default 555
        Wavelength the wavefront was measured at (or refers to), nm (> 0).

    Raises
    ------
    ValueError
        For a non-positive or non-finite pupil or wavelength, a negative index, a non-finite
        coefficient, or an order above :data:`MAX_ORDER`.

    Examples
    --------
    >>> w = Wavefront({4: 0.5, 12: 0.1}, pupil_diameter_mm=6.0)
    >>> round(w.coefficient(2, 0), 3)
    0.5
    """

    coefficients_um: npt.NDArray[np.float64]
    pupil_diameter_mm: float
    wavelength_nm: float = 555.0
    _order: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "coefficients_um", _coefficient_array(self.coefficients_um))
        object.__setattr__(
            self, "pupil_diameter_mm", pupil_diameter(self.pupil_diameter_mm, "pupil_diameter_mm")
        )
        object.__setattr__(
            self, "wavelength_nm", positive(self.wavelength_nm, "wavelength_nm")
        )
        object.__setattr__(self, "_order", zk.ansi_to_nm(self.coefficients_um.size - 1)[0])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Wavefront):
            return NotImplemented
        return (
            self.pupil_diameter_mm == other.pupil_diameter_mm
            and self.wavelength_nm == other.wavelength_nm
            and np.array_equal(self.coefficients_um, other.coefficients_um)
        )

    def __hash__(self) -> int:
        return hash((self.coefficients_um.tobytes(), self.pupil_diameter_mm, self.wavelength_nm))

    # ----------------------------------------------------------------- basic properties
    @property
    def pupil_radius_mm(self) -> float:
        """Pupil radius, mm."""
        return 0.5 * self.pupil_diameter_mm

    @property
    def max_order(self) -> int:
        """Highest radial order held (the coefficient array covers every mode up to it)."""
        return self._order

    def coefficient(self, n: int, m: int) -> float:
        """Coefficient of ``Z_n^m`` in µm (0 for a mode not given)."""
        j = zk.nm_to_ansi(n, m)
        return float(self.coefficients_um[j]) if j < self.coefficients_um.size else 0.0

    @property
    def rms_um(self) -> float:
        """RMS wavefront error over the pupil, all terms but piston, µm."""
        return float(np.sqrt(np.sum(self.coefficients_um[1:] ** 2)))

    @property
    def higher_order_rms_um(self) -> float:
        """RMS of the modes of radial order 3 and above, µm."""
        return float(np.sqrt(np.sum(self.coefficients_um[6:] ** 2)))

    def modes(self) -> list[tuple[int, int, int, float]]:
        """``(j, n, m, coefficient_um)`` for every non-zero coefficient, in ANSI order."""
        return [
            (j, *zk.ansi_to_nm(j), float(c)) for j, c in enumerate(self.coefficients_um) if c != 0.0
        ]

    # ----------------------------------------------------------------- evaluation
    def opd_um(self, x_mm: npt.ArrayLike, y_mm: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Wavefront ``W(x, y)`` in µm at pupil coordinates in mm (OSA axes, broadcast).

        Points outside the pupil evaluate the polynomial (an extrapolation); mask them yourself.
        """
        x, y = _pupil_coordinates(x_mm, y_mm, self.pupil_radius_mm)
        total = np.zeros(x.shape, dtype=np.float64)
        for _, n, m, c in self.modes():
            total += c * zk.zernike_xy(n, m, x, y)
        return total

    def slopes(
        self, x_mm: npt.ArrayLike, y_mm: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Wavefront slopes ``(∂W/∂x, ∂W/∂y)`` in radians at pupil coordinates in mm."""
        radius = self.pupil_radius_mm
        x, y = _pupil_coordinates(x_mm, y_mm, radius)
        gx = np.zeros(x.shape, dtype=np.float64)
        gy = np.zeros(x.shape, dtype=np.float64)
        for _, n, m, c in self.modes():
            dx, dy = zk.gradient(n, m, x, y)
            gx += c * dx
            gy += c * dy
        # µm per (unit-disk coordinate) -> µm/mm = 1e-3 rad
        scale = 1e-3 / radius
        return gx * scale, gy * scale

    # ----------------------------------------------------------------- derived wavefronts
    def replace(
        self,
        coefficients_um: Mapping[int, float] | None = None,
        *,
        wavelength_nm: float | None = None,
    ) -> Wavefront:
        """A copy with some coefficients set (``{j: µm}``) and/or a new wavelength label."""
        array = dict(enumerate(self.coefficients_um.tolist()))
        array.update(coefficients_um or {})
        return Wavefront(
            array,
            self.pupil_diameter_mm,
            self.wavelength_nm if wavelength_nm is None else wavelength_nm,
        )

    def with_defocus(self, defocus_dpt: float) -> Wavefront:
        """A copy with a vergence error ``Δ`` (D) added: ``c(2,0) -= Δ R^2 / (4 sqrt 3)``."""
        delta = defocus_to_c20_um(finite(defocus_dpt, "defocus_dpt"), self.pupil_diameter_mm)
        return self.replace({4: self.coefficient(2, 0) + delta})

    def rescaled(self, pupil_diameter_mm: float) -> Wavefront:
        """The same wavefront surface described over another, concentric pupil.

        Exact for every order present: the surface restricted to the smaller disk is a
        polynomial of the same degree, and its Zernike coefficients are obtained by projection
        with a quadrature that is exact for that degree (equivalent to Schwiegerling 2002 /
        Dai 2006 / Lundström & Unsbo 2007, and to the least-squares refit on the smaller disk).

        A larger pupil is taken only by a wavefront without higher orders (every coefficient of
        radial order 3 and above zero: an aberration-free eye, or a sphero-cylinder such as a
        prescription). Its surface is a quadric fixed by dioptric powers, the same beyond the
        measured rim (defocus and astigmatism scale with the pupil radius squared), so the
        larger pupil shows only what the pupil's size does: less diffraction, more defocus
        blur. Measured higher orders are known only inside the measured pupil and are never
        extrapolated.

        Raises
        ------
        ValueError
            If the new pupil is larger than the measured one and the wavefront has higher
            orders, or lies outside :data:`vrr.checks.PUPIL_RANGE_MM`.
        """
        new_d = pupil_diameter(pupil_diameter_mm, "pupil_diameter_mm")
        if new_d > self.pupil_diameter_mm * (1.0 + 1e-12) and np.any(self.coefficients_um[6:]):
            raise ValueError(
                f"pupil_diameter_mm {new_d:g} is larger than the measured pupil "
                f"{self.pupil_diameter_mm:g} mm; higher-order aberrations (RMS "
                f"{self.higher_order_rms_um:.3g} µm) are known only inside the measured pupil "
                f"(only an eye of defocus and astigmatism alone, e.g. a prescription or an "
                f"aberration-free eye, may be viewed through a larger one)"
            )
        if new_d == self.pupil_diameter_mm:
            return self
        order = self.max_order
        xs, ys, weights = disk_quadrature(order)
        values = self.opd_um(xs * 0.5 * new_d, ys * 0.5 * new_d)
        coefficients = np.empty(zk.num_terms(order), dtype=np.float64)
        for j in range(coefficients.size):
            n, m = zk.ansi_to_nm(j)
            coefficients[j] = np.sum(weights * values * zk.zernike_xy(n, m, xs, ys))
        # the projection of a degree-N polynomial has no content above N; tidy round-off
        coefficients[np.abs(coefficients) < 1e-15 * max(1.0, np.abs(coefficients).max())] = 0.0
        return Wavefront(coefficients, new_d, self.wavelength_nm)

    # ----------------------------------------------------------------- prescriptions
    @classmethod
    def from_prescription(
        cls,
        sphere_dpt: float,
        cylinder_dpt: float = 0.0,
        axis_deg: float = 0.0,
        *,
        pupil_diameter_mm: float,
        vertex_distance_mm: float = 0.0,
        wavelength_nm: float = 555.0,
    ) -> Wavefront:
        """The second-order wavefront of an eye corrected by a spectacle or contact lens.

        Parameters
        ----------
        sphere_dpt, cylinder_dpt : float
            Prescription of the correcting lens, dioptres (either cylinder sign).
        axis_deg : float
            Cylinder axis, TABO degrees (0-180; any finite value is reduced modulo 180).
        pupil_diameter_mm : float
            Pupil the coefficients are expressed over, mm.
        vertex_distance_mm : float, default 0
            Distance from the lens to the cornea, mm (12-14 for spectacles, 0 for contact lenses).

        Notes
        -----
        Each principal meridian's power is moved to the corneal plane, ``F_c = F_s / (1 - d F_s)``,
        then converted to power vectors (M, J0, J45) and to ``c(2,0), c(2,2), c(2,-2)`` by the
        relations in the module notes.
        """
        sphere = finite(sphere_dpt, "sphere_dpt")
        cylinder = finite(cylinder_dpt, "cylinder_dpt")
        axis = finite(axis_deg, "axis_deg")
        vertex_m = non_negative(vertex_distance_mm, "vertex_distance_mm") * 1e-3
        diameter = positive(pupil_diameter_mm, "pupil_diameter_mm")
        m_dpt, j0, j45 = prescription.prescription_to_power_vector(
            *prescription.move_meridians(sphere, cylinder, axis, vertex_m, toward_cornea=True)
        )
        coefficients = {
            3: _astigmatism_to_c22_um(j45, diameter),
            4: defocus_to_c20_um(m_dpt, diameter),
            5: _astigmatism_to_c22_um(j0, diameter),
        }
        return cls(coefficients, diameter, wavelength_nm)

    def power_vector(self) -> tuple[float, float, float]:
        """Zernike refraction ``(M, J0, J45)`` in dioptres at the corneal plane."""
        diameter = self.pupil_diameter_mm
        return (
            c20_um_to_defocus(self.coefficient(2, 0), diameter),
            _c22_um_to_astigmatism(self.coefficient(2, 2), diameter),
            _c22_um_to_astigmatism(self.coefficient(2, -2), diameter),
        )

    def to_prescription(self, vertex_distance_mm: float = 0.0) -> tuple[float, float, float]:
        """Equivalent prescription ``(sphere_dpt, cylinder_dpt, axis_deg)``, minus-cylinder form.

        Second-order (Zernike) refraction moved to a lens at ``vertex_distance_mm``; the axis is
        in (0, 180] TABO degrees (180 rather than 0). Inverse of :meth:`from_prescription`.
        """
        vertex_m = non_negative(vertex_distance_mm, "vertex_distance_mm") * 1e-3
        sphere, cylinder, axis = prescription.power_vector_to_prescription(*self.power_vector())
        sphere, cylinder, axis = prescription.move_meridians(
            sphere, cylinder, axis, vertex_m, toward_cornea=False
        )
        return sphere, cylinder, axis
