"""Dioptric planes: RAYS's 41 planes, the just-noticeable-blur step, the lattice, the split."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.helpers import PUPIL_MM
from vrr import Eye, Wavefront
from vrr.layered import jnd_step_dpt, planes_for, simulate
from vrr.layered.planes import plane_vergences, split


@pytest.fixture
def clear_eye():
    return Eye(Wavefront({}, PUPIL_MM), chromatic=False)


class TestStratify:
    def test_rays_default_is_41_planes_0_to_10_dpt(self, clear_eye):
        planes = planes_for(clear_eye, math.inf)
        np.testing.assert_allclose(planes, np.arange(41) * 0.25, atol=1e-12)

    def test_jnd_step_reproduces_rays_and_scales_with_pupil(self):
        # RAYS: 1' over a 2.4 mm pupil is 0.12 D; twice that, rounded, is their 0.25 D
        assert jnd_step_dpt(2.4) == 0.25
        assert jnd_step_dpt(6.0) == 0.125
        assert jnd_step_dpt(7.0) == 0.0625
        # a larger pupil never gets a coarser step
        steps = [jnd_step_dpt(p) for p in np.linspace(1.0, 8.0, 30)]
        assert all(a >= b for a, b in zip(steps, steps[1:], strict=False))

    def test_auto_step_follows_the_pupil(self):
        eye = Eye(Wavefront({}, 6.0), chromatic=False)
        planes = planes_for(eye, math.inf, step_dpt="auto")
        np.testing.assert_allclose(np.diff(planes), jnd_step_dpt(6.0))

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
