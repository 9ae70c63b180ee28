"""Render noise: the two-halves estimate, the noise target, the default sampler, no bias."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from vrr.quality import display_scores
from vrr.render import render_scene
from vrr.render.camera import chunk_sizes
from vrr.render.noise import NoiseEstimate, estimate_noise, split_halves, spp_for_noise
from vrr.render.scene import EYE_SAMPLER

#: Gaussian halves: the estimate's relative spread is sqrt(2 / pixels) (chi-square with one
#: degree of freedom per value): 0.6 % for 64 x 64 x 3 values; 5 % in MSE (0.2 dB) is 8 sigma.
SYNTHETIC_MSE_RTOL = 0.05
#: Renders: a tiny frame (48 x 36 x 3 values) of heavy-tailed pixel noise (edges, shadows):
#: the estimate and the seeds' measured difference are each good to ~0.3 dB; 1.5 dB allowed.
RENDER_DB_TOL = 1.5
#: Bias test: MSE(default, reference) / (var default + var reference) is 1 for no bias,
#: estimated over ~5 k values (relative spread ~3 %, more for heavy tails); a bias as large as
#: the noise makes it 2.
BIAS_RATIO_MAX = 1.35
TINY = dict(width=48, height=36, progress=False)


def _synthetic(rng, n_a, n_b, sigma=0.05):
    truth = rng.uniform(0.2, 0.8, size=(64, 64, 3))
    a = truth + rng.normal(0.0, sigma / math.sqrt(n_a), truth.shape)
    b = truth + rng.normal(0.0, sigma / math.sqrt(n_b), truth.shape)
    return truth, a, b


@pytest.mark.parametrize("n_a, n_b", [(8, 8), (9, 3)])
def test_the_halves_estimate_the_mean_squared_error_against_the_truth(rng, n_a, n_b):
    truth, a, b = _synthetic(rng, n_a, n_b)
    mean = (n_a * a + n_b * b) / (n_a + n_b)
    estimate = estimate_noise(a, b, n_a, n_b)
    true_mse = float(np.mean((mean - truth) ** 2))
    assert estimate.rms**2 == pytest.approx(true_mse, rel=SYNTHETIC_MSE_RTOL)
    assert estimate.spp == n_a + n_b
    shown, _ = display_scores(mean, truth)
    assert estimate.psnr_db == pytest.approx(shown, abs=10 * math.log10(1 + SYNTHETIC_MSE_RTOL))


def test_identical_halves_are_noise_free_and_bad_halves_are_refused():
    image = np.full((4, 4, 3), 0.5)
    assert estimate_noise(image, image, 2, 2).psnr_db == math.inf
    with pytest.raises(ValueError, match="shape"):
        estimate_noise(image, image[:2], 2, 2)
    with pytest.raises(ValueError, match="n_b=0"):
        estimate_noise(image, image, 2, 0)
    with pytest.raises(ValueError, match="NaN"):
        estimate_noise(image * np.nan, image, 2, 2)


def test_spp_for_noise_follows_variance_over_spp():
    estimate = NoiseEstimate(psnr_db=40.0, rms=0.01, spp=32)
    assert spp_for_noise(estimate, 50.0) == 320  # 10 dB = 10x the samples
    assert spp_for_noise(estimate, 43.0) == 64  # 3 dB = 1.995x
    assert spp_for_noise(estimate, 30.0) == 32  # never fewer than it has
    assert estimate.seeds_psnr_db == pytest.approx(40.0 - 10 * math.log10(2))


@pytest.mark.parametrize("spp, per_chunk", [(64, 21), (7, 100), (128, 85), (1, 1), (5, 2)])
def test_passes_are_as_equal_as_they_can_be(spp, per_chunk):
    sizes = chunk_sizes(spp, per_chunk)
    assert sum(sizes) == spp and max(sizes) <= per_chunk and max(sizes) - min(sizes) <= 1
    assert sum(split_halves(spp)) == spp and abs(np.subtract(*split_halves(spp))) <= 1


def test_the_estimate_predicts_how_far_apart_two_seeds_are(variant):
    """Independent sampler, Mitsuba's light set-up: noisy enough to measure on 48 x 36 px."""
    options = dict(TINY, sampler="independent", spp=16, variant=variant, ambient_weight=1)
    first = render_scene("cubes", seed=1, **options)
    second = render_scene("cubes", seed=2, **options)
    measured, _ = display_scores(first.rgb, second.rgb)
    predicted = -10 * math.log10(10 ** (-first.noise.psnr_db / 10)
                                 + 10 ** (-second.noise.psnr_db / 10))
    assert measured == pytest.approx(predicted, abs=RENDER_DB_TOL)
    assert first.attributes["vrr.noise_psnr_db"] == f"{first.noise.psnr_db:.2f}"
    assert first.attributes["vrr.sampler"] == "independent"


def test_the_default_is_unbiased_against_mitsubas_independent_sampler_and_light_set_up(variant):
    """Default sampler and light set-up against Mitsuba's defaults (an independent method)."""
    default = render_scene("chart", seed=3, variant=variant, spp=32, **TINY)
    reference = render_scene("chart", seed=4, variant=variant, sampler="independent", spp=256,
                             ambient_weight=1, **TINY)
    mse = float(np.mean((default.rgb.astype(np.float64) - reference.rgb) ** 2))
    ratio = mse / (default.noise.rms**2 + reference.noise.rms**2)
    assert ratio < BIAS_RATIO_MAX
    assert default.noise.rms < reference.noise.rms / 4  # and far less noisy at 1/8 the spp


