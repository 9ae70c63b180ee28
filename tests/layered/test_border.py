"""The frame's edges: extending the image, the approximate border's width, margins made exact."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import vrr
from tests.helpers import PITCH_ARCMIN, PUPIL_MM, ROUND_OFF, disk_kernels, texture
from vrr.layered.border import (
    BORDER_ENERGY_TOL,
    EDGE_MODES,
    ApproximateBorderWarning,
    approximate_border_px,
    extend_frame,
)
from vrr.layered.reference import disk_psf
from vrr.units import ARCMIN_RAD

#: The analytic disk's border against the pixel-integrated one: disk_psf integrates the disk
#: with 8 x 8 points per pixel, which moves the area beyond a chord by up to ~1/8 px of
#: boundary, enough to move the crossing of the 1 % threshold by one pixel, not two.
DISK_BORDER_TOL_PX = 1


def _eye(pupil_mm: float = PUPIL_MM) -> vrr.Eye:
    return vrr.Eye(vrr.Wavefront({}, pupil_mm), chromatic=False)


def _disk_provider(defocus_dpt: float) -> np.ndarray:
    return disk_kernels(defocus_dpt)


class TestExtendFrame:
    @pytest.mark.parametrize("mode", EDGE_MODES)
    def test_frame_kept_and_shapes_grow(self, rng, mode):
        rgb = texture(rng, (20, 30))
        vergence = rng.random((20, 30)) * 4.0
        behind = [(texture(rng, (20, 30)), rng.random((20, 30)))]
        out_rgb, out_v, out_layers = extend_frame(rgb, vergence, behind, margin=7, mode=mode)
        assert out_rgb.shape == (34, 44, 3) and out_rgb.dtype == np.float32
        assert out_v.shape == (34, 44) and out_v.dtype == np.float64
        np.testing.assert_array_equal(out_rgb[7:27, 7:37], rgb)
        np.testing.assert_array_equal(out_v[7:27, 7:37], vergence)
        np.testing.assert_array_equal(out_layers[0][0][7:27, 7:37], behind[0][0])
        assert np.all(np.isfinite(out_rgb)) and np.all(np.isfinite(out_v))

    def test_clamp_and_mirror_are_numpy_edge_and_symmetric(self, rng):
        rgb = texture(rng, (9, 11))
        vergence = rng.random((9, 11))
        clamp = extend_frame(rgb, vergence, margin=4, mode="clamp")
        mirror = extend_frame(rgb, vergence, margin=4, mode="mirror")
        np.testing.assert_array_equal(clamp[1], np.pad(vergence, 4, mode="edge"))
        np.testing.assert_array_equal(mirror[1], np.pad(vergence, 4, mode="symmetric"))
        # the mirror's first row outside is the frame's edge row, the next one the row inside it
        np.testing.assert_array_equal(mirror[0][3, 4:15], rgb[0])
        np.testing.assert_array_equal(mirror[0][2, 4:15], rgb[1])

    def test_fill_is_an_average_of_the_frame(self, rng):
        # pull-push only averages known pixels: a constant stays exactly constant, and every
        # filled value lies within the frame's range
        constant = np.full((12, 16, 3), 0.25, np.float32)
        rgb, vergence, _ = extend_frame(constant, np.full((12, 16), 2.0), margin=10, mode="fill")
        np.testing.assert_allclose(rgb, 0.25, rtol=1e-6)
        np.testing.assert_allclose(vergence, 2.0, rtol=1e-6)
        image = texture(rng, (12, 16))
        v = rng.random((12, 16)) * 3.0
        rgb, vergence, _ = extend_frame(image, v, margin=10, mode="fill")
        assert image.min() - 1e-6 <= rgb.min() and rgb.max() <= image.max() + 1e-6
        assert v.min() - 1e-6 <= vergence.min() and vergence.max() <= v.max() + 1e-6

    def test_extrapolate_continues_a_plane_exactly(self):
        # a plane's vergence is affine in the image coordinates: continued without error,
        # corners included, and never below 0 D
        rows, cols = np.mgrid[0:10, 0:12]
        plane = 0.3 * rows - 0.1 * cols + 0.5
        _, vergence, _ = extend_frame(np.zeros((10, 12, 3), np.float32), plane, margin=6,
                                      mode="extrapolate")
        rows, cols = np.mgrid[-6:16, -6:18]
        np.testing.assert_allclose(vergence, np.maximum(0.3 * rows - 0.1 * cols + 0.5, 0.0),
                                   atol=1e-12)
        assert vergence.min() == 0.0

    def test_bad_mode_and_margin(self, rng):
        rgb, v = texture(rng, (4, 4)), np.zeros((4, 4))
        with pytest.raises(ValueError, match="edge"):
            extend_frame(rgb, v, margin=2, mode="wrap")
        with pytest.raises(ValueError, match="margin"):
            extend_frame(rgb, v, margin=-1)
        same = extend_frame(rgb, v, margin=0)
        np.testing.assert_array_equal(same[0], rgb)


class TestApproximateBorder:
    @pytest.mark.parametrize("defocus_dpt", [1.0, 2.5])
    def test_disk_border_matches_the_circular_segment(self, defocus_dpt):
        # a uniform disk of radius R px: the light at offsets > d (pixels whose area starts at
        # a = d + 0.5) is the circular segment (R² acos(a/R) − a √(R² − a²)) / (π R²)
        radius = 0.5 * PUPIL_MM * 1e-3 * defocus_dpt / (PITCH_ARCMIN * ARCMIN_RAD)

        def segment(a: float) -> float:
            if a >= radius:
                return 0.0
            return (radius**2 * math.acos(a / radius) - a * math.sqrt(radius**2 - a**2)) / (
                math.pi * radius**2)

        expected = sum(1 for d in range(int(radius) + 2) if segment(d + 0.5) > BORDER_ENERGY_TOL)
        kernel = disk_kernels(defocus_dpt)
        lower, t = np.zeros((80, 90), np.intp), np.zeros((80, 90))
        widths = approximate_border_px({0: kernel}, lower, t)
        assert set(widths) == {"top", "bottom", "left", "right"}
        for width in widths.values():
            assert abs(width - expected) <= DISK_BORDER_TOL_PX
        assert expected < radius  # the last ~1 % of the disk's light is not counted
        less = approximate_border_px({0: kernel}, lower, t, overscan_px=4)
        assert less == {side: max(0, w - 4) for side, w in widths.items()}

    def test_never_wider_than_the_frame(self):
        # an 87-px border in a 30 x 40 frame is the whole frame, no more
        widths = approximate_border_px({0: disk_kernels(9.0)}, np.zeros((30, 40), np.intp),
                                       np.zeros((30, 40)))
        assert widths == {"top": 30, "bottom": 30, "left": 40, "right": 40}

    def test_each_side_sees_its_own_planes(self):
        # top half on a blurred plane 0, bottom half in focus on plane 1 (a delta)
        lower = np.zeros((120, 100), np.intp)
        t = np.zeros((120, 100))
        t[60:] = 1.0
        kernels = {0: disk_kernels(2.0), 1: np.ones((3, 1, 1))}
        widths = approximate_border_px(kernels, lower, t)
        assert widths["bottom"] == 0
        assert widths["top"] > 5 and widths["left"] == widths["right"] == widths["top"]
        # a blurred patch away from every edge (edges in focus) leaves no approximate border:
        # what lies beyond an edge is taken to be at the depths along it
        t = np.ones((120, 100))
        t[40:80, 30:70] = 0.0
        assert approximate_border_px(kernels, lower, t) == dict.fromkeys(widths, 0)


class TestSimulateBorder:
    def test_warns_once_at_the_caller_with_the_width(self, rng):
        rgb = texture(rng, (40, 60))
        depth = np.full((40, 60), 1.0, np.float32)  # 1 D from an eye focused at infinity
        kernel = disk_kernels(1.0)
        expected = approximate_border_px({0: kernel}, np.zeros((40, 60), np.intp),
                                         np.zeros((40, 60)))
        with pytest.warns(ApproximateBorderWarning) as record:
            vrr.simulate(rgb, depth, _eye(), focus_distance_m=math.inf, kernels=_disk_provider,
                         progress=False)
        assert len(record) == 1
        assert record[0].filename == __file__
        assert f"outer {max(expected.values())} px" in str(record[0].message)

    def test_margin_crops_and_silences(self, rng):
        rgb = texture(rng, (60, 70))
        depth = np.full((60, 70), 1.0, np.float32)
        common = dict(focus_distance_m=math.inf, kernels=_disk_provider, progress=False)
        full = vrr.simulate(rgb, depth, _eye(), **common)
        with warnings.catch_warnings():
            warnings.simplefilter("error", ApproximateBorderWarning)
            framed = vrr.simulate(rgb, depth, _eye(), overscan_px=12, **common)
        assert framed.shape == (36, 46, 3)
        # the same sums; the planes' windows (so the FFT sizes and their round-off) differ
        np.testing.assert_allclose(framed, full[12:-12, 12:-12], rtol=ROUND_OFF, atol=ROUND_OFF)
        with pytest.raises(ValueError, match="overscan_px"):
            vrr.simulate(rgb, depth, _eye(), overscan_px=30, **common)

    def test_a_margin_as_wide_as_the_blur_makes_the_edge_exact(self, rng):
        # the RAYS sum is local: a frame pixel sees only input within its blur radius, so a
        # margin that holds the radius reproduces the result of the whole, larger image
        big = texture(rng, (120, 140))
        depth = np.where(np.arange(140)[None, :] < 70, 1.0, 0.5).repeat(120, 0).astype(np.float32)
        # level_tolerance=0: every plane at full resolution, so the two differ by round-off only
        common = dict(focus_distance_m=math.inf, kernels=_disk_provider, compositing="sum",
                      progress=False, level_tolerance=0)
        truth = vrr.simulate(big, depth, _eye(), **common)[40:80, 40:100]
        radius = disk_psf(2.0, PUPIL_MM, PITCH_ARCMIN).shape[0] // 2
        margin = radius
        crop = (slice(40 - margin, 80 + margin), slice(40 - margin, 100 + margin))
        framed = vrr.simulate(big[crop], depth[crop], _eye(), overscan_px=margin, **common)
        np.testing.assert_allclose(framed, truth, atol=ROUND_OFF)
        bare = vrr.simulate(big[40:80, 40:100], depth[40:80, 40:100], _eye(), **common)
        assert np.abs(bare - truth).max() > 100 * ROUND_OFF  # without it the edge is not exact
        np.testing.assert_allclose(bare[radius:-radius, radius:-radius],
                                   truth[radius:-radius, radius:-radius], atol=ROUND_OFF)

    @pytest.mark.parametrize("edge", EDGE_MODES)
    def test_every_edge_mode_runs_and_keeps_the_interior(self, rng, edge):
        rgb = texture(rng, (40, 50))
        depth = np.full((40, 50), 1.0, np.float32)
        common = dict(focus_distance_m=math.inf, kernels=_disk_provider, progress=False)
        image = vrr.simulate(rgb, depth, _eye(), edge=edge, **common)
        reference = vrr.simulate(rgb, depth, _eye(), edge="clamp", **common)
        r = disk_kernels(1.0).shape[-1] // 2
        np.testing.assert_allclose(image[r:-r, r:-r], reference[r:-r, r:-r], atol=ROUND_OFF)
        with pytest.raises(ValueError, match="edge"):
            vrr.simulate(rgb, depth, _eye(), edge="wrap", **common)


class TestCommandLine:
    @staticmethod
    def _exr(path, rng, margin: int):
        from vrr.io.exr import write_exr

        shape = (24 + 2 * margin, 32 + 2 * margin)
        write_exr(path, texture(rng, shape), np.full(shape, 1.0, np.float32), overscan_px=margin,
                  attributes={"vrr.pitch_arcmin": "0.5"})
        return path

    def test_warns_once_without_a_margin_and_not_with_one(self, tmp_path, rng, capsys):
        from vrr.cli import main
        from vrr.io.png import read_png

        bare = self._exr(tmp_path / "bare.exr", rng, 0)
        framed = self._exr(tmp_path / "framed.exr", rng, 16)
        with warnings.catch_warnings():
            warnings.simplefilter("always", ApproximateBorderWarning)
            assert main(["simulate", str(bare), "--eye", "emmetrope", "--pupil", "3",
                         "--focus", "inf", "-o", str(tmp_path / "bare.png")]) == 0
            lines = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
            assert len(lines) == 1 and "the outer" in lines[0] and "px of the frame" in lines[0]
            assert main(["simulate", str(framed), "--eye", "emmetrope", "--pupil", "3",
                         "--focus", "inf", "-o", str(tmp_path / "framed.png")]) == 0
            assert "warning" not in capsys.readouterr().err
        assert read_png(tmp_path / "framed.png").shape == (24, 32, 3)
