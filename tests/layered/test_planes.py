"""Dioptric planes: RAYS's 41 planes, the just-noticeable-blur step, the lattice, the split."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.helpers import PUPIL_MM, disk_kernels
from vrr import Eye, Wavefront
from vrr.layered import jnd_step_dpt, planes_for, simulate
from vrr.layered.planes import (
    RAYS_STEP_DPT,
    WEBER_FRACTION,
    auto_steps_dpt,
    plane_vergences,
    split,
)


@pytest.fixture
def clear_eye():
    return Eye(Wavefront({}, PUPIL_MM), chromatic=False)


class TestStratify:
    def test_rays_step_is_41_planes_0_to_10_dpt(self, clear_eye):
        planes = planes_for(clear_eye, math.inf, step_dpt=0.25)
        np.testing.assert_allclose(planes, np.arange(41) * 0.25, atol=1e-12)

    def test_the_default_is_rays_lattice_with_the_finer_planes_next_to_the_focus(self,
                                                                                 clear_eye):
        finest = auto_steps_dpt(clear_eye.pupil_diameter_mm)[1]
        planes = planes_for(clear_eye, 1.0)
        np.testing.assert_allclose(planes, plane_vergences(1.0, 0.25, 10.0, finest_dpt=finest))
        # each finer step s adds its odd multiples within 2 s / w = 4 s: ±s and ±3s
        assert planes.size == 41 + 4 * round(math.log2(0.25 / finest))

    def test_jnd_step_reproduces_rays_and_scales_with_pupil(self):
        # RAYS: 1' over a 2.4 mm pupil is 0.12 D; twice that, rounded, is their 0.25 D
        assert jnd_step_dpt(2.4) == 0.25
        assert jnd_step_dpt(6.0) == 0.125
        assert jnd_step_dpt(7.0) == 0.0625
        # a larger pupil never gets a coarser step
        steps = [jnd_step_dpt(p) for p in np.linspace(1.0, 8.0, 30)]
        assert all(a >= b for a, b in zip(steps, steps[1:], strict=False))

    def test_auto_step_follows_the_pupil(self):
        # next to the focus the pupil's just-noticeable step, RAYS's 0.25 D from 2 · 0.25 / w out
        eye = Eye(Wavefront({}, 6.0), chromatic=False)
        planes = planes_for(eye, math.inf, step_dpt="auto")
        steps = np.diff(planes)
        np.testing.assert_allclose(steps[planes[:-1] < 0.5 - 1e-9], jnd_step_dpt(6.0))
        np.testing.assert_allclose(steps[planes[:-1] > 0.5 - 1e-9], RAYS_STEP_DPT)
        assert auto_steps_dpt(2.4) == (0.25, 0.125)  # at most half RAYS's step
        assert auto_steps_dpt(7.0) == (0.25, jnd_step_dpt(7.0))
        assert auto_steps_dpt(1.0) == (jnd_step_dpt(1.0), jnd_step_dpt(1.0) / 2)

    def test_lattice_holds_the_sharp_vergence(self):
        planes = plane_vergences(2.22, 0.25, 10.0)
        assert np.any(np.abs(planes - 2.22) < 1e-12)
        assert planes[0] == 0.0 and planes[-1] == 10.0
        assert np.all(np.diff(planes) <= 0.25 + 1e-12) and np.all(np.diff(planes) > 0)

    def test_split_is_linear_and_sums_to_one(self, rng):
        planes = plane_vergences(0.3, 0.25, 4.0)
        v = rng.uniform(0, 4.0, 1000)
        lower, t = split(v, planes)
        recon = (1 - t) * planes[lower] + t * planes[lower + 1]
        np.testing.assert_allclose(recon, v, atol=1e-12)

    def test_natural_eye_plane_at_its_sharp_distance_is_unblurred(self):
        # an uncorrected -2 D myope focusing at infinity sees 0.5 m sharply: that plane's
        # defocus must be 0, the sky's -2 D
        eye = Eye(Wavefront.from_prescription(-2.0, pupil_diameter_mm=4.0), focusing="natural",
                  age_years=70, chromatic=False)
        asked = []

        def kernels(d):
            asked.append(d)
            return np.ones((3, 1, 1))

        depth = np.full((8, 8), 0.5)
        depth[:, :4] = np.inf
        simulate(np.ones((8, 8, 3)), depth, eye, focus_distance_m=math.inf, kernels=kernels)
        assert min(abs(d) for d in asked) < 1e-9
        assert any(abs(d + 2.0) < 0.13 for d in asked)
        assert all(d > -2.0 - 1e-9 for d in asked)

    def test_only_planes_holding_pixels_are_computed(self, clear_eye):
        asked = []

        def kernels(d):
            asked.append(d)
            return np.ones((3, 1, 1))

        depth = np.full((8, 8), 1.0)
        depth[:, 4:] = 0.25  # 1 D and 4 D, both on the lattice anchored at 1 D
        simulate(np.ones((8, 8, 3)), depth, clear_eye, focus_distance_m=1.0, kernels=kernels)
        assert sorted(asked) == [0.0, 3.0]


def test_a_step_that_would_make_too_many_planes_is_refused_before_any_work(clear_eye):
    from vrr.layered.planes import MAX_PLANES

    # 0.01 D over 10 D is the finest allowed: with the sharp vergence off the 0.01 D lattice,
    # 0, 0.005, 0.015, ..., 9.995 and 10 are exactly MAX_PLANES planes
    assert plane_vergences(0.005, 0.01, 10.0).size == MAX_PLANES
    with pytest.raises(ValueError,
                       match=r"step_dpt 1e-06 D over max_dpt 10 D .* more than the 1002"):
        plane_vergences(0.0, 1e-6, 10.0)
    rgb = np.zeros((8, 8, 3), np.float32)
    with pytest.raises(ValueError, match="step_dpt"):  # the Python API too, not only the CLI
        simulate(rgb, np.ones((8, 8), np.float32), clear_eye, focus_distance_m=1.0,
                 step_dpt=1e-6, max_dpt=10.0, progress=False)


#: Vergences within this are one plane (the lattice's round-off is ~1e-15 D).
SAME_DPT = 1e-9
#: Largest RMS error of a surface between planes on the finer lattice relative to the uniform
#: one's. Two disks' blend differs from the midway disk on the annulus between their edges,
#: whose width is the step: first order in it, so a half step takes off about a third (0.62
#: next to the focus, 0.73 one fine step out, 5 mm pupil, 0.5'); 0.8 leaves room for the
#: disks' pixel rounding, and a lattice that were not finer there would give 1.
BLEND_RATIO = 0.8


class TestFinerNearTheFocus:
    """The lattice with ``finest_dpt``: nested, anchored, and its relative step bounded."""

    @pytest.mark.parametrize("sharp", [0.0, 0.37, 2.2, 9.9, -0.4])
    @pytest.mark.parametrize("finest", [0.125, 0.0625, 0.03125])
    def test_nested_anchored_and_whole_finest_steps(self, sharp, finest):
        fine = plane_vergences(sharp, 0.25, 10.0, finest_dpt=finest)
        coarse = plane_vergences(sharp, 0.25, 10.0)
        coarser_floor = plane_vergences(sharp, 0.25, 10.0, finest_dpt=2 * finest)
        for subset in (coarse, coarser_floor):
            assert np.all(np.min(np.abs(subset[:, None] - fine[None]), axis=1) < SAME_DPT)
        if 0.0 < sharp < 10.0:
            assert np.min(np.abs(fine - sharp)) < SAME_DPT
        inner = (fine[1:-1] - sharp) / finest
        np.testing.assert_allclose(inner, np.round(inner), atol=1e-9)
        assert np.all(np.diff(fine) > 0) and np.all(np.diff(fine) <= 0.25 + SAME_DPT)

    @pytest.mark.parametrize("finest", [0.125, 0.0625])
    def test_relative_step_is_bounded_and_uniform_far_out(self, finest):
        sharp = 4.1
        planes = plane_vergences(sharp, 0.25, 10.0, finest_dpt=finest)
        a, b = planes[1:-2], planes[2:-1]  # consecutive planes, the ends left out
        defocus = np.minimum(np.abs(a - sharp), np.abs(b - sharp))
        # a step is the floor, or at most WEBER_FRACTION of the defocus nearer the focus
        assert np.all((b - a <= finest + SAME_DPT)
                      | (b - a <= WEBER_FRACTION * defocus + SAME_DPT))
        # from 2 · step / w out it is the uniform lattice; within 2 finest / w only the floor
        far = np.abs(planes - sharp) >= 2 * 0.25 / WEBER_FRACTION - SAME_DPT
        coarse = plane_vergences(sharp, 0.25, 10.0)
        np.testing.assert_allclose(planes[far], coarse[np.abs(coarse - sharp)
                                                       >= 2 * 0.25 / WEBER_FRACTION - SAME_DPT])
        near = np.abs(a - sharp) < 2 * finest / WEBER_FRACTION - SAME_DPT
        np.testing.assert_allclose((b - a)[near], finest)

    def test_split_weights_partition_unity_and_interpolate(self, rng):
        planes = plane_vergences(1.3, 0.25, 4.0, finest_dpt=0.0625)
        v = rng.uniform(0, 4.0, 2000)
        lower, t = split(v, planes)
        assert np.all((t >= 0) & (t <= 1))
        weights = np.zeros((v.size, planes.size))
        np.add.at(weights, (np.arange(v.size), lower), 1 - t)
        np.add.at(weights, (np.arange(v.size), lower + 1), t)
        np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=1e-12)
        np.testing.assert_allclose(weights @ planes, v, atol=1e-12)

    def test_a_floor_that_is_not_a_power_of_two_fraction_is_refused(self):
        with pytest.raises(ValueError, match="finest_dpt must be step_dpt"):
            plane_vergences(1.0, 0.25, 4.0, finest_dpt=0.1)
        with pytest.raises(ValueError, match="finest_dpt must be step_dpt"):
            plane_vergences(1.0, 0.25, 4.0, finest_dpt=0.5)

    # next to the focus, and one fine step further out
    @pytest.mark.parametrize("defocus", [0.0625, 0.3125])
    def test_blend_error_near_the_focus_shrinks(self, defocus):
        # a textured surface between two planes gets a blend of their PSFs; against the PSF at
        # its own vergence (disks of the geometric blur, RAYS §6.1) the finer lattice errs less
        def disk(defocus_dpt):
            return disk_kernels(defocus_dpt, 5.0)

        rng = np.random.default_rng(5)
        rgb = rng.uniform(0.2, 0.8, (64, 64, 3)).astype(np.float32)
        depth = np.full((64, 64), 1.0 / (1.0 + defocus), np.float32)
        eye = Eye(Wavefront({}, 5.0), chromatic=False)
        view = dict(focus_distance_m=1.0, max_dpt=3.0, progress=False, subapertures=1)
        exact = simulate(rgb, depth, eye, kernels=lambda d: disk(defocus), **view)
        errors = [float(np.sqrt(np.mean((simulate(rgb, depth, eye, kernels=disk, step_dpt=step,
                                                  **view) - exact)[12:-12, 12:-12] ** 2)))
                  for step in (0.25, "auto")]
        assert errors[1] < BLEND_RATIO * errors[0]


def test_auto_subapertures_add_their_correction_to_the_finer_lattices_composite():
    # a wall 0.125 D behind the focus (a plane of the finer lattice only) seen past a card 1 D
    # nearer, an eye with coma and astigmatism: "auto" takes the cells at the card's edge
    # (their correction on the 0.25 D lattice) and is elsewhere the finer lattice's one-aperture
    # frame to the bit, not the 0.25 D lattice's
    rng = np.random.default_rng(22)
    height, width, card_columns = 48, 192, 24
    wall = (0.1 + 0.8 * np.kron(rng.random((height // 4, width // 4, 3)),
                                np.ones((4, 4, 1)))).astype(np.float32)
    on_card = np.zeros((height, width), dtype=bool)
    on_card[:, :card_columns] = True
    front = np.where(on_card[..., None], np.float32(0.5), wall)
    depth = np.where(on_card, 0.5, 1.0).astype(np.float32)
    behind = [(np.where(on_card[..., None], wall, 0).astype(np.float32),
               np.where(on_card, 1.0, np.inf).astype(np.float32))]
    eye = Eye(Wavefront({7: 0.6, 3: 0.3}, PUPIL_MM), chromatic=False)
    view = dict(focus_distance_m=1.0 / (1.0 - 0.125), behind=behind, kernels=disk_kernels,
                progress=False)
    auto = simulate(front, depth, eye, subapertures="auto", **view)
    one = simulate(front, depth, eye, subapertures=1, **view)
    coarse = simulate(front, depth, eye, subapertures=1, step_dpt=0.25, **view)
    far = slice(width - 24, None)  # beyond the card's crop (its blur, 10 px, in whole tiles)
    near = np.abs(auto - one)[:, :card_columns + 10]
    assert near.max() > 1e-3  # the cells' correction at the card's edge
    np.testing.assert_array_equal(auto[:, far], one[:, far])
    assert np.abs(one - coarse)[:, far].max() > 1e-3  # the wall is on a finer plane
