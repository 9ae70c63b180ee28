"""The ray-traced eye (``vrr_eye`` sensor) against thinlens, the PSF engine and analytic blur."""

from __future__ import annotations

import math

import mitsuba as mi
import numpy as np
import pytest

from tests.helpers import dot_scene
from vrr.optics.pupil import stiles_crawford_radius2
from vrr.optics.wavefront import Wavefront
from vrr.pointspread import psf
from vrr.quality import psnr_db
from vrr.render import render_scene
from vrr.render.monomials import eval_monomials, slope_monomials

ARCMIN = math.radians(1.0 / 60.0)
#: The issue's bar for "no aberrations = thinlens" at equal spp.
THINLENS_PSNR_DB = 38.0
#: Centroid of a sharp dot (a 4 px disc): box-filtered pixels give an unbiased centroid and
#: 256 spp leave ~0.01 px of noise, so 0.05 px catches an error in slope scale or sign (4.6 px).
SHARP_CENTROID_TOL_PX = 0.05
#: Moments of a blurred dot from ~10^4 Monte Carlo hits: ~1 % noise on the second moment.
BLUR_MOMENT_RTOL = 0.05
BLUR_CENTROID_TOL_PX = 0.25




def _eye_file(tmp_path, coefficients, pupil_mm, rho=0.0):
    text = "\n".join([
        "[wavefront]",
        f"pupil_diameter_mm = {pupil_mm}",
        "coefficients_um = { " + ", ".join(f'"{j}" = {c}' for j, c in coefficients.items()) + " }",
        "[eye]",
        f"stiles_crawford_rho = {rho}",
        "chromatic = \"none\"",
    ])
    path = tmp_path / "eye.toml"
    path.write_text(text + "\n")
    return path


def _moments(image):
    w = image.sum(axis=-1).astype(np.float64)
    rows, cols = np.mgrid[0 : w.shape[0], 0 : w.shape[1]]
    total = w.sum()
    r0, c0 = (rows * w).sum() / total, (cols * w).sum() / total
    return r0, c0, ((rows - r0) ** 2 * w).sum() / total, ((cols - c0) ** 2 * w).sum() / total


def test_slope_monomials_reproduce_the_wavefront_slopes(rng):
    wavefront = Wavefront(rng.normal(0.0, 0.2, 28), pupil_diameter_mm=5.0)
    ax, ay = slope_monomials(wavefront)
    x, y = rng.uniform(-1, 1, (2, 200)) * 2.5 / math.sqrt(2)
    gx, gy = wavefront.slopes(x, y)
    np.testing.assert_allclose(eval_monomials(ax, x / 2.5, y / 2.5), gx, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(eval_monomials(ay, x / 2.5, y / 2.5), gy, rtol=1e-9, atol=1e-15)


def test_stiles_crawford_inverse_cdf_is_the_truncated_exponential(rng):
    rho, radius = 0.12, 3.0
    s = stiles_crawford_radius2(rng.uniform(0, 1, 200_000), rho, radius)
    a = rho * math.log(10.0)
    r2 = radius * radius
    mean = 1.0 / a - r2 * math.exp(-a * r2) / (1.0 - math.exp(-a * r2))
    assert s.min() >= 0.0 and s.max() <= r2
    assert s.mean() == pytest.approx(mean, rel=0.01)


def test_unaberrated_eye_matches_thinlens_at_equal_spp(variant):
    scene = mi.load_dict({
        "type": "scene", "integrator": {"type": "path"},
        "near": {"type": "sphere", "center": [0.004, 0.0, 0.2], "radius": 0.006,
                 "bsdf": {"type": "diffuse",
                          "reflectance": {"type": "rgb", "value": [0.8, 0.1, 0.1]}}},
        "far": {"type": "rectangle", "to_world": mi.ScalarTransform4f().translate([0, 0, 0.6])
                .rotate([0, 1, 0], 180).scale(0.2),
                "bsdf": {"type": "diffuse", "reflectance": {"type": "checkerboard"}}},
        "light": {"type": "constant"},
    }, optimize=False)
    common = {
        "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 0], target=[0, 0, 1],
                                                   up=[0, 1, 0]),
        "fov": 6.0,
        "film": {"type": "hdrfilm", "width": 64, "height": 48, "rfilter": {"type": "box"}},
        "sampler": {"type": "independent", "sample_count": 16},
    }
    thin = mi.load_dict({"type": "thinlens", "aperture_radius": 1.5e-3, "focus_distance": 0.3,
                         **common})
    eye = mi.load_dict({"type": "vrr_eye", "pupil_diameter_mm": 3.0, "focus_distance_m": 0.3,
                        **common})
    a = np.array(mi.render(scene, sensor=thin, seed=3))
    b = np.array(mi.render(scene, sensor=eye, seed=3))
    assert a.std() > 0.05  # a real image, with defocused edges
    assert psnr_db(a, b) > THINLENS_PSNR_DB


