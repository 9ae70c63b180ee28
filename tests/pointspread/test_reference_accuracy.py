"""The engine's PSFs against the independent quadrature reference (issue 21's targets).

Small, fast cases of each kind (defocus, astigmatism, coma, trefoil, spherical, keratoconus-
like); ``vrr bench psf`` runs the full table. Both PSFs are normalised over the engine's field.
"""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from vrr.pointspread import PSFRequest, pupil_samples, reference_psf
from vrr.pointspread.pupil_samples import covered_phasor

WAVELENGTH_NM = 555.0
#: Issue 21's target for aberrated PSFs at the default tolerance: L1 <= 1.5e-3 against the
#: quadrature (converged to ~1e-9). The engine's remaining error is the DFT period's folding
#: and the rim cells' sub-quadrature (measured 3e-4 to 1.1e-3 on these cases).
ENGINE_L1_TOL = 1.5e-3

CASES = [
    ({}, 3.0, 1.0),
    ({}, 6.0, 1.0),
    ({5: 0.4, 4: 0.2}, 6.0, 0.0),
    ({8: 0.3}, 6.0, 0.0),
    ({9: 0.3}, 6.0, 0.0),
    ({12: 0.2}, 6.0, 0.0),
    ({7: -0.5, 6: 0.25, 12: 0.15}, 6.0, 0.0),
]


def _l1(coefficients: dict, pupil_mm: float, defocus: float) -> float:
    wf = vrr.Wavefront(coefficients, pupil_mm, WAVELENGTH_NM)
    engine = vrr.psf(wf, defocus_dpt=defocus, cache=False)
    total = PSFRequest.from_optics(wf, defocus_dpt=defocus).wavefront
    reference = reference_psf(total, pitch_arcmin=0.5, size_px=engine.shape[0])
    return float(np.abs(engine - reference).sum())


@pytest.mark.parametrize(("coefficients", "pupil_mm", "defocus"), CASES)
def test_engine_within_target_of_the_reference(coefficients, pupil_mm, defocus) -> None:
    assert _l1(coefficients, pupil_mm, defocus) <= ENGINE_L1_TOL


def test_the_full_cell_centre_phase_misses_the_target(monkeypatch: pytest.MonkeyPatch) -> None:
    """The sampling before issue 21 (rim phase at the full cell's centre) fails the same test:
    the comparison can tell the two apart."""
    monkeypatch.setattr(pupil_samples, "RIM_PHASE", "centre")
    assert _l1({}, 6.0, 1.0) > 3 * ENGINE_L1_TOL


def test_covered_phasor_of_a_flat_phase_is_one() -> None:
    x = np.array([0.95, 0.0, 0.7])
    y = np.array([0.3, 0.98, 0.7])
    zero = np.zeros(3)
    assert np.allclose(covered_phasor(x, y, 0.1, 1.0, zero, zero), 1.0, atol=1e-15)


def test_covered_phasor_of_a_half_cell_is_its_analytic_mean() -> None:
    """A huge disk whose rim runs down the cell's middle: the covered half ``ξ ∈ [−1/2, 0]``,
    where ``exp(i 2π g ξ)`` averages to ``(1 − exp(−i π g)) / (i π g)``. The rim bows by
    ``η² / 2R`` ≈ 1.3e-7 cells, which bounds the agreement (a step across the cell that the
    rule did not split at would miss by ~1e-2)."""
    radius, step, g = 1e6, 1.0, 0.37
    got = covered_phasor(np.array([radius]), np.array([0.0]), step, radius, np.array([g]),
                         np.array([0.0]))
    expected = (1.0 - np.exp(-1j * np.pi * g)) / (1j * np.pi * g)
    assert abs(got[0] - expected) < 1e-6
