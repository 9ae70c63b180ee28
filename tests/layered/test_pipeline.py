"""vrr.simulate end to end against physical truth: in-focus identity, plain convolution at a
single defocus, energy conservation, continuity in depth, robustness and clear errors.

Most tests use analytic kernels (delta, uniform disk) through the ``kernels=`` hook so they test
the layering itself; the ones that name the PSF engine use ``vrr.psf_rgb``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import fftconvolve

import vrr
from tests.helpers import PITCH_ARCMIN, PUPIL_MM, ROUND_OFF, disk_kernels, psnr, texture
from vrr import Eye, Wavefront
from vrr.layered import composite, simulate
from vrr.layered.level_choice import SET_WAVELENGTHS
from vrr.layered.reference import disk_psf

#: "Unchanged" in the issue's sense: PSNR above 60 dB for unit-range images.
UNCHANGED_PSNR_DB = 60.0


@pytest.fixture
def clear_eye():
    return Eye(Wavefront({}, PUPIL_MM), chromatic=False)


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
        out = simulate(rgb, depth, eye, focus_distance_m=focus, compositing=compositing,
                       level_tolerance=0.0)
        kernels = vrr.psf_rgb(eye, defocus_dpt=delta, n_wavelengths=SET_WAVELENGTHS)
        r = kernels.shape[-1] // 2
        interior = (slice(r, size - r), slice(r, size - r))
        assert interior[0].stop - interior[0].start >= 10

        def convolved(k):
            return np.stack([fftconvolve(rgb[..., c], k[c], mode="same") for c in range(3)], -1)

        expected = convolved(kernels)
        error = np.abs(out[interior] - expected[interior]).max()
        assert error < 1e-4
        opposite = vrr.psf_rgb(eye, defocus_dpt=-delta, n_wavelengths=SET_WAVELENGTHS)
        for wrong in (opposite, kernels[:, ::-1, ::-1]):
            assert np.abs(out[interior] - convolved(wrong)[interior]).max() > 50 * max(error, 1e-6)
        # on a coarser pyramid level the error stays within the level's reported bound
        records = []
        coarse = simulate(rgb, depth, eye, focus_distance_m=focus, compositing=compositing,
                          level_tolerance=0.1, on_plane=records.append)
        (record,) = [r for r in records if r.psf_px == kernels.shape[-1]]
        assert record.level >= 1
        coarse_error = np.abs(coarse[interior] - expected[interior]).max()
        assert coarse_error <= record.level_error * np.ptp(rgb), (coarse_error, record)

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
        for tolerance in (0.0, 0.1):  # full resolution, and a coarser pyramid level
            out = simulate(rgb, depth, clear_eye, focus_distance_m=2.0, kernels=disk_kernels,
                           compositing=compositing, level_tolerance=tolerance)
            np.testing.assert_allclose(out.sum(axis=(0, 1)), rgb.sum(axis=(0, 1)), rtol=1e-4)
        out = simulate(rgb, depth, clear_eye, focus_distance_m=2.0, kernels=disk_kernels,
                       compositing=compositing, level_tolerance=0.0)
        expected = disk_psf(1.5, PUPIL_MM, PITCH_ARCMIN)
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
            out = simulate(rgb, depth, clear_eye, focus_distance_m=0.2, kernels=disk_kernels,
                           max_dpt=10.0)
        assert np.all(np.isfinite(out)) and out.min() >= 0
        behind = [(rgb[::-1].copy(), np.full((33, 17), np.inf))]
        out = simulate(rgb, depth, clear_eye, focus_distance_m=0.2, kernels=disk_kernels,
                       behind=behind)  # max_dpt "auto": the nearest depth, nothing clamped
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
