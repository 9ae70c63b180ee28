"""MTF, diffraction limit and encircled energy against analytic optics."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vrr
from vrr.figures.metrics import (
    cutoff_cpd,
    diffraction_mtf,
    encircled_energy,
    mtf_2d,
    radial_mtf,
)

#: A 1 mm pupil at 555 nm cuts off at 31.4 c/deg, below the 60 c/deg Nyquist limit of 0.5′
#: pixels, so the sampled PSF's MTF is exactly the pupil's MTF times the pixel's sinc (the
#: aliased copies start at 120 − 31 c/deg). What is left is the engine's own sampling error:
#: it leaves at most 1e-2 of the energy outside its field, which bounds the MTF error.
MTF_TOL = 0.01
#: The Airy pattern's encircled energy at its first dark ring (1.22 λ/D) is 0.838 (Born & Wolf
#: 8.5.2); the pixel-integrated, 1 % tolerance PSF reproduces it to a few 1e-3.
AIRY_EE_TOL = 0.01


def test_cutoff_is_pupil_over_wavelength_in_cycles_per_degree():
    assert cutoff_cpd(1.0, 555.0) == pytest.approx(1e-3 / 555e-9 * math.pi / 180, rel=1e-12)


def test_diffraction_mtf_endpoints_and_midpoint():
    values = diffraction_mtf([0.0, 0.5, 1.0, 2.0], 1.0)
    # MTF(1/2) = (2/π)(π/3 − (1/2)(√3/2))
    assert values == pytest.approx([1.0, 2 / math.pi * (math.pi / 3 - math.sqrt(3) / 4), 0.0, 0.0])


def test_engine_mtf_is_the_pupil_mtf_times_the_pixel_sinc():
    pitch = 0.5
    clear = vrr.Wavefront({}, 1.0, 555.0)
    psf = vrr.psf(clear, pitch_arcmin=pitch, method="wave")
    frequencies, mtf = mtf_2d(psf, pitch)
    centre = frequencies.size // 2
    f = frequencies[centre:]
    measured = mtf[centre, centre:]
    expected = diffraction_mtf(f, cutoff_cpd(1.0, 555.0)) * np.abs(np.sinc(f * pitch / 60.0))
    assert np.max(np.abs(measured - expected)) < MTF_TOL
    radial_f, radial = radial_mtf(psf, pitch)
    assert radial[0] == pytest.approx(1.0)
    assert 60.0 - radial_f[1] <= radial_f[-1] <= 60.0  # Nyquist of 0.5′ pixels


def test_encircled_energy_of_a_point_and_of_the_airy_pattern():
    delta = np.zeros((5, 5))
    delta[2, 2] = 1.0
    assert encircled_energy(delta, 0.5, 0.25) == pytest.approx(math.pi * 0.25, abs=1 / 64)
    assert encircled_energy(delta, 0.5, 1.0) == 1.0
    pupil_mm, pitch = 1.0, 0.25
    psf = vrr.psf(vrr.Wavefront({}, pupil_mm, 555.0), pitch_arcmin=pitch, method="wave")
    first_zero_arcmin = 1.22 * 555e-9 / 1e-3 * 180 / math.pi * 60
    assert encircled_energy(psf, pitch, first_zero_arcmin) == pytest.approx(0.838, abs=AIRY_EE_TOL)


def test_bad_psfs_are_refused():
    with pytest.raises(ValueError, match="odd"):
        mtf_2d(np.ones((4, 4)), 0.5)
    with pytest.raises(ValueError, match="finite"):
        encircled_energy(np.full((3, 3), np.nan), 0.5, 1.0)
    with pytest.raises(ValueError, match="pitch_arcmin"):
        radial_mtf(np.ones((3, 3)), -1.0)
