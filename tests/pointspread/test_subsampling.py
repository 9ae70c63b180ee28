"""Sampling a wave PSF below the intensity's Nyquist rate (``vrr.pointspread.wave.subsamples``).

The field amplitude, band limited at ``D / λ``, is still sampled at (or above) its own Nyquist
rate, so the intensity samples are exact and the light is accounted for exactly (Parseval); only
the pixel integration aliases the intensity's spectrum beyond ``q / 2`` cycles per pixel. The
checks: where the rule applies, and the cost in L1 against the Nyquist-rate PSF on one field.
"""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from vrr.pointspread import PSFRequest
from vrr.pointspread.engine import planned_field_px
from vrr.pointspread.polynomial import TensorPolynomial
from vrr.pointspread.wave import nyquist_subsamples, plan_wave, subsamples, wave_intensity
from vrr.units import ARCMIN_RAD

PITCH_RAD = 0.5 * ARCMIN_RAD
#: L1 between the coarse and the Nyquist-rate PSF of a large defocus on the same field: the
#: rim's fine Fresnel fringes alias (measured 2.9e-3 to 6.3e-3 on 4-7 mm pupils at 3-10 D),
#: below the default tolerance's field truncation (0.01 of the light).
COARSE_L1_TOL = 8e-3
#: The light inside the field is the same to round-off: the field samples are exact.
INSIDE_TOL = 1e-4


def _request(pupil_mm: float, defocus: float, wavelength: float, coefficients=None):
    wavefront = vrr.Wavefront(coefficients or {}, pupil_mm, wavelength)
    return PSFRequest.from_optics(wavefront, defocus_dpt=defocus, wavelength_nm=wavelength)


def _q(request, tolerance: float = 0.01) -> int:
    lam_mm = request.wavelength_nm * 1e-6
    return subsamples(request.wavefront, pitch_rad=PITCH_RAD, wavelength_mm=lam_mm,
                      tolerance=tolerance)


def test_nyquist_rate_near_focus_for_aberrated_eyes_and_tight_tolerances() -> None:
    full = nyquist_subsamples(6.0, PITCH_RAD, 555e-6)
    assert full == 4  # ceil(2 · 6 mm · 0.5′ / 555 nm) = ceil(3.14)
    assert _q(_request(6.0, 10.0, 555.0)) == 2  # defocus dominates: the amplitude's rate
    assert _q(_request(6.0, 0.5, 555.0)) == full  # blur radius 16 px: too little
    assert _q(_request(6.0, 10.0, 555.0), tolerance=1e-3) == full
    coma = {7: 20.0, 8: 20.0}  # µm: the other terms outweigh 10 D (~13 µm of c(2,0))
    assert _q(_request(6.0, 10.0, 555.0, coma)) == full
    # a 3 mm pupil's intensity is Nyquist sampled at 2 already: nothing to save
    assert _q(_request(3.0, 10.0, 555.0)) == nyquist_subsamples(3.0, PITCH_RAD, 555e-6) == 2


@pytest.mark.parametrize(("pupil_mm", "defocus", "wavelength"),
                         [(6.0, 4.0, 555.0), (6.0, 10.0, 555.0), (4.0, 5.0, 555.0),
                          (6.0, 3.0, 650.0)])
def test_coarse_sampling_costs_little_against_the_nyquist_rate(
    pupil_mm: float, defocus: float, wavelength: float
) -> None:
    request = _request(pupil_mm, defocus, wavelength)
    poly = TensorPolynomial(request.wavefront)
    n_px, lam_mm = planned_field_px(request), wavelength * 1e-6
    coarse = _q(request)
    full = nyquist_subsamples(pupil_mm, PITCH_RAD, lam_mm)
    assert coarse < full
    results = []
    for q in (coarse, full):
        plan = plan_wave(n_px=n_px, pitch_rad=PITCH_RAD, pupil_diameter_mm=pupil_mm,
                         wavelength_mm=lam_mm, max_slope_rad=poly.max_slope_rad(), q=q)
        image, inside = wave_intensity(poly, plan, wavelength_nm=wavelength)
        results.append((image / image.sum(), inside))
    (a, inside_a), (b, inside_b) = results
    assert np.abs(a - b).sum() < COARSE_L1_TOL
    assert abs(inside_a - inside_b) < INSIDE_TOL
