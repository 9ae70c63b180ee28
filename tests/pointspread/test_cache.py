"""PSF cache, returned metadata, logging and the fast polynomial evaluation."""

from __future__ import annotations

import logging

import numpy as np
import pytest

import vrr
from vrr import pointspread as psf_module
from vrr.pointspread import PSFInfo, cache_stats, clear_cache, psf
from vrr.pointspread.polynomial import TensorPolynomial

#: Tensor Chebyshev form vs the foundation's Zernike sums: round-off only (values are ~1 µm
#: and slopes ~1e-3 rad, summed over ~45 modes).
POLY_TOL_UM = 1e-10
POLY_TOL_RAD = 1e-12


@pytest.fixture(autouse=True)
def _fresh_cache(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("VRR_PSF_CACHE", "off")
    clear_cache()
    yield
    clear_cache()


def test_second_call_hits_the_cache_and_returns_a_copy() -> None:
    wf = vrr.Wavefront({12: 0.1}, 6.0)
    first, info1 = psf(wf, defocus_dpt=1.0, return_info=True)
    first[0, 0] = 99.0  # editing a result must not corrupt the cache
    second, info2 = psf(wf, defocus_dpt=1.0, return_info=True)
    stats = cache_stats()
    assert stats.hits == 1 and stats.misses == 1 and stats.entries == 1
    assert not info1.from_cache and info2.from_cache
    assert second[0, 0] != 99.0
    assert second.flags.writeable


@pytest.mark.parametrize(
    "change",
    [
        {"defocus_dpt": 1.01},
        {"wavelength_nm": 556.0},
        {"pitch_arcmin": 0.6},
        {"size_px": 41},
        {"method": "geometric"},
        {"tolerance": 0.02},
    ],
)
def test_anything_that_changes_the_result_changes_the_key(change: dict) -> None:
    eye = vrr.load_eye("typical-6mm")
    base = {"defocus_dpt": 1.0}
    psf(eye, **base)
    psf(eye, **{**base, **change})
    assert cache_stats().misses == 2


def test_stiles_crawford_changes_the_key() -> None:
    wf = vrr.Wavefront({}, 6.0)
    a = psf(vrr.Eye(wf, stiles_crawford_rho=0.0), defocus_dpt=2.0)
    b = psf(vrr.Eye(wf, stiles_crawford_rho=0.1), defocus_dpt=2.0, size_px=a.shape[0])
    assert cache_stats().misses == 2
    # apodisation dims the rim: the blur disk's edge pixels lose light
    assert np.abs(a - b).sum() > 0.05


def test_disk_cache(tmp_path, monkeypatch: pytest.MonkeyPatch) -> None:
    wf = vrr.Wavefront({12: 0.1}, 6.0)
    first = psf(wf, defocus_dpt=0.5, cache_dir=tmp_path)
    assert len(list(tmp_path.glob("*.npz"))) == 1
    clear_cache()
    monkeypatch.setenv("VRR_PSF_CACHE", str(tmp_path))
    second, info = psf(wf, defocus_dpt=0.5, return_info=True)
    assert info.from_cache and cache_stats().disk_hits == 1
    np.testing.assert_array_equal(first, second)


def test_cache_can_be_bypassed() -> None:
    wf = vrr.Wavefront({}, 3.0)
    psf(wf, cache=False)
    psf(wf, cache=False)
    assert cache_stats().entries == 0


def test_info_and_log(caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.INFO, logger="vrr.psf"):
        image, info = psf(vrr.Wavefront({}, 7.0), defocus_dpt=20.0, return_info=True)
    assert isinstance(info, PSFInfo)
    assert info.requested == "auto" and info.method == "geometric" and info.engine == "rays"
    assert info.size_px == image.shape[0] and info.rays >= 1_000_000
    assert "RMS" in info.reason
    assert any("psf: geometric" in record.getMessage() for record in caplog.records)
    _, small = psf(vrr.Wavefront({}, 3.0), return_info=True)
    assert small.method == "wave" and small.engine in ("fft", "mft") and small.oversample >= 1


def test_auto_criterion_is_documented_numbers() -> None:
    # 7 mm, 555 nm, 0.5': λ/D = 0.55 px; 50 waves RMS is the threshold
    lam_um = 0.555
    for waves, expected in ((49.0, "wave"), (51.0, "geometric")):
        method, _ = psf_module.choose_method(
            rms_um=waves * lam_um, pupil_diameter_mm=7.0, wavelength_nm=555.0, pitch_arcmin=0.5
        )
        assert method == expected
    method, _ = psf_module.choose_method(
        rms_um=80 * lam_um, pupil_diameter_mm=7.0, wavelength_nm=555.0, pitch_arcmin=0.5,
        tolerance=1e-3,
    )
    assert method == "wave"  # tight tolerance: the halo matters, only waves have it
    method, _ = psf_module.choose_method(
        rms_um=80 * lam_um, pupil_diameter_mm=1.0, wavelength_nm=555.0, pitch_arcmin=0.5
    )
    assert method == "wave"  # λ/D = 3.8 px: diffraction is not negligible


def test_tensor_polynomial_matches_the_foundation(rng: np.random.Generator) -> None:
    wf = vrr.Wavefront(rng.normal(0, 0.1, 45), 5.0)
    poly = TensorPolynomial(wf)
    x = np.linspace(-2.5, 2.5, 23)
    y = np.linspace(-2.4, 2.4, 19)
    np.testing.assert_allclose(poly.grid(x, y), wf.opd_um(x[None, :], y[:, None]), atol=POLY_TOL_UM)
    gx, gy = poly.grid_slopes(x, y)
    rx, ry = wf.slopes(x[None, :], y[:, None])
    np.testing.assert_allclose(gx, rx, atol=POLY_TOL_RAD)
    np.testing.assert_allclose(gy, ry, atol=POLY_TOL_RAD)
    px, py = poly.point_slopes(x[:19], y)
    qx, qy = wf.slopes(x[:19], y)
    np.testing.assert_allclose(px, qx, atol=POLY_TOL_RAD)
    np.testing.assert_allclose(py, qy, atol=POLY_TOL_RAD)


#: float32 cos/sin of a phase in [-π, π] are within ~2 ulp (1.2e-7) of the truth.
PHASOR_RTOL = 1e-6


def test_pupil_apodisation_matches_the_eye() -> None:
    """The wave kernel's Stiles-Crawford amplitude is Eye.pupil_amplitude inside the pupil."""
    from vrr.pointspread.pupil_samples import pupil_field

    eye = vrr.Eye(vrr.Wavefront({}, 6.0), stiles_crawford_rho=0.05)
    poly = TensorPolynomial(eye.wavefront_at(0.0))
    u = np.linspace(-3.0, 3.0, 61)
    field, _ = pupil_field(poly, u, wavelength_nm=555.0, rho_per_mm2=eye.stiles_crawford_rho)
    r = np.hypot(u[None, :], u[:, None])
    interior = r < 3.0 - 0.1
    expected = eye.pupil_amplitude(u[None, :], u[:, None])
    # the phasor is evaluated in float32 (vrr.pointspread.wave): |exp(iφ)| = 1 to ~1e-7
    np.testing.assert_allclose(np.abs(field)[interior], expected[interior], rtol=PHASOR_RTOL)
    assert np.all(np.abs(field)[r > 3.0 + 0.1] == 0.0)


def test_public_names_on_vrr() -> None:
    """``vrr.psf(...)`` and ``vrr.psf_rgb(...)`` are the short public API."""
    wf = vrr.Wavefront({}, 3.0)
    np.testing.assert_array_equal(vrr.psf(wf, defocus_dpt=0.5), psf(wf, defocus_dpt=0.5))
    assert vrr.psf_rgb(wf, spectrum="simple").shape[0] == 3
