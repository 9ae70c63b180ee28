"""vrr.simulate: stratification, convolution, compositing against physical truth.

Most tests use analytic kernels (delta, uniform disk) through the ``kernels=`` hook so they test
the layering itself; the ones that name the PSF engine use ``vrr.psf_rgb``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import fftconvolve

import vrr
from vrr import Eye, Wavefront
from vrr.layered import jnd_step_dpt, planes_for, simulate
from vrr.layered import composite
from vrr.layered.convolve import DIRECT_MAX_PX, convolve_rgb
from vrr.layered.fill import pull_push
from vrr.layered.reference import disk_psf
from vrr.layered.planes import plane_vergences, split

#: float32 images through float32 FFTs: ~1e-6 relative round-off, far below any physical effect.
ROUND_OFF = 2e-5
#: "Unchanged" in the issue's sense: PSNR above 60 dB for unit-range images.
UNCHANGED_PSNR_DB = 60.0

PUPIL_MM = 3.0
PITCH = 0.5


def psnr(a, b, peak=1.0):
    mse = float(np.mean((np.asarray(a, np.float64) - np.asarray(b, np.float64)) ** 2))
    return math.inf if mse == 0 else 10 * math.log10(peak**2 / mse)


def disk_kernels(defocus_dpt):
    return np.stack([disk_psf(defocus_dpt, PUPIL_MM, PITCH)] * 3)


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


@pytest.fixture
def clear_eye():
    return Eye(Wavefront({}, PUPIL_MM), chromatic=False)


def texture(rng, shape, scale=3):
    h, w = shape
    coarse = rng.random((h // scale + 1, w // scale + 1, 3))
    return np.kron(coarse, np.ones((scale, scale, 1)))[:h, :w].astype(np.float32)


# ------------------------------------------------------------------ stratification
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
        assert all(a >= b for a, b in zip(steps, steps[1:]))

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


# ------------------------------------------------------------------ convolution
class TestConvolve:
    def test_fft_and_direct_agree_and_keep_orientation(self, rng):
        a = rng.random((20, 24))
        kernel = np.zeros((3, DIRECT_MAX_PX, DIRECT_MAX_PX))
        kernel[:, 0, DIRECT_MAX_PX - 1] = 1.0  # all light to the upper right
        (direct,), _ = convolve_rgb([a], None, kernel)
        big = np.zeros((3, DIRECT_MAX_PX + 2, DIRECT_MAX_PX + 2))
        big[:, 1:-1, 1:-1] = kernel
        (via_fft,), _ = convolve_rgb([a], None, big)
        np.testing.assert_allclose(direct, via_fft, atol=ROUND_OFF)
        r = DIRECT_MAX_PX // 2
        # a point at (10, 10) lands at (10 - r, 10 + r): convolution, not correlation
        np.testing.assert_allclose(direct[5:15, 5:15, 0], a[5 + r : 15 + r, 5 - r : 15 - r],
                                   atol=ROUND_OFF)

    def test_per_channel_kernels_match_scipy(self, rng):
        a = rng.random((30, 25, 3))
        kernels = rng.random((3, 9, 9))
        _, out = convolve_rgb([], a, kernels)
        for c in range(3):
            ref = fftconvolve(a[..., c], kernels[c], mode="same")
            np.testing.assert_allclose(out[..., c], ref, atol=ROUND_OFF * ref.max())


# ------------------------------------------------------------------ pull-push
class TestPullPush:
    def test_known_pixels_unchanged_and_constant_filled_exactly(self, rng):
        values = np.full((40, 50, 4), 0.7)
        known = rng.random((40, 50)) > 0.6
        known[10:30, 10:40] = False
        filled = pull_push(values, known)
        np.testing.assert_allclose(filled, 0.7, atol=1e-12)
        noisy = rng.random((40, 50, 2))
        np.testing.assert_array_equal(pull_push(noisy, known)[known], noisy[known])

    def test_fill_is_between_its_neighbours(self):
        values = np.zeros((32, 32, 1))
        values[:, 16:] = 1.0
        known = np.ones((32, 32), bool)
        known[8:24, 12:20] = False
        filled = pull_push(values, known)[..., 0]
        assert filled.min() >= 0.0 and filled.max() <= 1.0
        row = filled[16, 12:20]
        assert np.all(np.diff(row) >= -1e-12)  # monotone from the dark side to the bright side


# ------------------------------------------------------------------ physics of simulate
class TestPhysics:
    @pytest.mark.parametrize("compositing", ["sum", "occlusion"])
    def test_in_focus_plane_unchanged_geometric(self, rng, clear_eye, compositing):
        rgb = texture(rng, (48, 56), scale=1)
        depth = np.full((48, 56), 0.45, np.float32)
        out = simulate(rgb, depth, clear_eye, focus_distance_m=0.45, method="geometric",
                       compositing=compositing)
        assert psnr(out, rgb) > UNCHANGED_PSNR_DB

    @pytest.mark.parametrize("step_dpt", [1.0, 0.25, 0.125])  # 1, 2 and 4 exempt planes
    def test_in_focus_slanted_scene_unchanged_with_delta_psfs(self, rng, clear_eye, step_dpt):
        # a pinhole-like eye (every PSF a delta): every depth map must come back unchanged,
        # including pixels split between two planes (their shares must not occlude each other)
        rgb = texture(rng, (40, 40), scale=1)
        depth = (0.1 + 3 * rng.random((40, 40))).astype(np.float32)
        depth[:5] = np.inf
        out = simulate(rgb, depth, clear_eye, focus_distance_m=0.7, step_dpt=step_dpt,
                       kernels=lambda d: np.ones((3, 1, 1)))
        np.testing.assert_allclose(out, rgb, atol=ROUND_OFF)

    @pytest.mark.parametrize("compositing", ["sum", "occlusion"])
    def test_plane_at_defocus_is_plain_convolution_with_psf(self, rng, compositing):
        # spherical aberration (j=12) flips the PSF between +Δ and -Δ; coma (j=7) breaks the
        # left-right and up-down symmetry: a sign or orientation error shows
        eye = Eye(Wavefront({12: 0.15, 7: 0.25, 8: -0.15}, 4.0), chromatic=True)
        delta = 1.0
        focus = 0.5
        distance = 1.0 / (1.0 / focus + delta)
        size = 160
        rgb = texture(rng, (size, size), scale=2)
        depth = np.full((size, size), distance, np.float32)
        out = simulate(rgb, depth, eye, focus_distance_m=focus, compositing=compositing)
        kernels = vrr.psf_rgb(eye, defocus_dpt=delta)
        r = kernels.shape[-1] // 2
        interior = (slice(r, size - r), slice(r, size - r))
        assert interior[0].stop - interior[0].start >= 10

        def convolved(k):
            return np.stack([fftconvolve(rgb[..., c], k[c], mode="same") for c in range(3)], -1)

        expected = convolved(kernels)
        error = np.abs(out[interior] - expected[interior]).max()
        assert error < 1e-4
        for wrong in (vrr.psf_rgb(eye, defocus_dpt=-delta), kernels[:, ::-1, ::-1]):
            assert np.abs(out[interior] - convolved(wrong)[interior]).max() > 50 * max(error, 1e-6)

    @pytest.mark.parametrize("compositing", ["sum", "occlusion"])
    @pytest.mark.parametrize("distance", [0.3, 0.7, 1.0, math.inf])
    def test_energy_conserved_on_uniform_plane(self, clear_eye, compositing, distance):
        colour = np.array([0.2, 1.5, 40.0], np.float32)
        rgb = np.broadcast_to(colour, (30, 34, 3))
        depth = np.full((30, 34), distance)
        out = simulate(rgb, depth, clear_eye, focus_distance_m=1.0, kernels=disk_kernels,
                       compositing=compositing)
        np.testing.assert_allclose(out, rgb, rtol=ROUND_OFF)

    @pytest.mark.parametrize("compositing", ["sum", "occlusion"])
    def test_point_energy_conserved(self, clear_eye, compositing):
        rgb = np.zeros((61, 61, 3), np.float32)
        rgb[30, 30] = [1e4, 1.0, 3.0]  # HDR point source
        depth = np.full((61, 61), 0.5)
        out = simulate(rgb, depth, clear_eye, focus_distance_m=2.0, kernels=disk_kernels,
                       compositing=compositing)
        np.testing.assert_allclose(out.sum(axis=(0, 1)), rgb.sum(axis=(0, 1)), rtol=1e-4)
        expected = disk_psf(1.5, PUPIL_MM, PITCH)
        r = expected.shape[0] // 2
        np.testing.assert_allclose(out[30 - r : 31 + r, 30 - r : 31 + r, 1], expected, atol=1e-5)

    def test_occlusion_keeps_uniform_colour_over_any_depth(self, rng, clear_eye):
        depth = np.where(rng.random((40, 40)) > 0.5, 0.25, 2.0) * (1 + 0.3 * rng.random((40, 40)))
        rgb = np.broadcast_to(np.float32([0.3, 0.6, 0.9]), (40, 40, 3))
        out = simulate(rgb, depth, clear_eye, focus_distance_m=2.0, kernels=disk_kernels)
        np.testing.assert_allclose(out, rgb, rtol=ROUND_OFF)

    def test_blur_varies_continuously_with_depth(self, clear_eye):
        # a point at vergence v between two planes is blurred by the linear mix of the two
        # planes' PSFs: its peak falls smoothly, with no step at the plane midpoint
        peaks = []
        for v in np.linspace(1.0, 2.0, 9):
            rgb = np.zeros((41, 41, 3), np.float32)
            rgb[20, 20] = 1.0
            depth = np.full((41, 41), 1.0 / v)
            out = simulate(rgb, depth, clear_eye, focus_distance_m=math.inf, kernels=disk_kernels,
                           compositing="sum")
            peaks.append(out[20, 20, 0])
        second = np.diff(peaks, 2)
        assert np.all(np.diff(peaks) < 0)
        assert np.abs(second).max() < 0.6 * np.abs(np.diff(peaks)).max()


# ------------------------------------------------------------------ robustness
class TestRobustness:
    def test_short_public_name_is_the_function(self, rng, clear_eye):
        rgb = texture(rng, (12, 12))
        depth = np.full((12, 12), 0.5)
        args = dict(focus_distance_m=1.0, kernels=disk_kernels)
        assert callable(vrr.simulate)
        np.testing.assert_array_equal(vrr.simulate(rgb, depth, clear_eye, **args),
                                      simulate(rgb, depth, clear_eye, **args))

    def test_no_nan_from_hard_inputs(self, rng, clear_eye):
        rgb = (rng.random((33, 17, 3)) ** 8 * 1e6).astype(np.float32)
        rgb[0] = 0.0
        depth = rng.choice([0.05, 0.1, 0.35, 1.0, 1e6, np.inf], size=(33, 17))
        with pytest.warns(UserWarning, match="nearer than"):
            out = simulate(rgb, depth, clear_eye, focus_distance_m=0.2, kernels=disk_kernels)
        assert np.all(np.isfinite(out)) and out.min() >= 0
        behind = [(rgb[::-1].copy(), np.full((33, 17), np.inf))]
        with pytest.warns(UserWarning):
            out = simulate(rgb, depth, clear_eye, focus_distance_m=0.2, kernels=disk_kernels,
                           behind=behind)
        assert np.all(np.isfinite(out))

    @pytest.mark.parametrize("shape", [(1, 1), (1, 9), (9, 1)])
    def test_tiny_images(self, clear_eye, shape):
        out = simulate(np.ones((*shape, 3)), np.full(shape, 0.3), clear_eye,
                       focus_distance_m=1.0, kernels=disk_kernels)
        np.testing.assert_allclose(out, 1.0, rtol=ROUND_OFF)

    @pytest.mark.parametrize(
        "kwargs, match",
        [
            (dict(depth_m=np.ones((4, 5))), "depth_m"),
            (dict(depth_m=-np.ones((4, 4))), "depth_m"),
            (dict(depth_m=np.zeros((4, 4))), "depth_m"),
            (dict(depth_m=np.full((4, 4), np.nan)), "depth_m"),
            (dict(rgb=np.ones((4, 4))), "rgb"),
            (dict(rgb=np.full((4, 4, 3), np.nan)), "rgb"),
            (dict(focus_distance_m=0.0), "focus_distance_m"),
            (dict(focus_distance_m=-1.0), "focus_distance_m"),
            (dict(focus_distance_m=float("nan")), "focus_distance_m"),
            (dict(pitch_arcmin=0.0), "pitch_arcmin"),
            (dict(step_dpt=0.0), "step_dpt"),
            (dict(step_dpt="fine"), "step_dpt"),
            (dict(max_dpt=-1.0), "max_dpt"),
            (dict(compositing="over"), "compositing"),
            (dict(method="exact"), "method"),
            (dict(behind=[(np.ones((4, 5, 3)), np.ones((4, 5)))]), "behind"),
            (dict(behind=[(np.ones((4, 4, 3)), np.zeros((4, 4)))]), "behind"),
            (dict(eye="emmetrope"), "eye"),
        ],
    )
    def test_bad_input_names_the_argument(self, clear_eye, kwargs, match):
        args = dict(rgb=np.ones((4, 4, 3)), depth_m=np.ones((4, 4)), eye=clear_eye,
                    focus_distance_m=1.0, kernels=disk_kernels)
        args.update(kwargs)
        rgb, depth, eye = args.pop("rgb"), args.pop("depth_m"), args.pop("eye")
        with pytest.raises(ValueError, match=match):
            simulate(rgb, depth, eye, **args)

    def test_memory_guard_message(self, monkeypatch, clear_eye):
        monkeypatch.setattr(vrr.memory, "available_bytes", lambda: 1000)
        with pytest.raises(MemoryError, match="GiB"):
            simulate(np.ones((8, 8, 3)), np.ones((8, 8)), clear_eye, focus_distance_m=2.0,
                     kernels=disk_kernels)

    def test_composite_rejects_bad_kernels(self):
        planes = np.array([0.0, 1.0])
        with pytest.raises(ValueError, match="odd"):
            composite(np.ones((4, 4, 3), np.float32), np.zeros((4, 4)), planes,
                      lambda j: np.ones((3, 2, 2)))
