"""Spectral nodes placed by chromatic defocus (vrr.pointspread.focus_nodes) against the 5-nm
weighted sums, the colour PSFs' definition (issue 21)."""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from vrr.bench.psf_colour import monochromatic_psfs, weighted_sum
from vrr.optics.chromatic import chromatic_difference_dpt
from vrr.pointspread import spectral
from vrr.pointspread.focus_nodes import (
    GRID_NM,
    focus_cells,
    focus_nodes,
    node_count,
)

#: Issue 21's colour targets: the peak within 3 % and L1 within 5e-3 of the 5-nm sum
#: (``vrr bench psf_colour`` at 3 mm, +1 D: luminance 3.8e-3 / −1.9 %, retinal 2.6e-3 / +0.7 %;
#: the nodes before issue 21 gave 0.028 / −31 % and 0.074 / −80 %).
PEAK_REL_TOL = 0.03
L1_TOL = 5e-3
#: The cells' weights and first moments are the exact integrals of the piecewise-linear
#: weight; against 8-point Gauss-Legendre per 1-nm cell of the table only round-off remains.
EXACT_TOL = 1e-12
#: Analytic node PSFs (Gaussians whose width follows the chromatic blur): the rule's L1 from
#: the 5-nm sum of the same Gaussians is held to the issue's target. Measured 1.7e-3, 2.3e-3
#: and 0.8e-3 in the three cases; as many equal-V(λ) nodes give 0.012, 0.018 and 0.013.
ANALYTIC_L1_TOL = L1_TOL

WEIGHTS = {"V": spectral.cie_xyz(GRID_NM)[1], **{
    c: w for c, w in zip("RGB", spectral.srgb_weights(GRID_NM), strict=True)}}


def _gauss_moments(grid: np.ndarray, values: np.ndarray) -> tuple[float, float]:
    """``∫ w`` and ``∫ λ w`` of the piecewise-linear ``values`` on ``grid``, by 8-point
    Gauss-Legendre per cell (independent of the module's closed forms)."""
    x, w = np.polynomial.legendre.leggauss(8)
    t = 0.5 * (x + 1.0)
    h = np.diff(grid)[:, None]
    lam = grid[:-1, None] + h * t[None, :]
    v = values[:-1, None] * (1 - t) + values[1:, None] * t
    return float(np.sum(0.5 * h * w * v)), float(np.sum(0.5 * h * w * v * lam))


def _table_moments(name: str) -> tuple[float, float]:
    """V(λ): the CIE table's own 1-nm rows, 380-780 nm; R, G, B: the clipped sRGB weights as
    vrr samples them (clipping at 0 is not linear, so on the placement grid)."""
    if name == "V":
        grid, xyz = spectral.cie_table()
        keep = (grid >= 380.0) & (grid <= 780.0)
        return _gauss_moments(grid[keep], xyz[1][keep])
    return _gauss_moments(GRID_NM, WEIGHTS[name])


@pytest.mark.parametrize("name", ["V", "R", "G", "B"])
@pytest.mark.parametrize("pupil, defocus", [(3.0, 0.0), (7.0, 1.0), (7.0, 2.5)])
def test_weights_integrate_the_table_exactly(name: str, pupil: float, defocus: float) -> None:
    """The weights sum to the table's integral and the nodes are the cells' centroids: the rule
    is exact for a PSF linear in λ on each cell."""
    total = defocus + chromatic_difference_dpt(GRID_NM, 555.0)
    weight = WEIGHTS[name]
    centroids, masses, edges = focus_cells(weight, total, 0.5 * pupil,
                                           node_count(weight, total, 0.5 * pupil))
    mass, moment = _table_moments(name)
    assert masses.sum() == pytest.approx(mass, rel=EXACT_TOL)
    assert float(np.sum(masses * centroids)) == pytest.approx(moment, rel=EXACT_TOL)
    assert np.all(masses > 0) and np.all(np.diff(centroids) > 0)
    # every node lies inside its cell, where the weight is not zero
    assert np.all((edges[:, 0] < centroids) & (centroids < edges[:, 1]))
    assert np.all(np.interp(centroids, GRID_NM, weight) > 0)


def _gaussians(wavelengths: np.ndarray, pupil: float, defocus: float) -> np.ndarray:
    """Analytic PSFs (61 × 61 px, 0.5′): Gaussians of the chromatic blur plus diffraction."""
    x = np.arange(-30, 31) * 0.5
    r2 = x[None, :] ** 2 + x[:, None] ** 2
    blur = pupil * np.abs(defocus + chromatic_difference_dpt(wavelengths, 555.0)) * 3.438 / 4
    sigma = np.hypot(blur, 0.42 * wavelengths * 1e-9 / (pupil * 1e-3) / 2.909e-4)
    images = np.exp(-0.5 * r2[None] / sigma[:, None, None] ** 2)
    return images / images.sum(axis=(1, 2), keepdims=True)


