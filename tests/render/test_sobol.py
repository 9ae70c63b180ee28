"""vrr's Owen-scrambled Sobol points against scipy's Sobol sequence and the net property."""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest
from scipy.stats import qmc

from vrr.render.sobol import SOBOL_DIMENSIONS, owen_sobol, sobol_matrices

M = 8  # 256 points


def _points(seed: int, pixels: int = 1) -> np.ndarray:
    n = 1 << M
    index = dr.arange(mi.UInt32, n * pixels)
    coordinates = owen_sobol(index % n, index // n + seed, M)
    return np.stack([np.array(c, dtype=np.float64) for c in coordinates], axis=1)


def test_the_direction_numbers_give_scipys_unscrambled_sobol_set():
    v = sobol_matrices()
    mine = np.zeros((1 << M, SOBOL_DIMENSIONS), dtype=np.uint32)
    for i in range(1 << M):
        for k in range(M):
            if (i >> k) & 1:
                mine[i] ^= v[:, k]
    reference = qmc.Sobol(SOBOL_DIMENSIONS, scramble=False).random_base2(M)
    as_set = {tuple(row) for row in np.round(mine / 2.0**32, 10)}
    assert as_set == {tuple(row) for row in np.round(reference, 10)}
    with pytest.raises(ValueError, match="dimensions must be 1 to 4"):
        sobol_matrices(5)


def test_owen_scrambling_keeps_the_net_and_gives_each_seed_its_own_set(variant):
    points = _points(seed=3)
    assert np.all((points >= 0.0) & (points < 1.0))
    # the pupil's pair (dimensions 1-2) is a (0, 8, 2)-net: one point in every elementary box
    for rows in range(M + 1):
        cells = np.floor(points[:, 0] * 2**rows) * 2 ** (M - rows) + np.floor(
            points[:, 1] * 2 ** (M - rows))
        assert len(np.unique(cells)) == 1 << M
    # each coordinate is stratified in 1-D: one point in each of the 256 intervals
    for d in range(SOBOL_DIMENSIONS):
        assert len(np.unique(np.floor(points[:, d] * (1 << M)))) == 1 << M
    other = _points(seed=4)
    assert not np.allclose(np.sort(points[:, 0]), np.sort(other[:, 0]), atol=1e-6)
    # over many pixels' sets, the mean of a coordinate product is that of independent uniforms
    many = _points(seed=0, pixels=64)
    assert np.mean(many[:, 0] * many[:, 2]) == pytest.approx(0.25, abs=2e-3)
