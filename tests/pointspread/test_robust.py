"""Hard cases give finite, normalised, centred PSFs (non-negative, but for the ray deposit's
bounded lobes) with bounded memory; bad input is refused with a clear ValueError."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vrr
from vrr.pointspread import psf
from vrr.pointspread.geometric import DEPOSIT_NEGATIVE_MAX

#: A PSF sums to 1 to round-off.
SUM_TOL = 1e-12


def _check(image: np.ndarray, method: str = "wave") -> None:
    assert image.dtype == np.float64
    assert image.ndim == 2 and image.shape[0] == image.shape[1] and image.shape[0] % 2 == 1
    assert np.all(np.isfinite(image))
    if method == "wave":
        assert np.all(image >= 0.0)
    else:  # the Keys deposit's lobes (vrr.pointspread.geometric, "The deposit")
        assert -image[image < 0.0].sum() <= DEPOSIT_NEGATIVE_MAX
    assert image.sum() == pytest.approx(1.0, abs=SUM_TOL)


# 1 mm is the smallest pupil vrr takes (vrr.checks.PUPIL_RANGE_MM; 0.1 mm is refused)
@pytest.mark.parametrize("diameter", [1.0, 1.5])
@pytest.mark.parametrize("method", ["auto", "wave", "geometric"])
def test_zero_aberration_small_pupils(diameter: float, method: str) -> None:
    image, info = psf(vrr.Wavefront({}, diameter), method=method, return_info=True)
    _check(image, info.method)
    if info.method == "wave":
        assert info.energy_outside <= info.tolerance
        # diffraction-limited: the peak is the middle pixel
        assert np.unravel_index(image.argmax(), image.shape) == (image.shape[0] // 2,) * 2
    else:
        assert image[image.shape[0] // 2, image.shape[0] // 2] == pytest.approx(1.0)


@pytest.mark.parametrize("method", ["auto", "wave", "geometric"])
def test_ten_dioptres_at_seven_mm_fits(method: str) -> None:
    """The 240′ blur disk (7 mm × 10 D = 70 mrad) must fit: at least 481 px at 0.5′."""
    image, info = psf(vrr.Wavefront({}, 7.0), defocus_dpt=10.0, method=method, return_info=True)
    _check(image, info.method)
    assert info.size_px >= 481
    assert info.energy_outside <= info.tolerance
    assert info.geometric_radius_arcmin == pytest.approx(120.3, abs=0.1)
    assert method != "auto" or info.method == "wave"  # 32 waves RMS: below the auto threshold


@pytest.mark.parametrize("method", ["wave", "geometric"])
def test_order_twenty_wavefront(method: str, rng: np.random.Generator) -> None:
    coefficients = rng.normal(0.0, 0.02, vrr.zernike.num_terms(20))
    coefficients[:3] = 0.0
    wf = vrr.Wavefront(coefficients, 6.0)
    assert wf.max_order == 20
    image = psf(wf, method=method, n_rays=200_000 if method == "geometric" else None)
    _check(image, method)


@pytest.mark.parametrize("wavelength_nm", [400.0, 700.0])
def test_extreme_wavelengths(wavelength_nm: float) -> None:
    eye = vrr.load_eye("typical-6mm")
    image, info = psf(eye, defocus_dpt=0.5, wavelength_nm=wavelength_nm, return_info=True)
    _check(image)
    assert info.wavelength_nm == wavelength_nm
    # 400 nm needs more angular sub-samples than 700 nm (Nyquist of D/λ)
    assert info.oversample == math.ceil(2 * 6.0 * 0.5 * math.pi / 10800 / (wavelength_nm * 1e-6))


@pytest.mark.parametrize("defocus", [0.0, -0.0])
def test_defocus_exactly_zero(defocus: float) -> None:
    image = psf(vrr.load_eye("emmetrope"), defocus_dpt=defocus)
    _check(image)


@pytest.mark.parametrize("method", ["wave", "geometric"])
def test_spherical_aberration_with_plus_minus_three_dioptres(method: str) -> None:
    """With spherical aberration the sign of defocus matters: ±3 D give different PSFs."""
    wf = vrr.Wavefront({12: 0.5}, 6.0)
    plus = psf(wf, defocus_dpt=3.0, method=method)
    minus = psf(wf, defocus_dpt=-3.0, method=method, size_px=plus.shape[0])
    _check(plus, method)
    _check(minus, method)
    # the caustic ring moves between inside and edge: well apart (L1 of 0..2)
    assert np.abs(plus - minus).sum() > 0.3


def test_memory_guard_refuses_huge_arrays(monkeypatch: pytest.MonkeyPatch) -> None:
    """A 9001 px wave PSF at 0.1′ needs gigabytes (≥ 16 B × 9001² × 3 arrays): refused, not run."""
    monkeypatch.setenv("VRR_MEMORY_GB", "2")
    with pytest.raises(MemoryError, match=r"needs about \d+\.\d GiB .* the 2\.0 GiB budget"):
        psf(vrr.Wavefront({}, 7.0), defocus_dpt=10.0, method="wave", size_px=9001, pitch_arcmin=0.1)


def test_tiny_tolerance_is_refused_not_allocated() -> None:
    with pytest.raises(ValueError, match=r"tolerance|GiB"):
        psf(vrr.Wavefront({}, 3.0), method="wave", tolerance=1e-6)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"method": "ray"}, "method"),
        ({"pitch_arcmin": 0.0}, "pitch_arcmin"),
        ({"pitch_arcmin": float("nan")}, "pitch_arcmin"),
        ({"size_px": 20}, "size_px"),
        ({"size_px": 2.5}, "size_px"),
        ({"tolerance": 0.0}, "tolerance"),
        ({"tolerance": 1.0}, "tolerance"),
        ({"defocus_dpt": float("inf")}, "defocus_dpt"),
        ({"wavelength_nm": -5.0}, "wavelength_nm"),
        ({"n_rays": 10}, "n_rays"),
    ],
)
def test_bad_arguments(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        psf(vrr.Wavefront({}, 3.0), **kwargs)


def test_bad_optics() -> None:
    with pytest.raises(ValueError, match="optics"):
        psf("typical-6mm")  # type: ignore[arg-type]


def test_small_fixed_field_that_misses_the_light() -> None:
    """A geometric field too small to hold any ray is an error, not a NaN."""
    with pytest.raises(ValueError, match="size_px"):
        psf(vrr.Wavefront({2: 20.0}, 6.0), method="geometric", size_px=5)


def test_fixed_field_reports_the_light_outside() -> None:
    wf = vrr.Wavefront({}, 6.0)
    image, info = psf(wf, defocus_dpt=2.0, size_px=21, method="wave", return_info=True)
    _check(image)
    # a 41′ disk in a 10.5′ field: about (10.5/41)^2 ≈ 7 % inside
    assert 0.85 < info.energy_outside < 0.97
