"""Hartmann-Shack spot images: centroids, image conventions, round trips, malformed input."""

from __future__ import annotations

import numpy as np
import pytest

from vrr.optics import zernike as zk
from vrr.optics.wavefront import Wavefront
from vrr.shack_hartmann import (
    centroid,
    find_spots,
    fit_images,
    lenslet_grid,
    read_spot_image,
    synthesize_spots,
    write_spot_image,
)

PUPIL_MM = 6.0
PITCH_MM = 0.4
FOCAL_MM = 24.0
PIXEL_UM = 9.0
SHAPE = (720, 720)  # 6.5 mm of sensor: the 6 mm pupil plus a margin
SENSOR = dict(pixel_pitch_um=PIXEL_UM, focal_length_mm=FOCAL_MM, lenslet_pitch_mm=PITCH_MM)
FIT = dict(SENSOR, pupil_diameter_mm=PUPIL_MM)
FLAT = Wavefront([0.0], PUPIL_MM)

#: The issue's requirement for fits of noisy synthetic images (6 mm pupil, 0.4 mm pitch):
#: the RMS of the coefficient errors (all modes but piston). Measured ~0.003 µm here.
IMAGE_RMS_TOL_UM = 0.01
#: Noise-free Gaussian spots: centroids of pixel-integrated Gaussians with a 4-sigma window
#: are exact to ~1e-3 px (the window edge clips 3e-4 of the spot), i.e. ~1e-4 µm of wavefront.
NOISE_FREE_RMS_TOL_UM = 5e-4
#: Noise relative to a spot peak of 1 (SNR 50), background 0.1: a good clinical image.
NOISE = 0.02


def random_wavefront(rng: np.random.Generator) -> Wavefront:
    """Eye-like 6th-order coefficients (0.1 µm scale, falling with order)."""
    n = np.array([zk.ansi_to_nm(j)[0] for j in range(zk.num_terms(6))])
    coefficients = rng.normal(0.0, 0.2, n.size) / np.maximum(n, 1)
    coefficients[0] = 0.0
    return Wavefront(coefficients, PUPIL_MM)


def coefficient_rms_error(fitted: Wavefront, truth: Wavefront) -> float:
    return float(np.sqrt(np.sum((fitted.coefficients_um - truth.coefficients_um)[1:] ** 2)))


def images(wavefront: Wavefront, *, seed: int, **options):
    spots = synthesize_spots(wavefront, shape_px=SHAPE, **SENSOR, noise_sigma=NOISE,
                             background=0.1, rng=seed, **options)
    options.pop("drop_fraction", None)
    reference = synthesize_spots(FLAT, shape_px=SHAPE, **SENSOR, noise_sigma=NOISE,
                                 background=0.1, rng=seed + 1, **options)
    return spots, reference


def gaussian_spots(shape, centers_rc, sigma_px=1.5):
    """Spots drawn by hand (point-sampled Gaussians), independent of synthesize_spots."""
    rows, cols = np.mgrid[0 : shape[0], 0 : shape[1]].astype(np.float64)
    image = np.zeros(shape)
    for r, c in centers_rc:
        image += np.exp(-((rows - r) ** 2 + (cols - c) ** 2) / (2 * sigma_px**2))
    return image


