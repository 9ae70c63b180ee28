"""PSFRequest: the engine's whole input and its cache key; validated once, every field in the
key."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

import vrr
from vrr.pointspread import PSFRequest, compute_psf, psf

BASE = PSFRequest(vrr.Wavefront({12: 0.1}, 5.0))

#: For every field, a different valid value. A field added to PSFRequest without an entry here
#: fails test_every_field_is_in_the_key, so nobody can add an option the key does not see.
CHANGED = {
    "wavefront": vrr.Wavefront({12: 0.1, 4: 0.01}, 5.0),
    "stiles_crawford_rho": 0.05,
    "pitch_arcmin": 0.6,
    "method": "geometric",
    "size_px": 41,
    "tolerance": 0.02,
    "n_rays": 200_000,
    "pupil_oversample": 2.0,
    "engine": "mft",
}


def test_every_field_is_in_the_key():
    names = [field.name for field in dataclasses.fields(PSFRequest)]
    assert sorted(names) == sorted(CHANGED), "give the new field a changed value in CHANGED"
    keys = {BASE.key}
    for name, value in CHANGED.items():
        keys.add(BASE.replace(**{name: value}).key)
    assert len(keys) == len(CHANGED) + 1
    # the wavelength is the wavefront's label: another wavelength is another key
    assert BASE.replace(wavefront=BASE.wavefront.replace(wavelength_nm=600.0)).key != BASE.key


def test_equal_requests_share_a_key_across_processes():
    same = PSFRequest(vrr.Wavefront({12: 0.1}, 5.0))
    assert same == BASE and same.key == BASE.key
    code = "import vrr; print(vrr.PSFRequest(vrr.Wavefront({12: 0.1}, 5.0)).key)"
    other = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert other.stdout.strip() == BASE.key


def test_key_holds_the_package_version(monkeypatch):
    from vrr.pointspread import request

    released = BASE.key
    request._engine_version.cache_clear()
    monkeypatch.setattr(vrr, "__version__", "0.0.0-test")
    try:
        assert BASE.key != released
    finally:
        request._engine_version.cache_clear()


def test_from_optics_resolves_eye_and_wavefront():
    eye = vrr.load_eye("typical-6mm")
    request = PSFRequest.from_optics(eye, defocus_dpt=0.5, wavelength_nm=450.0)
    assert request.wavefront == eye.wavefront_at(0.5, 450.0)
    assert request.wavelength_nm == 450.0 and request.stiles_crawford_rho == eye.stiles_crawford_rho
    bare = vrr.Wavefront({12: 0.1}, 5.0)
    at_600 = PSFRequest.from_optics(bare, defocus_dpt=1.0, wavelength_nm=600.0)
    assert at_600.wavelength_nm == 600.0 and at_600.stiles_crawford_rho == 0.0
    np.testing.assert_array_equal(at_600.wavefront.coefficients_um,
                                  bare.with_defocus(1.0).coefficients_um)


@pytest.mark.parametrize("change, field", [
    ({"stiles_crawford_rho": -1.0}, "stiles_crawford_rho"),
    ({"pitch_arcmin": 0.0}, "pitch_arcmin"),
    ({"method": "rays"}, "method"),
    ({"size_px": 40}, "size_px"),
    ({"tolerance": 1.0}, "tolerance"),
    ({"n_rays": 10}, "n_rays"),
    ({"pupil_oversample": 0.5}, "pupil_oversample"),
    ({"engine": "dft"}, "engine"),
    ({"wavefront": "typical-6mm"}, "wavefront"),
])
def test_bad_fields_are_refused_by_name(change, field):
    with pytest.raises(ValueError, match=field):
        BASE.replace(**change)


def test_the_request_is_what_psf_computes():
    eye = vrr.load_eye("astigmatic")
    request = PSFRequest.from_optics(eye, defocus_dpt=1.0)
    np.testing.assert_array_equal(compute_psf(request, cache=False)[0],
                                  psf(eye, defocus_dpt=1.0, cache=False))
    finer, info = compute_psf(request.replace(pupil_oversample=2.0), cache=False)
    # a finer pupil grid is a different computation of the same PSF
    assert info.pupil_samples > compute_psf(request, cache=False)[1].pupil_samples
    assert np.abs(finer - psf(eye, defocus_dpt=1.0, cache=False)).sum() < 0.02
