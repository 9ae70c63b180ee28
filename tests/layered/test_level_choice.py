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
from tests.helpers import texture
from vrr.layered.compositing import composite
from vrr.layered.level_choice import SET_WAVELENGTHS, plane_level
from vrr.layered.pyramid import DEFAULT_LEVEL_TOLERANCE, _bound, _mtf
from vrr.layered.reference import disk_psf
from vrr.optics.population import sample_population

PITCH_ARCMIN = 0.5


def _exact_bound(eye, defocus: float, level: int) -> float:
    kernels = vrr.psf_rgb(eye, defocus_dpt=defocus, pitch_arcmin=PITCH_ARCMIN,
                          n_wavelengths=SET_WAVELENGTHS)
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


def _composite_of(rgb, kernels_at, *, level: int | None):
    """One plane holding the whole image, blurred by ``kernels_at(pitch_arcmin)``: on ``level``
    with the PSF asked for at its pitch, or (None) at full resolution."""
    height, width = rgb.shape[:2]
    vergence = np.full((height, width), 2.0)
    planes = np.array([0.0, 1.0, 2.0])

    def kernels_of_planes(js, done, *, levels=None):
        levels = levels or [0] * len(js)
        return [kernels_at(PITCH_ARCMIN * 2**lv) for lv in levels]

    options = dict(compositing="sum", progress=False, kernels_of_planes=kernels_of_planes)
    if level is None:
        return composite(rgb, vergence, planes, None, level_tolerance=0.0, **options)
    return composite(rgb, vergence, planes, None,
                     levels_of_planes=lambda js, tol: [(level, 0.0)] * len(js), **options)


def test_a_psf_asked_for_at_the_levels_pitch_is_convolved_as_it_is(rng) -> None:
    """The analytic defocus disk (3 D, 3 mm: 31 px radius) integrated over 2′ pixels, used on
    level 2 as it comes, against the full-resolution blur: the same light (sum kept to round-off)
    and, in RMS, within the level's bound (a relative error per frequency of the input's
    sinusoids, so by Parseval of the input's RMS contrast) of the full-resolution result."""
    rgb = texture(rng, (96, 128), scale=4)

    def kernels_at(pitch: float) -> np.ndarray:
        return np.stack([disk_psf(3.0, 3.0, pitch)] * 3)

    full = _composite_of(rgb, kernels_at, level=None)
    coarse = _composite_of(rgb, kernels_at, level=2)
    inner = (slice(40, 56), slice(40, 88))  # away from the frame's clamped border
    bound = _bound(*_mtf(kernels_at(PITCH_ARCMIN)[:1]), 4, 4)
    error = np.sqrt(np.mean((coarse[inner] - full[inner]) ** 2))
    contrast = np.sqrt(np.mean((rgb - rgb.mean()) ** 2))
    assert 0.0 < bound < 0.05
    assert error <= bound * contrast
    assert abs(float(coarse.sum() - full.sum())) <= 1e-4 * float(full.sum())