class TestConventions:
    def test_spots_moving_right_and_up_are_positive_tilts(self):
        # a small sensor drawn by hand: 5 x 5 lenslets of 44.4 px, pupil 2 mm, image centre.
        # Spots displaced +d columns (toward +x) and -e rows (up, +y): slopes d p / f and
        # e p / f; W = c11 * 2x/R + c1-1 * 2y/R gives dW/dx = 2 c11 / R (µm/mm = 1e-3 rad).
        shape = (241, 241)
        spacing = PITCH_MM * 1e3 / PIXEL_UM
        k = np.arange(-2, 3) * spacing
        ref = [(120 + r, 120 + c) for r in k for c in k]
        d, e = 1.5, 0.8
        moved = [(r - e, c + d) for r, c in ref]
        # a 2.2 mm pupil holds 13 whole lenslets: the 3 x 3 centre and the 4 edge midpoints
        pupil = 2.2
        fitted, report = fit_images(gaussian_spots(shape, moved), gaussian_spots(shape, ref),
                                    **SENSOR, pupil_diameter_mm=pupil, max_order=1,
                                    return_report=True)
        assert report.n_lenslets == 13
        radius = pupil / 2
        slope_x = d * PIXEL_UM / (FOCAL_MM * 1e3)
        slope_y = e * PIXEL_UM / (FOCAL_MM * 1e3)
        # the point-sampled spots are centroided to ~1e-3 px
        assert fitted.coefficient(1, 1) == pytest.approx(slope_x * 1e3 * radius / 2, rel=2e-3)
        assert fitted.coefficient(1, -1) == pytest.approx(slope_y * 1e3 * radius / 2, rel=2e-3)

    def test_synthesized_tilt_moves_spots_right_and_up(self):
        # the forward model's own convention, checked on its spots: c(1,1) = c(1,-1) = 1 µm
        # tilt the wavefront by 2 c / R (µm/mm) in x and y; spots move f * slope toward
        # +columns and -rows
        tilt = Wavefront({1: 1.0, 2: 1.0}, PUPIL_MM)
        spacing = PITCH_MM * 1e3 / PIXEL_UM
        moved = find_spots(synthesize_spots(tilt, shape_px=SHAPE, **SENSOR), spacing_px=spacing)
        still = find_spots(synthesize_spots(FLAT, shape_px=SHAPE, **SENSOR), spacing_px=spacing)
        shift_px = FOCAL_MM * (2.0 / (PUPIL_MM / 2) * 1e-3) * 1e3 / PIXEL_UM
        np.testing.assert_allclose(moved - still, np.tile([-shift_px, shift_px], (len(still), 1)),
                                   atol=2e-3)  # noise-free centroids, see test_find_spots_...

    @pytest.mark.parametrize("axis", ["x", "y"])
    def test_flip_undoes_a_mirrored_sensor(self, rng, axis):
        truth = random_wavefront(rng)
        center = (350.0, 372.0)
        flip = {f"flip_{axis}": True}
        spots, reference = images(truth, seed=5, pupil_center_px=center, **flip)
        fitted = fit_images(spots, reference, **FIT, pupil_center_px=center, **flip)
        assert coefficient_rms_error(fitted, truth) < IMAGE_RMS_TOL_UM
        # read without the flip, the fit is the mirrored eye: x -> -x multiplies cos(m theta)
        # by (-1)^m and sin(m theta) by -(-1)^m; y -> -y keeps cos and negates sin
        mirrored = fit_images(spots, reference, **FIT, pupil_center_px=center)
        ms = [zk.ansi_to_nm(j)[1] for j in range(zk.num_terms(6))]
        if axis == "x":
            signs = np.array([(-1.0) ** m if m >= 0 else -((-1.0) ** m) for m in ms])
        else:
            signs = np.array([1.0 if m >= 0 else -1.0 for m in ms])
        expected = Wavefront(truth.coefficients_um * signs, PUPIL_MM)
        assert coefficient_rms_error(mirrored, expected) < IMAGE_RMS_TOL_UM
        assert coefficient_rms_error(mirrored, truth) > 10 * IMAGE_RMS_TOL_UM


class TestRoundTrip:
    def test_noisy_images_recover_the_wavefront(self, rng):
        truth = random_wavefront(rng)
        spots, reference = images(truth, seed=1)
        fitted, report = fit_images(spots, reference, **FIT, return_report=True)
        assert coefficient_rms_error(fitted, truth) < IMAGE_RMS_TOL_UM
        assert report.n_lenslets == lenslet_grid(PUPIL_MM, PITCH_MM)[0].size
        assert report.n_missing == 0
        assert 1.0 <= report.condition_number < 10.0

    def test_noise_free_images(self, rng):
        truth = random_wavefront(rng)
        kw = dict(shape_px=SHAPE, **SENSOR)
        fitted = fit_images(synthesize_spots(truth, **kw), synthesize_spots(FLAT, **kw), **FIT)
        assert coefficient_rms_error(fitted, truth) < NOISE_FREE_RMS_TOL_UM

    def test_twenty_percent_of_spots_missing(self, rng):
        truth = random_wavefront(rng)
        spots, reference = images(truth, seed=3, drop_fraction=0.2)
        fitted, report = fit_images(spots, reference, **FIT, return_report=True)
        total = lenslet_grid(PUPIL_MM, PITCH_MM)[0].size
        assert report.n_missing == round(0.2 * total)
        assert report.n_lenslets == total - report.n_missing
        assert coefficient_rms_error(fitted, truth) < IMAGE_RMS_TOL_UM

    def test_reference_covering_the_whole_array(self, rng):
        # devices record the reference with a beam filling the array, wider than the pupil:
        # only the lenslets fully inside the 6 mm pupil are used, the others are not "missing"
        truth = random_wavefront(rng)
        spots, _ = images(truth, seed=15)
        wide = synthesize_spots(Wavefront([0.0], 7.2), shape_px=SHAPE, **SENSOR,
                                noise_sigma=NOISE, background=0.1, rng=16)
        fitted, report = fit_images(spots, wide, **FIT, return_report=True)
        assert report.n_lenslets == lenslet_grid(PUPIL_MM, PITCH_MM)[0].size
        assert report.n_missing == 0
        assert coefficient_rms_error(fitted, truth) < IMAGE_RMS_TOL_UM

    def test_sloping_background(self, rng):
        truth = random_wavefront(rng)
        spots, reference = images(truth, seed=7)
        rows, cols = np.mgrid[0 : SHAPE[0], 0 : SHAPE[1]]
        ramp = 0.3 * cols / SHAPE[1] + 0.2 * rows / SHAPE[0]  # 30 % of a spot peak across
        fitted = fit_images(spots + ramp, reference + ramp[::-1], **FIT)
        assert coefficient_rms_error(fitted, truth) < IMAGE_RMS_TOL_UM

    def test_diffraction_limited_spots(self, rng):
        truth = random_wavefront(rng)
        spots, reference = images(truth, seed=9, spot="diffraction")
        fitted = fit_images(spots, reference, **FIT)
        assert coefficient_rms_error(fitted, truth) < IMAGE_RMS_TOL_UM

    @pytest.mark.parametrize("bits", [8, 16])
    def test_png_round_trip(self, rng, tmp_path, bits):
        truth = random_wavefront(rng)
        spots, reference = images(truth, seed=11)
        write_spot_image(tmp_path / "spots.png", spots, bits=bits)
        write_spot_image(tmp_path / "ref.png", reference, bits=bits)
        loaded = read_spot_image(tmp_path / "spots.png")
        assert loaded.shape == SHAPE and loaded.max() == 2**bits - 1
        fitted = fit_images(loaded, read_spot_image(tmp_path / "ref.png"), **FIT)
        assert coefficient_rms_error(fitted, truth) < IMAGE_RMS_TOL_UM