def test_a_noise_target_is_reached_and_an_unreachable_one_warns(variant):
    options = dict(TINY, sampler="independent", variant=variant, ambient_weight=1)
    pilot = render_scene("cubes", spp=8, **options)
    target = pilot.noise.psnr_db + 6.0  # about 4x the samples
    reached = render_scene("cubes", spp=8, noise_db=target, **options)
    assert reached.noise.psnr_db >= target
    assert 8 < reached.noise.spp <= 4096
    assert reached.attributes["vrr.spp"] == str(reached.noise.spp)
    with pytest.warns(UserWarning, match="noise target .* not reached"):
        render_scene("cubes", spp=4, noise_db=pilot.noise.psnr_db + 20.0, max_spp=8, **options)


def test_a_scene_that_sets_a_sampler_keeps_it_and_one_that_does_not_gets_the_default(
        variant, tmp_path):
    from vrr.render.scene import DEFAULT_SAMPLER

    scene = {"type": "scene", "integrator": {"type": "path"},
             "light": {"type": "constant"},
             "sensor": {"type": "perspective", "sampler": {"type": "ldsampler"}}}
    options = dict(width=8, height=6, spp=4, variant=variant, progress=False)
    assert render_scene(scene, **options).attributes["vrr.sampler"] == "ldsampler"
    del scene["sensor"]["sampler"]
    assert render_scene(scene, **options).attributes["vrr.sampler"] == DEFAULT_SAMPLER
    assert render_scene(scene, sampler="stratified", **options).attributes["vrr.sampler"] == (
        "stratified")
    xml = tmp_path / "mine.xml"
    xml.write_text('<scene version="3.0.0"><emitter type="constant"/><sensor type="perspective">'
                   '<sampler type="orthogonal"/><film type="hdrfilm"/></sensor></scene>')
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert render_scene(xml, **options).attributes["vrr.sampler"] == "orthogonal"
    with pytest.raises(ValueError, match="sampler must be 'auto' or one of .*multijitter"):
        render_scene(scene, sampler="halton", **options)
    with pytest.raises(ValueError, match="noise_db must be a finite number > 0"):
        render_scene(scene, noise_db=-1.0, **options)


def test_the_clis_sampler_choices_are_the_renderers():
    from vrr.cli.render import SAMPLER_NAMES
    from vrr.render.scene import SAMPLERS

    assert SAMPLER_NAMES == tuple(SAMPLERS)


def test_vrr_render_prints_the_noise_and_records_it_in_the_exr(variant, tmp_path, capsys):
    from vrr.cli import main
    from vrr.io.exr import read_exr_attributes

    out = tmp_path / "cubes.exr"
    code = main(["render", "cubes", "-o", str(out), "--width", "24", "--height", "18",
                 "--spp", "8", "--overscan", "0"])
    assert code == 0
    printed = capsys.readouterr().err
    header = read_exr_attributes(out)
    assert f"noise {float(header['vrr.noise_psnr_db']):.1f} dB PSNR" in printed
    assert header["vrr.sampler"] == "ldsampler" and header["vrr.spp"] == "8"


@pytest.mark.parametrize("sampler, asked, exact", [("ldsampler", 150, 64), ("ldsampler", 3, 1),
                                                   ("multijitter", 32, 30), ("independent", 7, 7)])
def test_passes_are_counts_the_sampler_takes_exactly(variant, sampler, asked, exact):
    """Mitsuba rounds 32 up to 35 for multijitter, and ldsampler to powers of 4."""
    import mitsuba as mi

    from vrr.render.camera import exact_count

    sensor = mi.load_dict({"type": "perspective", "sampler": {"type": sampler}})
    assert exact_count(sensor, asked) == exact
    scene = {"type": "scene", "light": {"type": "constant"},
             "sensor": {"type": "perspective", "sampler": {"type": sampler}}}
    result = render_scene(scene, width=4, height=4, spp=asked, variant=variant, progress=False)
    assert result.attributes["vrr.spp"] == str(asked) == str(result.noise.spp)


def test_a_benchmarks_cached_truth_keeps_its_noise(variant, tmp_path):
    from vrr.bench.render_cache import cached_render

    options = dict(width=16, height=12, spp=8, variant=variant, eye="emmetrope",
                   focus_distance_m=0.3)
    made = cached_render(tmp_path, "truth", "cubes", **options)
    kept = cached_render(tmp_path, "truth", "cubes", **options)
    assert not made.cached and kept.cached
    assert kept.noise_db == made.noise_db and math.isfinite(made.noise_db)


def test_the_ray_traced_eye_with_the_default_sampler_is_unbiased_and_its_noise_is_estimated(
        variant):
    """Pixel x pupil jointly (vrr's "sobol") against the independent sampler, the same eye.

    (How much faster it converges is ``vrr bench noise --truth``'s to say, at 512 x 384.)
    """
    view = dict(TINY, variant=variant, eye="keratoconus", chromatic="none",
                focus_distance_m=0.5)
    default = render_scene("road", seed=5, spp=64, **view)
    reference = render_scene("road", seed=6, spp=256, sampler="independent", ambient_weight=1,
                             **view)
    assert default.attributes["vrr.sampler"] == EYE_SAMPLER
    mse = float(np.mean((default.rgb.astype(np.float64) - reference.rgb) ** 2))
    assert mse / (default.noise.rms**2 + reference.noise.rms**2) < BIAS_RATIO_MAX
