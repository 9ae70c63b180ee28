"""``vrr figure all`` on a fresh folder makes every figure; each shows what it claims, in pixels.

One run at the ``tiny`` size (a quarter of each scene's frame at 2′ per pixel, 1 D planes)
makes all figures through the command line; each test then reads the PNGs it wrote. The
content checks are physical, measured from the pixels: a focused object keeps the most edge
(gradient) energy, defocus lowers a chart's similarity to the sharp chart monotonically, and
occlusion-aware compositing is nearer the ray-traced eye than the RAYS sum.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from scipy import ndimage

import vrr
from vrr.cli import main
from vrr.figures import FIGURES, SIZES
from vrr.figures.context import NATIVE_FRAMES

TINY = SIZES["tiny"]


@pytest.fixture(scope="module")
def figures(tmp_path_factory) -> Path:
    """All figures at the tiny size in a fresh folder; a trimmed real ``vrr bench psf`` first."""
    import vrr.bench.full_sets as full_sets
    import vrr.bench.psf as bench_psf

    out = tmp_path_factory.mktemp("figures")
    bench = tmp_path_factory.mktemp("bench")
    with pytest.MonkeyPatch.context() as patch:
        # the benchmark's own code at one defocus and two methods (its --quick takes ~30 s)
        patch.setattr(bench_psf, "QUICK_DEFOCUS_DPT", (0.0,))
        patch.setattr(bench_psf, "METHODS", bench_psf.METHODS[:1] + bench_psf.METHODS[3:4])
        patch.setattr(full_sets, "PLANES_DPT", (0.0, 2.0))
        assert main(["bench", "psf", "--quick", "--out", str(bench)]) == 0
        patch.setenv("VRR_BENCH_DIR", str(bench))
        assert main(["figure", "all", "--size", "tiny", "-o", str(out)]) == 0
    return out


def pixels(path: Path) -> np.ndarray:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"), dtype=np.float64) / 255.0


def gradient_energy(image: np.ndarray, mask: np.ndarray) -> float:
    """Mean squared gradient of the luminance over ``mask``."""
    luminance = image @ np.array([0.2126, 0.7152, 0.0722])
    gy, gx = np.gradient(luminance)
    return float(np.mean((gx * gx + gy * gy)[mask]))


def colour_gradient_energy(image: np.ndarray, mask: np.ndarray) -> float:
    """Mean over ``mask`` of the squared gradient summed over the three channels."""
    gy, gx = np.gradient(image, axis=(0, 1))
    return float(np.mean((gx * gx + gy * gy).sum(axis=2)[mask]))


def pinhole_layers(out: Path, scene: str):
    """The pinhole render a figure used, from the figure cache (the one with a layer behind)."""
    for path in sorted((out / ".cache" / "renders").glob(f"{scene}-*.exr")):
        layers = vrr.read_layers(path)
        if len(layers) > 1 or scene == "chart":
            from vrr.io.exr import read_exr_targets

            return layers, read_exr_targets(path)
    raise AssertionError(f"no cached {scene} render")


def test_every_figure_has_its_sheet_and_panels(figures):
    for name in FIGURES:
        sheet = figures / f"{name}.png"
        assert sheet.is_file() and sheet.stat().st_size > 10_000, name
        with Image.open(sheet) as image:
            assert image.width >= 600 and image.height >= 300, name
        assert any((figures / name).glob("*.png")), name


@pytest.mark.parametrize("name", ["cubes", "road", "chart", "before-after"])
def test_scene_panels_have_one_pixel_per_rendered_pixel(figures, name):
    scene = "road" if name == "before-after" else name
    width, height = TINY.frame(NATIVE_FRAMES[scene])
    panels = sorted((figures / name).glob("*.png"))
    assert len(panels) >= 5
    for path in panels:
        assert pixels(path).shape == (height, width, 3), path.name


def test_cubes_each_cube_is_sharpest_where_the_eye_focuses_on_it(figures):
    (rgb, depth), *_ = pinhole_layers(figures, "cubes")[0]
    targets = pinhole_layers(figures, "cubes")[1]
    cubes = ("white", "red", "green", "blue")
    for cube in cubes:
        near = targets[cube]
        face = (depth >= near * 0.995) & (depth <= near * (1 + 1 / 40) * 1.005)
        # the cubes' faces are uniform (a converged render has no texture inside them): the
        # energy is in the face's own silhouette against the backdrop, a band across its edge,
        # away from every other cube's edges (each is sharpest with the eye on its own cube);
        # in colour, since the green face is nearly isoluminant with the grey backdrop
        band = ndimage.binary_dilation(face) & ~ndimage.binary_erosion(face)
        cube_depth = depth < targets["backdrop"] * 0.99
        others = ndimage.binary_dilation(cube_depth & ~ndimage.binary_dilation(face),
                                         iterations=4)
        region = band & ~others
        assert region.sum() > 100, cube
        energy = {f: colour_gradient_energy(pixels(figures / "cubes" / f"emmetrope_3mm_{f}.png"),
                                            region) for f in cubes}
        assert max(energy, key=energy.get) == cube, (cube, energy)


def post_region(depth: np.ndarray, distance_m: float, pitch_arcmin: float) -> np.ndarray:
    """The pixels of a road sign's 6 mm plate at ``distance_m`` (centred on the horizon row)."""
    half_rows = 0.003 / distance_m / (pitch_arcmin * np.pi / 10800)
    rows = np.abs(np.arange(depth.shape[0]) - (depth.shape[0] - 1) / 2) <= half_rows + 1
    plate = rows[:, None] & (np.abs(depth - distance_m) <= 0.02 * distance_m)
    return ndimage.binary_dilation(plate, iterations=1)