class TestCentroids:
    def test_find_spots_locates_the_lenslet_grid(self):
        kw = dict(shape_px=SHAPE, **SENSOR)
        found = find_spots(synthesize_spots(FLAT, **kw), spacing_px=PITCH_MM * 1e3 / PIXEL_UM)
        x, y = lenslet_grid(PUPIL_MM, PITCH_MM)
        mm_to_px = 1e3 / PIXEL_UM
        truth = np.column_stack([(SHAPE[0] - 1) / 2 - y * mm_to_px,
                                 (SHAPE[1] - 1) / 2 + x * mm_to_px])
        truth = truth[np.lexsort((truth[:, 1], np.round(truth[:, 0])))]
        assert found.shape == truth.shape
        # noise-free pixel-integrated Gaussians: see NOISE_FREE_RMS_TOL_UM
        np.testing.assert_allclose(found, truth, atol=2e-3)

    def test_centroid_flags_missing_spots_and_keeps_guesses(self):
        image = gaussian_spots((60, 120), [(30.3, 30.7)])
        positions, found = centroid(image, [(30, 30), (30, 90)], window_px=6, search_px=20)
        assert found.tolist() == [True, False]
        np.testing.assert_allclose(positions[0], (30.3, 30.7), atol=1e-3)
        np.testing.assert_array_equal(positions[1], (30, 90))
        assert np.all(np.isfinite(positions))


class TestMalformed:
    def test_wrong_dtype_and_shape(self):
        good = synthesize_spots(FLAT, shape_px=SHAPE, **SENSOR)
        for bad, message in [
            (good > 0.5, "dtype bool"),
            (good.astype(np.complex128), "dtype complex128"),
            (np.stack([good] * 3, axis=-1), "2-D grayscale"),
            (np.array([["a", "b"], ["c", "d"]]), "dtype"),
        ]:
            with pytest.raises(ValueError, match=message):
                fit_images(bad, good, **FIT)
        nan = good.copy()
        nan[3, 3] = np.nan
        with pytest.raises(ValueError, match="reference contains NaN"):
            fit_images(good, nan, **FIT)

    def test_no_spots(self):
        good = synthesize_spots(FLAT, shape_px=SHAPE, **SENSOR)
        blank = np.full(SHAPE, 0.1)
        with pytest.raises(ValueError, match="reference: no spots found"):
            fit_images(good, blank, **FIT)
        with pytest.raises(ValueError, match="spots: none of the 145 spots"):
            fit_images(blank, good, **FIT)

    def test_mismatched_reference(self):
        good = synthesize_spots(FLAT, shape_px=SHAPE, **SENSOR)
        with pytest.raises(ValueError, match="same shape"):
            fit_images(good, good[:-1], **FIT)
        # a reference from a sensor with 0.3 mm lenslets
        other = synthesize_spots(FLAT, shape_px=SHAPE, pixel_pitch_um=PIXEL_UM,
                                 focal_length_mm=FOCAL_MM, lenslet_pitch_mm=0.3)
        with pytest.raises(ValueError, match=r"reference: spots are 33.3 px apart .* 44.4 px"):
            fit_images(good, other, **FIT)

    def test_pupil_off_the_spots(self):
        good = synthesize_spots(FLAT, shape_px=SHAPE, **SENSOR)
        with pytest.raises(ValueError, match="no reference spot's lenslet lies inside"):
            fit_images(good, good, **FIT, pupil_center_px=(5000.0, 5000.0))

    def test_colour_png_refused(self, tmp_path):
        from PIL import Image

        Image.fromarray(np.zeros((8, 8, 3), dtype=np.uint8)).save(tmp_path / "rgb.png")
        with pytest.raises(ValueError, match="8- or 16-bit grayscale, got mode 'RGB'"):
            read_spot_image(tmp_path / "rgb.png")
        with pytest.raises(FileNotFoundError):
            read_spot_image(tmp_path / "missing.png")
