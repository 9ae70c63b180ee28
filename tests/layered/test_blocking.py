"""The blocking states with one lag per plane, and the plane counts the blocking rules use.

Checked against a direct sum over the planes (what :class:`vrr.layered.canvas.Occluders` keeps
running) and against the inequalities the counts are defined by.
"""

from __future__ import annotations

import numpy as np
import pytest

from vrr.layered.canvas import Occluders
from vrr.layered.occlusion import separate_planes_for, separate_planes_of
from vrr.layered.planes import plane_vergences

SHAPE = (6, 7)


def _planes(rng, count):
    """Random windows, coverages and upper halves for ``count`` planes (some without pixels)."""
    out = []
    for _ in range(count):
        if rng.random() < 0.2:
            out.append(None)
            continue
        r0, c0 = rng.integers(0, 3, size=2)
        win = (slice(int(r0), int(r0) + 4), slice(int(c0), int(c0) + 5))
        cov = rng.random((1, 4, 5)).astype(np.float32) * 0.3
        out.append((win, cov, cov * rng.random((1, 4, 5)).astype(np.float32)))
    return out


def _direct(planes, j, lag):
    """``clip(1 − Σ_{k > j+lag} w_k − w⁺_{j+lag}, 0, 1)`` over the whole shape."""
    blocked = np.zeros((1, *SHAPE), dtype=np.float64)
    for k, entry in enumerate(planes):
        if entry is None or k < j + lag:
            continue
        win, cov, upper = entry
        blocked[(slice(None), *win)] += upper if k == j + lag else cov
    return np.clip(1.0 - blocked, 0.0, 1.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_per_plane_lags_match_the_direct_sum(seed):
    rng = np.random.default_rng(seed)
    count = 9
    planes = _planes(rng, count)
    lags = [int(x) for x in rng.integers(1, 5, size=count)]
    state = Occluders(SHAPE, lags, channels=1)
    whole = (slice(0, SHAPE[0]), slice(0, SHAPE[1]))
    for j in range(count - 1, -1, -1):  # nearest first, as the plane loop goes
        np.testing.assert_allclose(state.transmittance(whole), _direct(planes, j, lags[j]),
                                   atol=1e-6)
        if planes[j] is None:
            state.skip()
        else:
            state.push(*planes[j])


def test_one_lag_for_all_is_the_same_as_that_lag_per_plane():
    rng = np.random.default_rng(3)
    planes = _planes(rng, 8)
    one, many = Occluders(SHAPE, 3, channels=1), Occluders(SHAPE, [3] * 8, channels=1)
    whole = (slice(0, SHAPE[0]), slice(0, SHAPE[1]))
    for j in range(7, -1, -1):
        np.testing.assert_array_equal(one.transmittance(whole), many.transmittance(whole))
        for state in (one, many):
            state.skip() if planes[j] is None else state.push(*planes[j])


@pytest.mark.parametrize("pupil_mm", [2.0, 5.0])
def test_in_front_of_the_focus_planes_separate_where_the_parallax_passes_the_blur(pupil_mm):
    sharp, step, pitch = 1.1, 0.25, 0.5
    planes = plane_vergences(sharp, step, 6.0)
    counts = separate_planes_of(planes, sharp, pupil_diameter_mm=pupil_mm, pitch_arcmin=pitch,
                                step_dpt=step)
    two = separate_planes_for(step)
    # a pixel of parallax across the pupil radius, in D: pitch (rad) / radius (m)
    pixel_dpt = pitch * np.pi / (180 * 60) / (0.5e-3 * pupil_mm)
    for k, n in enumerate(counts):
        if planes[k] < sharp - 1e-9:  # behind the focus: the 2 D rule
            assert n == two
            continue
        need = max(planes[k] - sharp, pixel_dpt)
        assert 1 <= n <= two
        if n < two and k + n < planes.size:
            assert planes[k + n] - planes[k] >= need - 1e-9
        if 1 < n < planes.size - k:  # nothing nearer than that is separate
            assert planes[k + n - 1] - planes[k] < need


def test_the_2d_rule_is_kept_behind_a_switch(monkeypatch):
    import vrr.layered.occlusion as occlusion

    planes = plane_vergences(1.1, 0.25, 6.0)
    monkeypatch.setattr(occlusion, "BLOCKING_RULE", "2D")
    assert separate_planes_of(planes, 1.1, pupil_diameter_mm=5.0, pitch_arcmin=0.5,
                              step_dpt=0.25) == separate_planes_for(0.25)