def test_road_the_fixated_20_640_post_is_sharper_than_the_20_20_post(figures):
    (rgb, depth), *_ = pinhole_layers(figures, "road")[0]
    targets = pinhole_layers(figures, "road")[1]
    sharp = pixels(figures / "road" / "pinhole.png")
    seen = pixels(figures / "road" / "emmetrope_3mm_20-640.png")
    kept = {}
    for post in ("20/640", "20/20"):
        region = post_region(depth, targets[post], TINY.pitch_arcmin)
        assert region.sum() > 0, post
        kept[post] = gradient_energy(seen, region) / gradient_energy(sharp, region)
    # focused on it, the 20/640 post keeps most of its edges; the 20/20 post, 8.6 D away, few
    assert kept["20/640"] > 0.5 > kept["20/20"], kept
    assert kept["20/640"] > 3 * kept["20/20"], kept


def test_chart_similarity_falls_monotonically_with_defocus(figures):
    from skimage.metrics import structural_similarity

    sharp = pixels(figures / "chart" / "sharp.png")
    measured = {}
    for delta in (-4, -3, -2, -1, 1, 2, 3, 4):
        seen = pixels(figures / "chart" / f"defocus_{delta:+d}D.png")
        measured[delta] = structural_similarity(sharp, seen, channel_axis=-1, data_range=1.0)
    for side in (-1, 1):
        values = [measured[side * k] for k in (1, 2, 3, 4)]
        assert all(a > b for a, b in zip(values, values[1:], strict=False)), (side, values)
    with open(figures / "chart" / "scores.csv", newline="") as handle:
        table = {float(row["defocus_dpt"]): float(row["ssim"]) for row in csv.DictReader(handle)
                 if row["eye"] == "emmetrope"}
    # the table is computed from the linear images; 8-bit PNGs agree to quantisation
    for delta, ssim in measured.items():
        assert table[delta] == pytest.approx(ssim, abs=0.02)


def test_occlusion_vrr_is_nearer_the_ray_traced_eye_than_the_rays_sum(figures):
    from vrr.quality import psnr_db

    truth = pixels(figures / "occlusion" / "ray_traced.png")
    summed = psnr_db(truth, pixels(figures / "occlusion" / "sum.png"), peak=1.0)
    layered = psnr_db(truth, pixels(figures / "occlusion" / "occlusion.png"), peak=1.0)
    assert layered > summed + 0.5, (layered, summed)


def test_before_after_glasses_sharpen_the_post_the_myope_reads(figures):
    (rgb, depth), *_ = pinhole_layers(figures, "road")[0]
    targets = pinhole_layers(figures, "road")[1]
    region = post_region(depth, targets["20/40"], TINY.pitch_arcmin)
    energy = {name: gradient_energy(pixels(figures / "before-after" / f"{name}.png"), region)
              for name in ("uncorrected", "glasses", "lasik_day")}
    assert energy["glasses"] > 2 * energy["uncorrected"], energy
    assert energy["lasik_day"] > 2 * energy["uncorrected"], energy


def test_the_sharp_charts_smallest_letters_are_legible(figures):
    from vrr.figures.chart import SMALLEST_LETTER_PX, letter_scale

    # issue 24, 14: at the small size's 1' the 20/20 row was 5 px; now the letters grow with
    # the pitch (20/80 ... 20/40 there), and as far as the chart fits the field at 2'
    assert 5.0 * letter_scale(1.0) / 1.0 == SMALLEST_LETTER_PX
    predicted_px = 5.0 * letter_scale(TINY.pitch_arcmin) / TINY.pitch_arcmin
    grey = pixels(figures / "chart" / "sharp.png").mean(axis=2)
    # ink where a pixel is nearer the ink's level than the paper's (a 1.6 px stroke's pixels
    # are partly covered: a fixed 0.5 splits the smallest letters); strokes touch diagonally
    ink, paper = np.percentile(grey, [1, 99])
    labels, _ = ndimage.label(grey < 0.5 * (ink + paper), structure=np.ones((3, 3)))
    letters = [s for s in ndimage.find_objects(labels)
               if np.count_nonzero(labels[s]) >= predicted_px]  # not the render's noise
    heights = [s[0].stop - s[0].start for s in letters]
    assert len(letters) >= 20, sorted(heights)  # four rows of five letters, all in the frame
    # the render's letters are as tall as the geometry says (box-filtered edges: +-1 px)
    assert min(heights) >= predicted_px - 1 and min(heights) >= 7, sorted(heights)


