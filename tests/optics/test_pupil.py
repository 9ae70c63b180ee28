"""Exact cell coverage of the pupil disk (the wave PSF's anti-aliased rim)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vrr.optics.pupil import disk_cell_coverage, disk_cell_coverage_rim

#: Brute force: 800² sub-cells per cell count the area to ~1/800 of the rim's length through
#: the cell in sub-cells, about 1e-3 of a cell at worst (measured under 2e-5 at 1000²).
BRUTE_TOL = 2e-3


@pytest.mark.parametrize("step, radius", [(0.1, 2.03), (0.25, 1.0), (0.05, 0.61)])
def test_rim_cells_match_brute_force_area(step: float, radius: float, rng) -> None:
    half = math.ceil(radius / step) + 1
    u = np.arange(-half, half + 1) * step
    coverage = disk_cell_coverage(u, u, radius)
    rim = np.argwhere((coverage > 0) & (coverage < 1))
    assert len(rim) > 8
    offsets = (np.arange(800) + 0.5) / 800 * step - 0.5 * step
    for i, j in rim[rng.choice(len(rim), 8, replace=False)]:
        xs, ys = u[j] + offsets, u[i] + offsets
        brute = np.mean(np.hypot(xs[None, :], ys[:, None]) <= radius)
        assert coverage[i, j] == pytest.approx(brute, abs=BRUTE_TOL)


@pytest.mark.parametrize("step, radius", [(0.1, 2.03), (0.037, 2.0), (0.3, 1.0)])
def test_rim_indices_are_the_partly_covered_cells(step: float, radius: float) -> None:
    half = math.ceil(radius / step) + 1
    u = np.arange(-half, half + 1) * step
    coverage, rim = disk_cell_coverage_rim(u[half - 2 :], u, radius)  # a block, as the PSF's
    expected = np.nonzero((coverage > 0) & (coverage < 1))
    assert len(rim[0]) > 8
    np.testing.assert_array_equal(rim[0], expected[0])
    np.testing.assert_array_equal(rim[1], expected[1])
    np.testing.assert_array_equal(coverage, disk_cell_coverage(u[half - 2 :], u, radius))


@pytest.mark.parametrize("step, radius", [(0.1, 2.03), (0.037, 2.0), (0.3, 1.0)])
def test_area_and_centroid_are_the_disks(step: float, radius: float) -> None:
    half = math.ceil(radius / step) + 1
    u = np.arange(-half, half + 1) * step
    coverage = disk_cell_coverage(u, u, radius)
    assert coverage.sum() * step * step == pytest.approx(math.pi * radius**2, rel=1e-12)
    assert abs(float((coverage * u[None, :]).sum())) < 1e-9
    assert coverage.min() >= 0.0 and coverage.max() <= 1.0
    # a cell wholly inside is 1, one wholly outside 0
    assert coverage[half, half] == 1.0 and coverage[0, 0] == 0.0
