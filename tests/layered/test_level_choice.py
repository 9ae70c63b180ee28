"""The pyramid level chosen before the PSFs (vrr.layered.level_choice) takes no more error than
the tolerance allows: checked against the exact bound from the MTF of the wave PSF set at the
frame's pitch (what the level was chosen from before), for a PSF asked for at the level's
pitch; and the planes whose sets ``auto`` does not compute more cheaply on a coarse level keep
the frame-pitch path (None).
"""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from vrr.layered.level_choice import plane_level
from vrr.layered.pyramid import DEFAULT_LEVEL_TOLERANCE, _bound, _mtf
from vrr.optics.population import sample_population

PITCH_ARCMIN = 0.5


def _exact_bound(eye, defocus: float, level: int) -> float:
    kernels = vrr.psf_rgb(eye, defocus_dpt=defocus, pitch_arcmin=PITCH_ARCMIN)
    distinct = kernels[:1] if np.array_equal(kernels[0], kernels[2]) else kernels
    return _bound(*_mtf(distinct), 2**level, 4)


@pytest.mark.slow
@pytest.mark.parametrize("defocus", [8.0, 10.0])
def test_a_coarse_level_chosen_first_is_within_the_tolerance_for_the_wave_set(defocus) -> None:
    eye = vrr.load_eye("keratoconus")
    tol = DEFAULT_LEVEL_TOLERANCE
    chosen = plane_level(eye, defocus, pitch_arcmin=PITCH_ARCMIN, tolerance=tol)
    assert chosen is not None  # many waves of blur: auto computes it by rays on a coarse level
    level, bound = chosen
    assert level >= 1 and bound <= tol
    assert _exact_bound(eye, defocus, level) <= tol


def test_a_seeded_population_eye_far_from_focus_is_within_the_tolerance() -> None:
    """A 3 mm Thibos eye at 30 D (many waves over a small field: fast)."""
    wf = sample_population(1, seed=4242, pupil_diameter_mm=3.0)[0]
    eye = vrr.Eye(wf, chromatic="luminance")
    tol = DEFAULT_LEVEL_TOLERANCE
    chosen = plane_level(eye, 30.0, pitch_arcmin=2.0, tolerance=tol)
    assert chosen is not None
    level, _ = chosen
    kernels = vrr.psf_rgb(eye, defocus_dpt=30.0, pitch_arcmin=2.0)
    assert _bound(*_mtf(kernels[:1]), 2**level, 4) <= tol


@pytest.mark.parametrize(("name", "pupil", "defocus"),
                         [("emmetrope", 4.0, 3.0), ("astigmatic", 5.0, 1.0)])
def test_planes_auto_computes_by_waves_keep_the_frame_pitch(name, pupil, defocus) -> None:
    eye = vrr.load_eye(name, pupil_diameter_mm=pupil)
    assert plane_level(eye, defocus, pitch_arcmin=PITCH_ARCMIN,
                       tolerance=DEFAULT_LEVEL_TOLERANCE) is None


def test_no_tolerance_gives_level_0_without_a_psf() -> None:
    eye = vrr.load_eye("emmetrope", pupil_diameter_mm=4.0)
    assert plane_level(eye, 6.0, pitch_arcmin=PITCH_ARCMIN, tolerance=0.0) == (0, 0.0)
