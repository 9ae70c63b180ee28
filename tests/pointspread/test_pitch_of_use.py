"""PSFs at the pitch of use (issue 21): a PSF asked for at a pyramid level's coarse pitch is the
same light integrated over the coarse pixels, not a fine PSF downsampled.

Physics checked: the pixel-integrated PSF at pitch ``3p`` is the one at ``p`` summed over 3 × 3
blocks (the boxes nest exactly for an odd factor); the clear pupil at a coarse pitch agrees
with the independent quadrature reference at that pitch (:func:`vrr.pointspread.reference_psf`);
and the sub-Nyquist (coarse) mode allowed at coarse pitches stays within the accuracy it has at
0.5'.
"""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from vrr.pointspread import PSFRequest, reference_psf, wave

WAVELENGTH_NM = 555.0
#: Two engine PSFs each within issue 21's 1.5e-3 of the exact integral differ by at most 3e-3.
NESTED_L1_TOL = 3e-3
#: The engine against the quadrature reference at 0.5' (tests/pointspread/
#: test_reference_accuracy.py): the same bound at a coarser pitch, whose pixels average errors.
ENGINE_L1_TOL = 1.5e-3


def _block_sum(image: np.ndarray, s: int) -> np.ndarray:
    n = image.shape[0] // s
    return image.reshape(n, s, n, s).sum(axis=(1, 3))


@pytest.mark.parametrize(("coefficients", "pupil_mm", "defocus"),
                         [({5: 0.3}, 3.0, 1.0), ({7: -0.3, 12: 0.1}, 5.0, 0.5)])
def test_a_coarse_pitch_psf_is_the_fine_one_summed_over_its_pixels(coefficients, pupil_mm,
                                                                   defocus) -> None:
    wf = vrr.Wavefront(coefficients, pupil_mm, WAVELENGTH_NM)
    coarse = vrr.psf(wf, defocus_dpt=defocus, pitch_arcmin=1.5, cache=False)
    n = coarse.shape[0]
    fine = vrr.psf(wf, defocus_dpt=defocus, pitch_arcmin=0.5, size_px=3 * n, cache=False)
    summed = _block_sum(fine, 3)
    # both normalised over the same field
    assert np.abs(coarse - summed / summed.sum()).sum() <= NESTED_L1_TOL


@pytest.mark.parametrize("pitch_arcmin", [2.0, 4.0])
def test_the_clear_pupil_at_a_coarse_pitch_matches_the_reference(pitch_arcmin) -> None:
    wf = vrr.Wavefront({}, 3.0, WAVELENGTH_NM)
    engine = vrr.psf(wf, defocus_dpt=1.0, pitch_arcmin=pitch_arcmin, cache=False)
    total = PSFRequest.from_optics(wf, defocus_dpt=1.0).wavefront
    reference = reference_psf(total, pitch_arcmin=pitch_arcmin, size_px=engine.shape[0])
    assert np.abs(engine - reference).sum() <= ENGINE_L1_TOL


def test_the_coarse_mode_at_a_coarse_pitch_is_as_accurate_as_at_the_frame_pitch(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The blur that allows the sub-Nyquist mode is counted in 0.5' pixels at any coarser
    pitch; the mode's L1 cost against the Nyquist rate stays within the engine's accuracy
    there (the larger pixels sum the aliased fringes)."""
    wf = vrr.Wavefront({}, 4.0, WAVELENGTH_NM)

    def cost(pitch: float) -> float:
        coarse, info = vrr.psf(wf, defocus_dpt=6.0, pitch_arcmin=pitch, cache=False,
                               return_info=True)
        monkeypatch.setattr(wave, "COARSE_MIN_BLUR_PX", np.inf)
        full, full_info = vrr.psf(wf, defocus_dpt=6.0, pitch_arcmin=pitch, cache=False,
                                  size_px=coarse.shape[0], return_info=True)
        monkeypatch.undo()
        assert info.oversample < full_info.oversample  # the coarse mode was taken
        return float(np.abs(coarse - full).sum())

    assert cost(4.0) <= ENGINE_L1_TOL
    assert cost(2.0) <= ENGINE_L1_TOL
