"""The blocking states with one lag per plane, and the plane counts the blocking rules use.

Checked against a direct sum over the planes (what :class:`vrr.layered.canvas.Occluders` keeps
running) and against the inequalities the counts are defined by.
"""

from __future__ import annotations

import numpy as np
import pytest

from vrr.layered.canvas import Occluders
from vrr.layered.occlusion import (
    exempt_planes_for,
    lattice_counts,
    separate_planes_for,
    separate_planes_of,
)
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


@pytest.mark.parametrize("finest", [0.125, 0.0625])
def test_on_a_lattice_finer_near_the_focus_coarse_planes_are_blocked_as_on_the_uniform_one(
        finest):
    sharp, step = 1.1, 0.25
    fine = plane_vergences(sharp, step, 6.0, finest_dpt=finest)
    coarse = plane_vergences(sharp, step, 6.0)
    for count in (exempt_planes_for(step), separate_planes_for(step)):
        per_plane = lattice_counts(fine, sharp, step, count)
        assert lattice_counts(coarse, sharp, step, count) == tuple(
            count if k + count < coarse.size else coarse.size - k for k in range(coarse.size))
        for k, n in enumerate(per_plane):
            assert n >= 1
            i = int(np.searchsorted(coarse, fine[k] + 1e-9)) - 1  # the coarse plane at or below
            if i + count >= coarse.size:  # nothing that far nearer, on either lattice
                assert k + n == fine.size
            else:  # blocked from the same vergence as the coarse plane below it
                assert fine[k + n] == pytest.approx(coarse[i + count], abs=1e-12)
    assert exempt_planes_for(step, fine, sharp) == lattice_counts(fine, sharp, step, 2)
    assert exempt_planes_for(step, coarse, sharp) == 2  # a uniform lattice: one count


def test_a_uniform_colour_stays_uniform_on_a_lattice_finer_near_the_focus(rng):
    # the per-plane counts must keep the normalised composite exact for one colour over any
    # depth map (box PSFs growing with the defocus, a 5 mm pupil's lattice)
    from vrr import Eye, Wavefront, simulate

    def boxes(defocus_dpt):
        n = 2 * round(8 * abs(defocus_dpt)) + 1
        return np.full((3, n, n), 1.0 / n**2)

    depth = np.exp(rng.uniform(np.log(0.4), np.log(4.0), (40, 40))).astype(np.float32)
    depth[:, :20] = np.sort(depth[:, :20], axis=0)  # a slanted part and a noisy part
    eye = Eye(Wavefront({}, 5.0), chromatic=False)
    out = simulate(np.full((40, 40, 3), 0.3, np.float32), depth, eye, focus_distance_m=1.0,
                   step_dpt="auto", kernels=boxes, progress=False, subapertures=1)
    np.testing.assert_allclose(out, 0.3, rtol=1e-5)


def test_the_2d_rule_is_kept_behind_a_switch(monkeypatch):
    import vrr.layered.occlusion as occlusion

    planes = plane_vergences(1.1, 0.25, 6.0)
    monkeypatch.setattr(occlusion, "BLOCKING_RULE", "2D")
    assert separate_planes_of(planes, 1.1, pupil_diameter_mm=5.0, pitch_arcmin=0.5,
                              step_dpt=0.25) == separate_planes_for(0.25)


#: The rule from the optics must beat the 2 D rule by at least this against the ray gather on
#: the three cards below (measured 2.8 and 3.1 dB at 6 and 12 px; the 2 D rule counts the
#: middle card's hidden part as blocking the wall a second time along the near card's blur).
OPTICS_GAIN_DB = 1.0


@pytest.mark.parametrize("visible_px", [6, 12])
def test_in_front_of_the_focus_the_optics_rule_is_closer_to_the_ray_gather(monkeypatch,
                                                                             visible_px):
    """A card at 3.3 D over a card at 2 D over a sharp wall at 1 D (all at or in front of the
    focus, 1.3 D apart: the 2 D rule does not separate the cards); the middle card shows
    ``visible_px`` beyond the near one, inside the near card's blur (24 px)."""
    import vrr.layered.occlusion as occlusion
    from tests.helpers import PITCH_ARCMIN, disk_kernels, psnr, texture
    from vrr import Eye, Wavefront
    from vrr.layered import simulate
    from vrr.layered.reference import ray_gather

    size, pupil_mm = 96, 3.0
    near_m, mid_m, wall_m = 0.3, 0.5, 1.0
    rng = np.random.default_rng(22)
    wall, mid, near = (lo + (0.9 - lo) * texture(rng, (size, size), s)
                       for lo, s in ((0.1, 4), (0.2, 5), (0.3, 6)))
    on_near = np.zeros((size, size))
    on_near[:, : size // 3] = 1.0
    on_mid = np.zeros((size, size))
    on_mid[:, : size // 3 + visible_px] = 1.0
    truth = ray_gather([(near_m, near, on_near), (mid_m, mid, on_mid),
                        (wall_m, wall, np.ones((size, size)))],
                       pupil_diameter_mm=pupil_mm, sharp_dpt=1 / wall_m,
                       pitch_arcmin=PITCH_ARCMIN, samples=1024)
    n, m = on_near[..., None] > 0, on_mid[..., None] > 0
    front = np.where(n, near, np.where(m, mid, wall)).astype(np.float32)
    depth = np.where(on_near > 0, near_m, np.where(on_mid > 0, mid_m, wall_m)).astype(np.float32)
    behind = (np.where(n, mid, np.where(m, wall, 0.0)).astype(np.float32),
              np.where(on_near > 0, mid_m, np.where(on_mid > 0, wall_m, np.inf))
              .astype(np.float32))
    eye = Eye(Wavefront({}, pupil_mm), chromatic=False)
    inner = (slice(8, -8), slice(8, -8))
    scores = {}
    for rule in ("2D", "optics"):
        monkeypatch.setattr(occlusion, "BLOCKING_RULE", rule)
        out = simulate(front, depth, eye, focus_distance_m=wall_m, behind=[behind],
                       kernels=lambda d: disk_kernels(d, pupil_mm), progress=False)
        scores[rule] = psnr(out[inner], truth[inner])
    assert scores["optics"] > scores["2D"] + OPTICS_GAIN_DB, scores
