"""Chromatic eye PSFs and the sRGB channel PSFs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import vrr
from vrr.optics.chromatic import chromatic_difference_dpt
from vrr.pointspread import psf, psf_rgb, spectral

#: Thibos et al. (1992): relative to 550 nm the eye is about 0.80 D myopic at 450 nm.
CHROMATIC_450_DPT = -0.80
#: The chromatic eye's fit is quoted to two decimals.
CHROMATIC_TOL_DPT = 0.02
#: Two routes to the same wavefront must give the same PSF to round-off.
SAME_PSF_TOL = 1e-12
#: With spherical aberration, the opposite defocus sign must be clearly different (L1, 0..2).
WRONG_SIGN_MIN_L1 = 0.2


def _sa_eye(chromatic: bool) -> vrr.Eye:
    return vrr.Eye(vrr.Wavefront({12: 0.15}, 6.0, 550.0), chromatic=chromatic)


def test_eye_is_080_dpt_myopic_at_450_nm() -> None:
    assert float(chromatic_difference_dpt(450.0, 550.0)) == pytest.approx(
        CHROMATIC_450_DPT, abs=CHROMATIC_TOL_DPT
    )


@pytest.mark.parametrize("method", ["wave", "geometric"])
def test_chromatic_eye_matches_non_chromatic_eye_with_that_defocus(method: str) -> None:
    shift = float(chromatic_difference_dpt(450.0, 550.0))
    chromatic = psf(_sa_eye(True), wavelength_nm=450.0, method=method)
    n = chromatic.shape[0]
    same = psf(_sa_eye(False), defocus_dpt=shift, wavelength_nm=450.0, method=method, size_px=n)
    wrong = psf(_sa_eye(False), defocus_dpt=-shift, wavelength_nm=450.0, method=method, size_px=n)
    assert np.abs(chromatic - same).max() < SAME_PSF_TOL
    assert np.abs(chromatic - wrong).sum() > WRONG_SIGN_MIN_L1


def test_reference_wavelength_has_no_chromatic_shift() -> None:
    a = psf(_sa_eye(True), wavelength_nm=550.0)
    b = psf(_sa_eye(False), wavelength_nm=550.0, size_px=a.shape[0])
    assert np.abs(a - b).max() < SAME_PSF_TOL


def test_wavefront_optics_get_no_chromatic_shift() -> None:
    """A bare Wavefront is used exactly as given: the wavelength only changes diffraction."""
    wf = vrr.Wavefront({12: 0.15}, 6.0, 550.0)
    image = psf(wf, wavelength_nm=450.0, method="geometric")
    reference = psf(wf, method="geometric", size_px=image.shape[0])
    assert np.abs(image - reference).max() < SAME_PSF_TOL  # rays do not see λ


def test_rgb_shapes_and_normalisation() -> None:
    eye = vrr.load_eye("typical-6mm", chromatic="retinal")
    rgb, infos = psf_rgb(eye, defocus_dpt=0.5, n_wavelengths=3, return_info=True)
    assert rgb.shape[0] == 3 and rgb.shape[1] == rgb.shape[2] and rgb.shape[1] % 2 == 1
    assert np.all(rgb >= 0) and np.all(np.isfinite(rgb))
    np.testing.assert_allclose(rgb.sum(axis=(1, 2)), 1.0, atol=1e-12)
    # as many nodes per channel, placed by chromatic defocus (vrr.pointspread.focus_nodes)
    assert len({len(channel) for channel in infos}) == 1 and len(infos[0]) >= 3
    # every wavelength has its own chromatic defocus: blue is the most myopic channel
    blue = [info.wavelength_nm for info in infos[2]]
    red = [info.wavelength_nm for info in infos[0]]
    assert np.median(blue) < np.median(red)  # (red has a small blue lobe, with its own nodes)


def test_rgb_simple_mode_is_700_510_440() -> None:
    eye = vrr.load_eye("typical-6mm", chromatic="retinal")
    rgb = psf_rgb(eye, defocus_dpt=1.0, spectrum="simple")
    n = rgb.shape[1]
    for channel, wavelength in enumerate((700.0, 510.0, 440.0)):
        single = psf(eye, defocus_dpt=1.0, wavelength_nm=wavelength, size_px=n)
        assert np.abs(rgb[channel] - single).max() < SAME_PSF_TOL


def test_spectral_weights() -> None:
    # the CIE 1931 table (CIE 018:2019): ȳ(555) = 1.0000, x̄(600) = 1.0622, z̄(450) = 1.7721
    x, y, z = spectral.cie_xyz(np.array([600.0, 555.0, 450.0]))
    assert y[1] == pytest.approx(1.0, abs=1e-4)
    assert x[0] == pytest.approx(1.0622, abs=1e-4)
    assert z[2] == pytest.approx(1.7721, abs=1e-4)
    # and V(λ) is normalised so: ∫ ȳ dλ = 106.857 nm (the CIE 1931 table's sum, 1 nm steps)
    grid, xyz = spectral.cie_table()
    assert float(np.sum(xyz[1])) == pytest.approx(106.857, abs=1e-2)
    wavelengths, weights = spectral.channel_wavelengths(5)
    assert wavelengths.shape == weights.shape == (3, 5)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0)
    assert np.all(np.diff(wavelengths, axis=1) > 0)
    means = wavelengths.mean(axis=1)
    assert 590 < means[0] < 640 and 510 < means[1] < 560 and 430 < means[2] < 480
    assert np.all(spectral.srgb_weights(np.linspace(380, 780, 81)) >= 0)


def test_rgb_bad_spectrum() -> None:
    with pytest.raises(ValueError, match="spectrum"):
        psf_rgb(vrr.Wavefront({}, 3.0), spectrum="xyz")
    with pytest.raises(ValueError, match="n_wavelengths"):
        psf_rgb(vrr.Wavefront({}, 3.0), n_wavelengths=0)


#: The luminance PSF is the V(λ)-weighted sum of the engine's monochromatic PSFs on one field:
#: the same arithmetic in another order, so round-off only.
LUMINANCE_SUM_TOL = 1e-12
#: A grey image blurred by the three channels of a luminance eye stays grey (float32 images).
GREY_TOL = 1e-6


@pytest.mark.parametrize("defocus", [0.0, 1.5, 5.0])
def test_luminance_psf_is_the_photopic_sum_of_monochromatic_psfs(defocus: float) -> None:
    from vrr.pointspread.focus_nodes import eye_nodes

    eye = vrr.Eye(vrr.Wavefront({12: 0.1, 7: 0.05}, 4.0), chromatic="luminance")
    kernels, infos = vrr.psf_rgb(eye, defocus_dpt=defocus, n_wavelengths=2, cache=False,
                                 return_info=True)
    n = kernels.shape[1]
    wavelengths, weights = (row[0] for row in eye_nodes(eye, defocus, 2, 1))
    assert [info.wavelength_nm for info in infos[0]] == [float(lam) for lam in wavelengths]
    assert np.all(np.diff(wavelengths) > 0) and np.isclose(weights.sum(), 1.0)
    assert 530 < float(np.sum(wavelengths * weights)) < 580  # V(λ)'s centroid is near 560 nm
    expected = sum(
        w * psf(eye, defocus_dpt=defocus, wavelength_nm=float(lam), size_px=n, cache=False)
        for lam, w in zip(wavelengths, weights, strict=True)
    )
    for channel in range(3):
        assert np.abs(kernels[channel] - expected / expected.sum()).max() < LUMINANCE_SUM_TOL
    # and it really is polychromatic: not the reference wavelength's PSF
    mono = psf(eye, defocus_dpt=defocus, size_px=n, cache=False)
    assert np.abs(mono - kernels[0]).sum() > 0.05


def test_grey_scene_stays_grey_through_a_luminance_eye(rng) -> None:
    from scipy.signal import fftconvolve

    eye = vrr.load_eye("typical-6mm", chromatic="luminance")
    kernels = vrr.psf_rgb(eye, defocus_dpt=1.0, cache=False).astype(np.float32)
    grey = rng.uniform(0.0, 1.0, (48, 48)).astype(np.float32)
    image = np.stack([grey] * 3, axis=-1)
    out = np.stack([fftconvolve(image[..., c], kernels[c], mode="same") for c in range(3)], -1)
    assert np.abs(out[..., 0] - out[..., 1]).max() <= GREY_TOL
    assert np.abs(out[..., 0] - out[..., 2]).max() <= GREY_TOL
    # the retinal eye, by contrast, colours it
    retinal = vrr.psf_rgb(dataclasses.replace(eye, chromatic="retinal"), defocus_dpt=1.0,
                          cache=False)
    assert np.abs(retinal[0] - retinal[2]).sum() > 0.1


def test_chromatic_modes_and_their_booleans() -> None:
    wf = vrr.Wavefront({}, 4.0)
    assert vrr.Eye(wf).chromatic == "luminance"
    assert vrr.Eye(wf, chromatic=True).chromatic == "retinal"
    assert vrr.Eye(wf, chromatic=False).chromatic == "none"
    assert vrr.Eye(wf, chromatic="none").chromatic_defocus_dpt(450.0) == 0.0
    assert vrr.Eye(wf, chromatic="luminance").chromatic_defocus_dpt(450.0) == pytest.approx(
        float(chromatic_difference_dpt(450.0, 555.0)))
    with pytest.raises(ValueError, match="chromatic must be one of 'luminance', 'retinal', 'none'"):
        vrr.Eye(wf, chromatic="yes")


def test_luminance_node_count_follows_the_chromatic_spread() -> None:
    """More nodes where the defocus changes faster with λ (a larger pupil), fewer far from
    focus (:func:`vrr.pointspread.focus_nodes.node_count`); their accuracy against the 5-nm
    sums is tests/pointspread/test_focus_nodes.py's."""
    def count(pupil: float, defocus: float) -> int:
        eye = vrr.Eye(vrr.Wavefront({}, pupil), chromatic="luminance")
        _, infos = vrr.psf_rgb(eye, defocus_dpt=defocus, cache=False, return_info=True,
                               size_px=15)
        return len(infos[0])

    assert count(7.0, 0.0) > count(3.0, 0.0)
    assert count(4.0, 6.0) < count(4.0, 0.5)
