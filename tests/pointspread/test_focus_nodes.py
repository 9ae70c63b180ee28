"""Spectral nodes placed by chromatic defocus (vrr.pointspread.focus_nodes) against the 5-nm
V(λ) sum, the luminance PSF's definition (issue 21)."""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from vrr.optics.chromatic import chromatic_difference_dpt
from vrr.pointspread import psf, spectral
from vrr.pointspread.focus_nodes import GRID_NM, focus_nodes

#: Issue 21's colour targets: the peak within 3 % and L1 within 5e-3 of the 5-nm V(λ) sum
#: (measured at 3 mm, +1 D: +0.6 % and 4.1e-3; the nodes before issue 21 gave −31 % and 0.028).
PEAK_REL_TOL = 0.03
LUMINANCE_L1_TOL = 5e-3


def _embed(image: np.ndarray, n: int) -> np.ndarray:
    out = np.zeros((n, n))
    lo = (n - image.shape[0]) // 2
    out[lo : lo + image.shape[0], lo : lo + image.shape[0]] = image
    return out


def _sum(eye, defocus, wavelengths, weights) -> np.ndarray:
    images = [psf(eye, defocus_dpt=defocus, wavelength_nm=float(lam), method="wave", cache=False)
              for lam in wavelengths]
    n = max(image.shape[0] for image in images)
    total = sum(w * _embed(im, n) for w, im in zip(weights, images, strict=True))
    return total / total.sum()


def _errors(image: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    n = max(image.shape[0], reference.shape[0])
    a, r = _embed(image, n), _embed(reference, n)
    return float(np.abs(a - r).sum()), float(a.max() / r.max() - 1.0)


def test_luminance_psf_at_plus_1_dpt_matches_the_5nm_sum() -> None:
    """At +1 D the wavelength in focus is near 436 nm, where V(λ) is small but the PSF sharp."""
    eye = vrr.Eye(vrr.Wavefront({}, 3.0, 555.0), chromatic="luminance")
    grid = np.arange(380.0, 781.0, 5.0)
    reference = _sum(eye, 1.0, grid, spectral.cie_xyz(grid)[1])
    l1, peak = _errors(vrr.psf_rgb(eye, defocus_dpt=1.0, method="wave", cache=False)[0],
                       reference)
    assert l1 < LUMINANCE_L1_TOL
    assert abs(peak) < PEAK_REL_TOL
    # the equal-weight nodes used before miss the wavelength in focus: the check can fail
    old, old_weights = spectral.luminance_wavelengths(9)
    _, old_peak = _errors(_sum(eye, 1.0, old, old_weights), reference)
    assert old_peak < -0.2


def test_nodes_reach_the_wavelength_in_focus_that_v_alone_leaves_out() -> None:
    """At +1 D (in focus near 436 nm) the nodes follow the PSF's change into the blue, where
    as many equal-V(λ)-weight nodes start near 480 nm; at 0 D they do not go there."""
    v = spectral.cie_xyz(GRID_NM)[1]
    equal, _ = spectral.luminance_wavelengths(18)
    at_1, weights = focus_nodes(v, 1.0 + chromatic_difference_dpt(GRID_NM, 555.0), 1.5, 18)
    at_0, _ = focus_nodes(v, chromatic_difference_dpt(GRID_NM, 555.0), 1.5, 18)
    assert np.sum(at_1 < 450.0) >= 2 > np.sum(equal < 450.0)
    assert np.sum(at_1 < 450.0) > np.sum(at_0 < 450.0) or at_1[0] < at_0[0]
    assert np.all(np.diff(at_1) > 0)
    assert np.all(weights > 0) and weights.sum() == pytest.approx(1.0, abs=1e-12)
    # each node's weight is its band's V(λ) mass: the weighted mean is V's centroid
    centroid = np.trapezoid(v * GRID_NM, GRID_NM) / np.trapezoid(v, GRID_NM)
    assert float(np.sum(weights * at_1)) == pytest.approx(centroid, abs=3.0)


def test_bad_grids_are_refused() -> None:
    with pytest.raises(ValueError, match="GRID_NM"):
        focus_nodes(np.ones(10), np.zeros(10), 1.5, 5)
    with pytest.raises(ValueError, match="weight"):
        focus_nodes(-np.ones(GRID_NM.size), np.zeros(GRID_NM.size), 1.5, 5)
