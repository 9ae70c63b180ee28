"""PSF engine against analytic optics: Airy, Hopkins' defocused OTF, Strehl, geometric blur."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate
from scipy.special import j0, j1

import vrr
from vrr.pointspread import psf

ARCMIN = math.pi / (180 * 60)
WAVELENGTH_NM = 555.0

#: Airy encircled energy. Pixels are counted by whether their centre lies inside the circle,
#: which at a dark ring (zero intensity) errs by well under 1e-3 at 0.1' pixels (λ/D = 6.4 px);
#: the 48-sample pupil grid's rim adds ~1e-3 (measured 4e-4 to 1.1e-3).
AIRY_EE_TOL = 3e-3
#: Hopkins MTF, absolute. Light left outside the 301 px field (0.6 %) is a smooth far tail whose
#: transform is negligible at these frequencies once the rest is rescaled; the pupil grid's rim
#: adds ~1e-4 (measured up to 2e-4), so 2e-3 leaves room without hiding a wrong defocus scale
#: (a 1 % error in W020 moves the OTF at s = 0.25 by ~5e-3).
HOPKINS_TOL = 2e-3
#: Strehl, absolute: 0.05' pixels average the peak over λ/(13 D), a second-order change of
#: ~1e-3; the rim sampling another ~1e-3.
STREHL_TOL = 5e-3
#: Geometric blur diameter, relative: found from the 50 % encircled-energy radius, which pixel
#: counting knows to a fraction of a pixel in 15-30 (~1 %), plus diffraction's edge softening
#: for the wave method (~1 % at 8-16 waves of defocus).
BLUR_DIAMETER_REL_TOL = 0.02


def _radii(image: np.ndarray, pitch_arcmin: float) -> np.ndarray:
    n = image.shape[0]
    c = n // 2
    yy, xx = np.mgrid[:n, :n]
    return np.hypot(xx - c, yy - c) * pitch_arcmin * ARCMIN


@pytest.mark.parametrize("v", [3.8317, 5.1356, 7.0156, 10.1735])
def test_airy_encircled_energy(v: float) -> None:
    """Aberration-free pupil: EE(v) = 1 - J0²(v) - J1²(v), v = π D θ / λ; 83.8 % at v = 3.83."""
    pitch = 0.1
    diameter = 3.0
    image, info = psf(
        vrr.Wavefront({}, diameter, WAVELENGTH_NM),
        pitch_arcmin=pitch,
        size_px=121,
        method="wave",
        return_info=True,
    )
    theta = v * WAVELENGTH_NM * 1e-6 / (math.pi * diameter)
    measured = image[_radii(image, pitch) <= theta].sum() * (1.0 - info.energy_outside)
    expected = 1.0 - j0(v) ** 2 - j1(v) ** 2
    assert measured == pytest.approx(expected, abs=AIRY_EE_TOL)
    if v == 3.8317:
        assert measured == pytest.approx(0.838, abs=AIRY_EE_TOL)


def _hopkins_otf(s: float, w020_waves: float) -> float:
    """Defocused OTF of a circular pupil (Hopkins 1955) at normalised frequency s = ν λ / D."""
    if s >= 1.0:
        return 0.0
    a = 8.0 * math.pi * w020_waves * s
    top = math.sqrt(1.0 - s * s)
    if abs(a) < 1e-12:
        value, _ = integrate.quad(lambda y: math.sqrt(1 - y * y) - s, 0.0, top)
        return 4.0 / math.pi * value
    value, _ = integrate.quad(lambda y: math.sin(a * (math.sqrt(1 - y * y) - s)), 0.0, top,
                              limit=200)
    return 4.0 / (math.pi * a) * value


@pytest.mark.parametrize("w020_waves", [0.25, 0.5, 1.0, 2.0])
def test_defocused_mtf_matches_hopkins(w020_waves: float) -> None:
    diameter = 3.0
    pitch = 0.2  # Nyquist 150 c/deg > cut-off 94 c/deg: the sampled PSF has no aliasing
    n = 301
    lam_um = WAVELENGTH_NM * 1e-3
    # Seidel W020 rho^2 = Zernike c20 sqrt(3)(2 rho^2 - 1) + piston: W020 = 2 sqrt(3) c20
    c20 = w020_waves * lam_um / (2.0 * math.sqrt(3.0))
    image, info = psf(
        vrr.Wavefront({4: c20}, diameter, WAVELENGTH_NM),
        pitch_arcmin=pitch,
        size_px=n,
        method="wave",
        return_info=True,
    )
    line = image.sum(axis=0)
    otf = np.real(np.fft.fft(np.fft.ifftshift(line)))
    pitch_rad = pitch * ARCMIN
    nu = np.fft.fftfreq(n, d=pitch_rad)  # cycles per radian
    s = nu * WAVELENGTH_NM * 1e-6 / diameter
    for target in (0.1, 0.25, 0.45, 0.7):
        m = round(target * diameter / (WAVELENGTH_NM * 1e-6) * n * pitch_rad)
        measured = otf[m] / np.sinc(nu[m] * pitch_rad) * (1.0 - info.energy_outside)
        assert measured == pytest.approx(_hopkins_otf(s[m], w020_waves), abs=HOPKINS_TOL), (
            f"s = {s[m]:.3f}"
        )


def _pupil_mean_phasor(wf: vrr.Wavefront, wavelength_nm: float) -> complex:
    """⟨exp(i 2π W/λ)⟩ over the unit disk by Gauss-Legendre in r² and a uniform rule in θ."""
    nodes, weights = np.polynomial.legendre.leggauss(80)
    r = np.sqrt(0.5 * (nodes + 1.0)) * wf.pupil_radius_mm
    theta = np.linspace(0, 2 * np.pi, 160, endpoint=False)
    x = r[:, None] * np.cos(theta)[None, :]
    y = r[:, None] * np.sin(theta)[None, :]
    phasor = np.exp(2j * np.pi * wf.opd_um(x, y) * 1e3 / wavelength_nm)
    return complex(np.sum(0.5 * weights[:, None] * phasor) / theta.size)


@pytest.mark.parametrize(
    "coefficients", [{12: 0.04}, {12: 0.04, 5: 0.03, 9: 0.02}, {7: 0.03, 13: -0.03}]
)
def test_strehl_of_small_aberrations(coefficients: dict[int, float]) -> None:
    """Centre value over the aberration-free centre value = |⟨exp(i 2π W/λ)⟩|²."""
    diameter, pitch, n = 3.0, 0.05, 121
    aberrated = vrr.Wavefront(coefficients, diameter, WAVELENGTH_NM)
    perfect = vrr.Wavefront({}, diameter, WAVELENGTH_NM)
    values = []
    for wf in (aberrated, perfect):
        image, info = psf(wf, pitch_arcmin=pitch, size_px=n, method="wave", return_info=True)
        values.append(image[n // 2, n // 2] * (1.0 - info.energy_outside))
    expected = abs(_pupil_mean_phasor(aberrated, WAVELENGTH_NM)) ** 2
    assert 0.5 < expected < 0.97  # a meaningful case: clearly aberrated, still "small"
    assert values[0] / values[1] == pytest.approx(expected, abs=STREHL_TOL)


def _radius_enclosing(image: np.ndarray, pitch_arcmin: float, fraction: float) -> float:
    radii = _radii(image, pitch_arcmin).ravel()
    order = np.argsort(radii)
    cumulative = np.cumsum(image.ravel()[order])
    return float(np.interp(fraction, cumulative, radii[order]))


@pytest.mark.parametrize("method", ["wave", "geometric", "hybrid"])
@pytest.mark.parametrize("diameter, defocus", [(6.0, 2.0), (3.0, -5.0), (7.0, 1.0)])
def test_geometric_blur_diameter(method: str, diameter: float, defocus: float) -> None:
    """A defocused pupil blurs a point into a disk of angular diameter pupil × |Δ|."""
    pitch = 0.5
    image = psf(
        vrr.Wavefront({}, diameter, WAVELENGTH_NM), defocus_dpt=defocus, pitch_arcmin=pitch,
        method=method,
    )
    # uniform disk: EE(r) = r²/R², so R = sqrt(2) r_50
    measured = 2.0 * math.sqrt(2.0) * _radius_enclosing(image, pitch, 0.5)
    expected = diameter * 1e-3 * abs(defocus)
    assert measured == pytest.approx(expected, rel=BLUR_DIAMETER_REL_TOL)


#: Ray histogram second moment vs the weighted pupil integral: 1e6 stratified rays estimate a
#: second moment to ~1e-4; pixel binning is removed exactly (the tent adds 1/6 px² per axis).
SC_MOMENT_REL_TOL = 5e-3


def test_stiles_crawford_weights_the_rays() -> None:
    """With apodisation 10^(-ρ r²) a defocus blur has E[|s|²] = Δ² E_w[r²] (weighted mean)."""
    rho, defocus, diameter, pitch = 0.1, 3.0, 6.0, 0.5
    eye = vrr.Eye(vrr.Wavefront({}, diameter), stiles_crawford_rho=rho)
    image = psf(eye, defocus_dpt=defocus, method="geometric", pitch_arcmin=pitch)
    n = image.shape[0]
    yy, xx = np.mgrid[:n, :n]
    measured_px2 = float((image * ((xx - n // 2) ** 2 + (yy - n // 2) ** 2)).sum()) - 2.0 / 6.0
    a = rho * math.log(10.0)
    radius = diameter / 2.0
    top, _ = integrate.quad(lambda r: r**3 * math.exp(-a * r * r), 0.0, radius)
    bottom, _ = integrate.quad(lambda r: r * math.exp(-a * r * r), 0.0, radius)
    expected_px2 = defocus**2 * (top / bottom) * 1e-6 / (pitch * ARCMIN) ** 2
    uniform_px2 = defocus**2 * (radius**2 / 2.0) * 1e-6 / (pitch * ARCMIN) ** 2
    assert expected_px2 < 0.9 * uniform_px2  # the apodisation matters here
    assert measured_px2 == pytest.approx(expected_px2, rel=SC_MOMENT_REL_TOL)


def _airy_pixels(n: int, pitch_arcmin: float, diameter_mm: float) -> np.ndarray:
    """The Airy pattern ``(2 J1(v)/v)²`` integrated over each pixel (16² Gauss-Legendre nodes)."""
    nodes, weights = np.polynomial.legendre.leggauss(16)
    pitch = pitch_arcmin * ARCMIN
    axis = ((np.arange(n) - n // 2)[:, None] * pitch + 0.5 * pitch * nodes[None, :]).ravel()
    v = math.pi * diameter_mm / (WAVELENGTH_NM * 1e-6) * np.hypot(axis[:, None], axis[None, :])
    safe = np.where(v > 0.0, v, 1.0)
    intensity = np.where(v > 0.0, (2.0 * j1(safe) / safe) ** 2, 1.0).reshape(n, 16, n, 16)
    return np.einsum("ijnm,j,m->in", intensity, 0.5 * weights, 0.5 * weights)


#: L1 against the exact pixel-integrated Airy pattern (both normalised on vrr's field). The
#: quadrature is exact to ~1e-9; what is left is vrr's halo beyond the DFT period folding back
#: (measured 3e-4). The issue's floor is 1.5e-3; the old point-sampled rim gave 5e-3.
AIRY_L1_TOL = 1.5e-3
#: energy_outside against the Airy light outside the same field, absolute (0.1 % asked).
AIRY_OUTSIDE_TOL = 1e-3


@pytest.mark.parametrize("diameter", [2.0, 3.0, 6.0])
def test_pixel_integrated_airy(diameter: float) -> None:
    """Default field and sampling: the whole PSF and the light outside match the exact Airy."""
    pitch = 0.5
    image, info = psf(
        vrr.Wavefront({}, diameter, WAVELENGTH_NM), pitch_arcmin=pitch, method="wave",
        cache=False, return_info=True,
    )
    truth = _airy_pixels(image.shape[0], pitch, diameter)
    # the whole plane's Airy light in these pixel units: (4/π) (λ/D)² / pitch²
    plane = 4.0 / math.pi * (WAVELENGTH_NM * 1e-6 / diameter) ** 2 / (pitch * ARCMIN) ** 2
    assert np.abs(image - truth / truth.sum()).sum() <= AIRY_L1_TOL
    assert info.energy_outside == pytest.approx(1.0 - truth.sum() / plane, abs=AIRY_OUTSIDE_TOL)
    assert info.energy_outside <= info.tolerance


#: The polychromatic hybrid's shared ray set against the mean of per-wavelength hybrid PSFs:
#: the same physics by two routes; each has the stratified rays' noise (~1e-2 in L1 at 16 rays
#: per pixel), so twice that bounds an error in the per-ray defocus term, which moves a
#: 6 D, 6 mm blur disk's edge by its chromatic spread (L1 ~ 0.1 for a wrong sign).
HYBRID_SET_L1_TOL = 0.05


def test_polychromatic_hybrid_is_the_mean_of_its_wavelengths() -> None:
    from vrr.pointspread.hybrid import POLYCHROMATIC_NODES
    from vrr.pointspread.spectral import luminance_wavelengths

    eye = vrr.Eye(vrr.Wavefront({12: 0.1}, 6.0), chromatic="luminance")
    kernels = vrr.psf_rgb(eye, defocus_dpt=6.0, method="hybrid", cache=False)
    assert np.array_equal(kernels[0], kernels[2])
    n = kernels.shape[1]
    wavelengths, weights = luminance_wavelengths(POLYCHROMATIC_NODES)
    mean = sum(
        w * psf(eye, defocus_dpt=6.0, wavelength_nm=float(lam), method="hybrid", size_px=n,
                cache=False)
        for lam, w in zip(wavelengths, weights, strict=True)
    )
    assert np.abs(kernels[0] - mean).sum() < HYBRID_SET_L1_TOL
    flipped = vrr.psf_rgb(vrr.Eye(vrr.Wavefront({12: 0.1}, 6.0), chromatic="none"),
                          defocus_dpt=6.0, method="hybrid", size_px=n, cache=False)
    assert np.abs(flipped[0] - mean).sum() > 2 * HYBRID_SET_L1_TOL  # the LCA is visible


def test_the_hybrids_convolution_is_the_direct_full_sum() -> None:
    from vrr.pointspread.hybrid import _full_convolution

    rng = np.random.default_rng(7)
    a, b = rng.random((9, 7)), rng.random((4, 5))
    direct = np.zeros((12, 11))
    for i, j in np.ndindex(*b.shape):  # the shifted copies of a, one per tap of b
        direct[i : i + 9, j : j + 7] += b[i, j] * a
    assert np.abs(_full_convolution(a, b) - direct).max() < 1e-12
    assert np.abs(_full_convolution(a, b[::-1, ::-1]) - direct).max() > 1e-3