def test_psf_sheet_has_every_preset_and_defocus_spreads_the_light(figures):
    from vrr.resources import preset_names

    for name in preset_names():
        assert (figures / "psf" / f"{name}.png").is_file(), name
        with open(figures / "psf" / f"{name}.csv", newline="") as handle:
            rows = [r for r in csv.reader(line for line in handle if not line.startswith("#"))]
        ee = {float(r[1]): float(r[4]) for r in rows[1:] if r[0] == "ee"}
        # the objects at infinity, 1 m and 33 cm, the eye focused at infinity: its least and
        # its most defocused object (a myope's are at its far point and at infinity)
        nearest, farthest = min(ee, key=abs), max(ee, key=abs)
        assert ee[nearest] > ee[farthest], (name, ee)


def test_speed_sheet_shows_the_bench_plots(figures):
    assert (figures / "speed" / "psf.png").is_file()
    # no placeholder: at the tiny size the simulation benchmark is not run, and its plot is
    # not invented (the sheet's footer says how to add it)
    assert not (figures / "speed" / "simulate.png").exists()


def test_a_second_run_renders_nothing_and_computes_no_psf(figures, capsys):
    psfs = sorted((figures / ".cache" / "psf").iterdir())
    assert main(["figure", "chart", "--size", "tiny", "-o", str(figures)]) == 0
    err = capsys.readouterr().err
    assert "from the cache" in err and "spp:" not in err.replace("spp: from the cache", "")
    assert sorted((figures / ".cache" / "psf").iterdir()) == psfs


def test_the_gallery_is_the_same_bytes_at_the_same_seed(figures, tmp_path, monkeypatch):
    """Two regenerations from fresh renders (same seed) give byte-identical gallery files.

    Why the committed gallery itself is not regenerated here: it is the small size, minutes
    of rendering and PSFs, and its bytes are those of one Mitsuba variant (``llvm_ad_rgb`` and
    ``scalar_rgb`` draw different samples); ``make gallery-check`` compares them, and
    ``test_the_committed_gallery_matches_its_manifest`` checks what is committed.
    """
    from vrr.figures.gallery import GALLERY, write_gallery

    # PSFs from this module's run (their keys are the engine's); renders and blur afresh
    monkeypatch.setenv("VRR_PSF_CACHE", str(figures / ".cache" / "psf"))
    cubes = tuple(image for image in GALLERY if image.figure == "cubes")
    first = write_gallery(tmp_path / "a", size="tiny", work=tmp_path / "wa", images=cubes,
                          stream=None)
    second = write_gallery(tmp_path / "b", size="tiny", work=tmp_path / "wb", images=cubes,
                           stream=None)
    assert [p.name for p in first] == [image.name for image in cubes]
    for a, b in zip(first, second, strict=True):
        assert a.read_bytes() == b.read_bytes(), a.name


def test_night_veil_above_the_headlamps_grows_with_age_and_cataract(figures):
    """The sky 5 deg above the oncoming headlamps: the veil orders the eyes as their log s."""
    from vrr.figures.night import COARSER

    folder = figures / "night"
    width, height = (n // COARSER for n in TINY.frame(NATIVE_FRAMES["night-road"]))
    pitch_deg = TINY.pitch_arcmin * COARSER / 60.0
    # headlamps 58 m ahead, 3.5 m to the left (the image's left is world +x), 0.65 m below
    col = int(round(width / 2 - np.degrees(np.arctan2(3.5, 58.0)) / pitch_deg))
    row = int(round(height / 2 + np.degrees(np.arctan2(0.65, 58.0)) / pitch_deg - 5 / pitch_deg))
    patch = (slice(row - 2, row + 3), slice(col - 3, col + 4))

    def veil(stem):
        image = pixels(folder / f"{stem}.png")
        assert image.shape == (height, width, 3), stem
        return float(image[patch].mean())

    order = [veil(s) for s in ("pinhole", "young", "age70", "cataract_early", "cataract_advanced")]
    assert order == sorted(order) and order[-1] > order[1] + 0.1, order
    assert (folder / "glare.png").is_file()