@pytest.mark.parametrize("pupil, defocus", [(3.0, 0.0), (3.0, 1.0), (7.0, 1.0)])
def test_analytic_node_psfs_match_their_5nm_sum(pupil: float, defocus: float) -> None:
    grid = np.arange(380.0, 781.0, 5.0)
    v = spectral.cie_xyz(grid)[1]
    reference = np.tensordot(v, _gaussians(grid, pupil, defocus), 1)
    reference /= reference.sum()
    total = defocus + chromatic_difference_dpt(GRID_NM, 555.0)
    lam, weights = focus_nodes(WEIGHTS["V"], total, 0.5 * pupil)
    image = np.tensordot(weights, _gaussians(lam, pupil, defocus), 1)
    assert np.abs(image - reference).sum() < ANALYTIC_L1_TOL
    # as many equal-V(λ) nodes (before issue 21) do worse: the check can fail
    old, old_weights = spectral.luminance_wavelengths(lam.size)
    old_image = np.tensordot(old_weights, _gaussians(old, pupil, defocus), 1)
    assert np.abs(old_image - reference).sum() > ANALYTIC_L1_TOL


def test_luminance_and_retinal_sets_at_plus_1_dpt_match_the_5nm_sums() -> None:
    """3 mm at +1 D (in focus near 436 nm, where V(λ) is small but the PSF sharp): each channel
    against its own weight's 5-nm sum of wave PSFs on the set's field."""
    sets = {}
    for mode in ("luminance", "retinal"):
        eye = vrr.Eye(vrr.Wavefront({}, 3.0, 555.0), chromatic=mode)
        sets[mode] = vrr.psf_rgb(eye, defocus_dpt=1.0, method="wave", cache=False)
    field = max(image.shape[-1] for image in sets.values())
    grid, images = monochromatic_psfs(eye, 1.0, field)
    weights = {"luminance": spectral.cie_xyz(grid)[1:2], "retinal": spectral.srgb_weights(grid)}
    for mode, image in sets.items():
        for c, weight in enumerate(weights[mode]):
            reference = weighted_sum(images, weight, image.shape[-1])
            assert np.abs(image[c] - reference).sum() < L1_TOL, (mode, c)
            assert abs(image[c].max() / reference.max() - 1.0) < PEAK_REL_TOL, (mode, c)
    # the equal-weight nodes used before miss the wavelength in focus: the check can fail
    old, old_weights = spectral.luminance_wavelengths(9)
    old_images = np.array([vrr.psf(eye, defocus_dpt=1.0, wavelength_nm=float(lam),
                                   method="wave", size_px=field, cache=False) for lam in old])
    old_image = np.tensordot(old_weights, old_images, 1)
    reference = weighted_sum(images, weights["luminance"][0], field)
    assert old_image.max() / reference.max() - 1.0 < -0.2


def test_nodes_reach_the_wavelength_in_focus_that_v_alone_leaves_out() -> None:
    """At +1 D (in focus near 436 nm) the nodes follow the PSF's change into the blue, where
    as many equal-V(λ)-weight nodes start near 480 nm."""
    v = WEIGHTS["V"]
    equal, _ = spectral.luminance_wavelengths(18)
    at_1, weights = focus_nodes(v, 1.0 + chromatic_difference_dpt(GRID_NM, 555.0), 1.5, 18)
    assert np.sum(at_1 < 450.0) >= 2 > np.sum(equal < 450.0)
    assert weights.sum() == pytest.approx(1.0, abs=1e-12)


def test_the_red_channels_blue_lobe_gets_its_own_nodes() -> None:
    """The clipped red weight is positive near 380-460 nm and again beyond 550 nm; the gap
    between gets no node, the lobe at least one."""
    red = WEIGHTS["R"]
    lam, _ = focus_nodes(red, 2.0 + chromatic_difference_dpt(GRID_NM, 555.0), 3.5)
    assert np.any(lam < 461.0)
    assert np.all(np.interp(lam, GRID_NM, red) > 0)


def test_bad_grids_are_refused() -> None:
    with pytest.raises(ValueError, match="GRID_NM"):
        focus_nodes(np.ones(10), np.zeros(10), 1.5, 5)
    with pytest.raises(ValueError, match="weight"):
        focus_nodes(-np.ones(GRID_NM.size), np.zeros(GRID_NM.size), 1.5, 5)
    with pytest.raises(ValueError, match="pupil_radius_mm"):
        focus_nodes(np.ones(GRID_NM.size), np.zeros(GRID_NM.size), 0.0, 5)


def test_the_count_falls_beyond_the_calibrated_range() -> None:
    """Beyond 3 D the count falls as 1/|Δ| (half of 3 D's at ±6 D), never below 3."""
    from vrr.pointspread.focus_nodes import eye_nodes

    eye = vrr.Eye(vrr.Wavefront({}, 7.0, 555.0), chromatic="luminance")

    def count(defocus: float) -> int:
        return eye_nodes(eye, defocus, 3, 1)[0].shape[1]

    for sign in (1.0, -1.0):
        assert abs(count(6.0 * sign) - count(3.0 * sign) / 2) <= 1
    assert count(300.0) == 3