def test_tilt_moves_a_point_where_the_psf_engine_says(variant, tmp_path):
    # c(1,1) = +1 µm, c(1,-1) = +0.5 µm over 6 mm: slopes (2/3, 1/3) mrad -> the point moves
    # 4.58 px toward the patient's left (image left) and 2.29 px up at 0.5' per pixel
    coefficients = {1: 0.5, 2: 1.0}
    scene = dot_scene(48, 1.0, radius_px=2.0)
    plain = render_scene(scene, width=48, height=48, spp=256, variant=variant,
                         focus_distance_m=1.0, pupil_diameter_mm=6.0)
    tilted = render_scene(scene, width=48, height=48, spp=256, variant=variant,
                          focus_distance_m=1.0, eye=_eye_file(tmp_path, coefficients, 6.0))
    r0, c0, *_ = _moments(plain.rgb)
    r1, c1, *_ = _moments(tilted.rgb)
    kernel = psf(Wavefront(coefficients, 6.0), pitch_arcmin=0.5, method="geometric")
    n = kernel.shape[0]
    rows, cols = np.mgrid[0:n, 0:n]
    expected_dc = float((kernel * cols).sum() - n // 2)
    expected_dr = float((kernel * rows).sum() - n // 2)
    assert expected_dc == pytest.approx(-4.58, abs=0.01)  # the issue's worked example
    assert c1 - c0 == pytest.approx(expected_dc, abs=SHARP_CENTROID_TOL_PX)
    assert r1 - r0 == pytest.approx(expected_dr, abs=SHARP_CENTROID_TOL_PX)
    assert c0 == pytest.approx(23.5, abs=SHARP_CENTROID_TOL_PX)  # unaberrated: on axis


def test_defocus_and_coma_blur_match_the_geometric_psf(variant, tmp_path):
    # object at 1 m, eye focused at 0.5 m (Δ = -1 D) with vertical coma: the sensor's
    # thin-lens term and the PSF engine's c(2,0) must give the same blur
    coefficients = {7: 0.25}
    pupil, dot_radius_px = 3.0, 1.5
    eye_path = _eye_file(tmp_path, coefficients, pupil)
    image = render_scene(dot_scene(64, 1.0, radius_px=dot_radius_px), width=64, height=64,
                         spp=1024, variant=variant, focus_distance_m=0.5, eye=eye_path).rgb
    r0, c0, var_r, var_c = _moments(image)
    wavefront = Wavefront(coefficients, pupil).with_defocus(1.0 - 1.0 / 0.5)
    kernel = psf(wavefront, pitch_arcmin=0.5, method="geometric", size_px=63)
    kr, kc, kvar_r, kvar_c = _moments(kernel[..., None])
    disc_var = dot_radius_px**2 / 4.0  # the dot is a uniform disc, not a point
    assert r0 - 31.5 == pytest.approx(kr - 31, abs=BLUR_CENTROID_TOL_PX)
    assert c0 - 31.5 == pytest.approx(kc - 31, abs=BLUR_CENTROID_TOL_PX)
    assert var_r == pytest.approx(kvar_r + disc_var, rel=BLUR_MOMENT_RTOL)
    assert var_c == pytest.approx(kvar_c + disc_var, rel=BLUR_MOMENT_RTOL)


def test_stiles_crawford_narrows_defocus_blur_by_the_analytic_factor(variant):
    # pure defocus: light from pupil radius r lands at blur radius ∝ r, so the blur's second
    # moment scales with <r^2>, which Stiles-Crawford weighting 10^(-ρ r^2) reduces
    rho, pupil = 0.15, 6.0
    scene = dot_scene(64, 1.0, radius_px=1.5)
    kwargs = dict(width=64, height=64, spp=512, variant=variant, focus_distance_m=0.7,
                  pupil_diameter_mm=pupil)
    *_, var_r0, var_c0 = _moments(render_scene(scene, **kwargs).rgb)
    *_, var_r1, var_c1 = _moments(render_scene(scene, stiles_crawford_rho=rho, **kwargs).rgb)
    a, r2 = rho * math.log(10.0), (pupil / 2) ** 2
    ratio = (1.0 / a - r2 * math.exp(-a * r2) / (1.0 - math.exp(-a * r2))) / (r2 / 2.0)
    disc_var = 1.5**2 / 4.0 + 1 / 12  # the dot's disc and the pixel's box, per axis
    measured = (var_r1 + var_c1 - 2 * disc_var) / (var_r0 + var_c0 - 2 * disc_var)
    assert ratio < 0.8  # the effect is large enough to test
    assert measured == pytest.approx(ratio, rel=BLUR_MOMENT_RTOL)


def test_eye_sensor_rejects_bad_properties(variant):
    base = {"type": "vrr_eye", "film": {"type": "hdrfilm", "width": 4, "height": 4}}
    with pytest.raises(RuntimeError, match="focus_distance_m is required"):
        mi.load_dict(base)
    with pytest.raises(RuntimeError, match="focus_distance_m must be > 0"):
        mi.load_dict({**base, "focus_distance_m": -1.0})
    with pytest.raises(ValueError, match="unknown|preset|eye"):
        render_scene(dot_scene(8, 1.0, 1.0), variant=variant, eye="no-such-eye",
                     focus_distance_m=1.0)


def test_chromatic_blur_per_channel_matches_the_eyes_chromatic_defocus(variant, tmp_path):
    # a point in focus for the reference wavelength, through an otherwise perfect chromatic eye:
    # each channel is a mix of defocus disks of radius R |ΔRx(λ)|, so its per-axis variance is
    # the mean over the channel's wavelengths of (R ΔRx)^2 / 4 (a uniform disk), plus the dot's
    # (the blue channel is blurred ~10x more than the green one, so a channel mix-up fails)
    from vrr.optics.eyefile import load_eye
    from vrr.pointspread.spectral import channel_wavelengths
    from vrr.render.eye_sensor import CHROMATIC_NODES

    path = _eye_file(tmp_path, {4: 0.0}, 6.0).read_text().replace("chromatic = \"none\"",
                                                                    "chromatic = true")
    (tmp_path / "chromatic.toml").write_text(path)
    eye_path = tmp_path / "chromatic.toml"
    eye = load_eye(eye_path)
    size, dot_px = 96, 3.0
    kwargs = dict(width=size, height=size, spp=1536, variant=variant, focus_distance_m=1.0)
    scene = dot_scene(size, 1.0, radius_px=dot_px)
    image = render_scene(scene, eye=eye_path, **kwargs).rgb
    reference = render_scene(scene, pupil_diameter_mm=6.0, **kwargs).rgb
    wavelengths, _ = channel_wavelengths(CHROMATIC_NODES)
    pitch_rad = math.tan(0.5 * ARCMIN)
    for c in range(3):
        shifts = np.array([eye.chromatic_defocus_dpt(float(lam)) for lam in wavelengths[c]])
        # + the dot (a uniform disc) + the pixel's own box (1/12 px^2 per axis)
        expected = np.mean((3e-3 * shifts / pitch_rad) ** 2) / 4.0 + dot_px**2 / 4.0 + 1 / 12
        *_, var_r, var_c = _moments(image[..., c : c + 1])
        assert 0.5 * (var_r + var_c) == pytest.approx(expected, rel=BLUR_MOMENT_RTOL), c
        # one channel per ray with weight 3: each channel's light is conserved
        assert image[..., c].sum() == pytest.approx(reference[..., c].sum(), rel=0.02)


def test_vrr_eye_works_in_plain_mitsuba_xml(variant):
    # use_variant registered the plugin: a hand-written scene can name it
    scene = mi.load_string("""
    <scene version="3.0.0">
        <sensor type="vrr_eye">
            <float name="focus_distance_m" value="0.5"/>
            <float name="pupil_diameter_mm" value="4"/>
            <string name="eye" value="emmetrope"/>
            <float name="fov" value="2"/>
            <film type="hdrfilm">
                <integer name="width" value="8"/><integer name="height" value="6"/></film>
        </sensor>
        <emitter type="constant"/>
        <integrator type="path"/>
    </scene>""")
    sensor = scene.sensors()[0]
    assert "pupil_diameter_mm=4" in str(sensor)
    image = np.array(mi.render(scene, spp=8))
    np.testing.assert_allclose(image.mean(), 1.0, rtol=1e-5)


def test_luminance_mode_blurs_by_v_lambda_and_keeps_grey_grey(variant, tmp_path):
    # the same perfect chromatic eye in luminance mode: every ray carries all three channels,
    # so a white dot stays exactly grey, and its blur is the V(λ)-weighted mix of defocus disks
    from vrr.optics.eyefile import load_eye
    from vrr.pointspread.spectral import luminance_wavelengths
    from vrr.render.eye_sensor import CHROMATIC_NODES

    text = _eye_file(tmp_path, {4: 0.0}, 6.0).read_text().replace(
        "chromatic = \"none\"", 'chromatic = "luminance"')
    eye_path = tmp_path / "luminance.toml"
    eye_path.write_text(text)
    eye = load_eye(eye_path)
    size, dot_px = 96, 3.0
    kwargs = dict(width=size, height=size, spp=1024, variant=variant, focus_distance_m=1.0)
    image = render_scene(dot_scene(size, 1.0, radius_px=dot_px), eye=eye_path, **kwargs).rgb
    np.testing.assert_array_equal(image[..., 0], image[..., 1])
    np.testing.assert_array_equal(image[..., 0], image[..., 2])
    wavelengths, _ = luminance_wavelengths(CHROMATIC_NODES)
    shifts = np.array([eye.chromatic_defocus_dpt(float(lam)) for lam in wavelengths])
    pitch_rad = math.tan(0.5 * ARCMIN)
    expected = np.mean((3e-3 * shifts / pitch_rad) ** 2) / 4.0 + dot_px**2 / 4.0 + 1 / 12
    *_, var_r, var_c = _moments(image[..., :1])
    assert 0.5 * (var_r + var_c) == pytest.approx(expected, rel=BLUR_MOMENT_RTOL)
    # much less than the retinal blue channel's, more than an achromatic eye's
    assert expected > 1.5 * (dot_px**2 / 4.0 + 1 / 12)


def test_chromatic_property_takes_the_modes(variant):
    def sensor(value):
        return mi.load_dict({
            "type": "vrr_eye", "focus_distance_m": 1.0, "eye": "emmetrope", "chromatic": value,
            "film": {"type": "hdrfilm", "width": 4, "height": 4},
        })

    assert "chromatic=luminance" in str(sensor("luminance"))
    assert "chromatic=retinal" in str(sensor(True))
    assert "chromatic=none" in str(sensor(False))
    with pytest.raises(Exception, match="chromatic must be one of"):
        sensor("rainbow")
