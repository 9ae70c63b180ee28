"""Rendering: exact depth, exact pitch and orientation, depth peeling, overscan, variants."""

from __future__ import annotations

import math

import mitsuba as mi
import numpy as np
import pytest

import vrr
from vrr.render import render_scene, use_variant
from vrr.render import variant as variant_module

ARCMIN = math.radians(1.0 / 60.0)
#: Depth is one float32 ray intersection per pixel: relative error ~1e-7; 1e-4 is the spec.
DEPTH_RTOL = 1e-4
#: Separation of two dots, relative (the spec's 0.5 %).
SEPARATION_RTOL = 0.005




def eye_sensor(width, height):
    return {
        "type": "perspective",
        "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 0], target=[0, 0, 1],
                                                   up=[0, 1, 0]),
        "fov": 30.0,
        "film": {"type": "hdrfilm", "width": width, "height": height},
    }


def emissive(radiance):
    return {"type": "area", "radiance": {"type": "rgb", "value": radiance}}


def test_plane_depth_exact_and_sky_infinite(variant):
    # a tilted plane z = z0 + a*y (in front of the upper half the slope brings it closer),
    # and a frontal card: z-depth along the axis is z0 / (1 - a * ty) for a pixel at tangent ty
    z0, slope = 0.5, 0.3
    HALF_X = 0.03  # noqa: N806 - the card's half width, m: leaves sky on both sides
    width, height, pitch = 48, 36, 20.0
    angle = math.degrees(math.atan(slope))
    scene = {
        "type": "scene",
        "sensor": eye_sensor(64, 48),
        "plane": {
            "type": "rectangle",
            "to_world": mi.ScalarTransform4f().translate([0, 0, z0]).rotate([1, 0, 0], angle)
            .scale([HALF_X, 0.5, 1.0]),
        },
    }
    result = render_scene(scene, width=width, height=height, pitch_arcmin=pitch, spp=1,
                          variant=variant)
    depth = result.depth_m
    tan_p = math.tan(pitch * ARCMIN)
    rows = np.arange(height)
    ty = (height / 2 - (rows + 0.5)) * tan_p  # +y up, rows down
    # the rectangle's plane: points (x, y, z) with z = z0 + y * tan(angle)
    expected = z0 / (1.0 - np.tan(np.radians(angle)) * ty)
    tx = (width / 2 - (np.arange(width) + 0.5)) * tan_p
    hit_x = np.abs(tx[None, :] * expected[:, None]) < HALF_X
    hit_y = np.abs(ty * expected) < 0.5 * math.cos(math.radians(angle))
    inside = hit_x & hit_y[:, None]
    assert inside.sum() > 0.3 * inside.size and (~inside).sum() > 0.3 * inside.size
    expected2d = np.broadcast_to(expected[:, None], depth.shape)
    edge = np.abs(np.abs(tx[None, :] * expected[:, None]) - HALF_X) < 2 * tan_p * expected[:, None]
    safe = inside & ~edge
    np.testing.assert_allclose(depth[safe], expected2d[safe], rtol=DEPTH_RTOL)
    assert np.all(np.isposinf(depth[~inside & ~edge]))
    assert depth.dtype == np.float32 and not np.isnan(depth).any()


def _centroid(image):
    weights = image.sum(axis=-1)
    rows, cols = np.mgrid[0 : weights.shape[0], 0 : weights.shape[1]]
    total = weights.sum()
    return (rows * weights).sum() / total, (cols * weights).sum() / total


def test_two_dots_land_the_expected_pixels_apart_and_plus_x_is_image_left(variant):
    pitch, width, height = 0.5, 200, 40
    distance = 1.0
    # dot A at world +x (the patient's left) 40' off axis, dot B at -x 30' off axis
    t_a, t_b = math.tan(40.0 * ARCMIN), math.tan(-30.0 * ARCMIN)
    radius = 0.4 * math.tan(pitch * ARCMIN) * distance  # 0.8 px wide dots
    scene = {"type": "scene", "sensor": eye_sensor(width, height)}
    for name, t in (("a", t_a), ("b", t_b)):
        scene[name] = {"type": "sphere", "center": [t * distance, 0.0, distance],
                       "radius": radius, "emitter": emissive([1.0, 1.0, 1.0])}
    result = render_scene(scene, width=width, height=height, pitch_arcmin=pitch, spp=64,
                          variant=variant)
    image = result.rgb
    left, right = image[:, : width // 2 - 5], image[:, width // 2 - 5 :]
    _, col_left = _centroid(left)
    _, col_right = _centroid(right)
    col_right += width // 2 - 5
    expected = (t_a - t_b) / math.tan(pitch * ARCMIN)
    assert col_right - col_left == pytest.approx(expected, rel=SEPARATION_RTOL)
    # +x dot is the one on the left: its predicted column is centre - t_a / tan(p)
    assert col_left == pytest.approx(width / 2 - t_a / math.tan(pitch * ARCMIN) - 0.5, abs=0.3)


def test_two_layers_reveal_the_wall_behind_a_card(variant):
    # an emissive wall (exact radiance, no lighting noise) and a closed box "card" in front:
    # layer 1 must skip both faces of the box and show the wall, at the wall's depth
    wall_z, card_z = 1.0, 0.5
    scene = {
        "type": "scene",
        "sensor": eye_sensor(40, 30),
        "wall": {"type": "rectangle", "to_world": mi.ScalarTransform4f().translate([0, 0, wall_z])
                 .rotate([0, 1, 0], 180).scale(0.5), "emitter": emissive([0.0, 0.0, 2.0])},
        "card": {"type": "cube", "to_world": mi.ScalarTransform4f().translate([0, 0, card_z])
                 .scale([0.015, 0.015, 0.01]), "emitter": emissive([3.0, 0.0, 0.0])},
    }
    result = render_scene(scene, width=40, height=30, pitch_arcmin=10.0, spp=4, layers=2,
                          variant=variant)
    (rgb0, depth0), (rgb1, depth1) = result.layers
    card = depth0 < 0.75
    assert 20 < card.sum() < 0.5 * card.size
    np.testing.assert_allclose(depth0[card], card_z - 0.01, rtol=DEPTH_RTOL)
    np.testing.assert_allclose(depth1[card], wall_z, rtol=DEPTH_RTOL)
    # colour at the card's inner pixels: red in front, the wall's blue behind
    inner = (card & np.roll(card, 1, 0) & np.roll(card, -1, 0)
             & np.roll(card, 1, 1) & np.roll(card, -1, 1))
    np.testing.assert_allclose(rgb0[inner], [[3.0, 0.0, 0.0]] * int(inner.sum()), atol=1e-5)
    np.testing.assert_allclose(rgb1[inner], [[0.0, 0.0, 2.0]] * int(inner.sum()), atol=1e-5)
    # where the wall is in front, there is nothing behind it
    wall = (depth0 > 0.75) & np.isfinite(depth0)
    assert np.all(np.isposinf(depth1[wall]))


def test_overscan_frame_matches_plain_render_and_exr_window(variant, tmp_path):
    scene = {"type": "scene", "sensor": eye_sensor(32, 24),
             "ball": {"type": "sphere", "center": [0.01, 0.0, 0.3], "radius": 0.02},
             "wall": {"type": "rectangle",
                      "to_world": mi.ScalarTransform4f().translate([0, 0, 1.0])}}
    plain = render_scene(scene, width=32, height=24, pitch_arcmin=6.0, spp=1, variant=variant)
    wide = render_scene(scene, tmp_path / "o.exr", width=32, height=24, pitch_arcmin=6.0, spp=1,
                        overscan_px=5, variant=variant)
    assert wide.depth_m.shape == (34, 42)
    rgb, depth, window = vrr.read_exr(tmp_path / "o.exr", with_window=True)
    assert (window.x, window.y, window.width, window.height) == (5, 5, 32, 24)
    # pixel centres of the frame are the same rays with or without the margin
    np.testing.assert_allclose(window.crop(depth), plain.depth_m, rtol=1e-6)
    assert np.isfinite(depth[0, 0])  # the margin holds the wall just outside the frame


def test_depth_is_from_eye_not_near_clip_and_scene_without_integrator_renders(variant):
    scene = {"type": "scene", "sensor": eye_sensor(8, 6),
             "wall": {"type": "rectangle",
                      "to_world": mi.ScalarTransform4f().translate([0, 0, 0.25])
                      .rotate([0, 1, 0], 180)},  # face the eye: diffuse is one-sided
             "light": {"type": "constant"}}
    result = render_scene(scene, width=8, height=6, pitch_arcmin=1.0, spp=4, variant=variant)
    np.testing.assert_allclose(result.depth_m, 0.25, rtol=DEPTH_RTOL)
    assert result.rgb.mean() > 0.05  # a default path tracer lit the diffuse wall


def test_render_scene_validates_arguments(variant):
    scene = {"type": "scene", "sensor": eye_sensor(8, 6)}
    for kwargs, match in (({"spp": 0}, "spp"), ({"layers": 0}, "layers"),
                          ({"pitch_arcmin": -1}, "pitch_arcmin"), ({"overscan_px": -2}, "overscan"),
                          ({"width": 100000, "pitch_arcmin": 60}, "field"),
                          ({"eye": "emmetrope"}, "focus_distance_m"),
                          ({"focus_distance_m": 1.0, "layers": 2}, "layers > 1")):
        with pytest.raises(ValueError, match=match):
            render_scene(scene, variant=variant, **kwargs)
    with pytest.raises(ValueError, match="variant"):
        render_scene(scene, variant="cuda_ad_rgb")


def test_variant_fallback_when_the_probe_fails(variant, monkeypatch, tmp_path):
    monkeypatch.setenv("VRR_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("VRR_FORCE_PROBE_FAIL", "1")
    try:
        with pytest.warns(RuntimeWarning, match="falling back to 'scalar_rgb'"):
            assert use_variant("auto") == "scalar_rgb"
        assert mi.variant() == "scalar_rgb"
        # the fallback renders, layers included (the peel integrator in scalar mode)
        scene = {"type": "scene", "sensor": eye_sensor(6, 4),
                 "card": {"type": "cube", "to_world": mi.ScalarTransform4f().translate([0, 0, 0.5])
                          .scale([1, 1, 0.01])},
                 "wall": {"type": "rectangle", "to_world": mi.ScalarTransform4f()
                          .translate([0, 0, 1.0]).scale(3.0)}}
        with pytest.warns(RuntimeWarning, match="falling back"):
            result = render_scene(scene, width=6, height=4, pitch_arcmin=30.0, spp=1, layers=2)
        assert result.variant == "scalar_rgb"
        np.testing.assert_allclose(result.layers[1][1], 1.0, rtol=DEPTH_RTOL)
    finally:
        use_variant(variant)  # the module's variant again, whatever happened


def test_probe_result_is_cached_per_mitsuba_and_libllvm(monkeypatch, tmp_path):
    monkeypatch.setenv("VRR_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("VRR_FORCE_PROBE_FAIL", raising=False)
    calls = []

    class Done:
        returncode, stdout = 0, "ok True\n"

    def fake_run(*args, **kwargs):
        calls.append(args)
        return Done()

    monkeypatch.setattr(variant_module.subprocess, "run", fake_run)
    assert variant_module.probe_llvm() is True
    assert variant_module.probe_llvm() is True
    assert len(calls) == 1  # second answer from the cache
    cached = (tmp_path / "mitsuba_variant.json").read_text()
    assert "libllvm=" in cached and "mitsuba=" in cached
    # a different libLLVM is a different key: probed again, and this time it aborts
    monkeypatch.setenv("DRJIT_LIBLLVM_PATH", "/nonexistent/libLLVM-15.so")
    Done.returncode = -6
    assert variant_module.probe_llvm() is False
    assert len(calls) == 2


def test_reads_mitsubas_own_aov_depth_output(variant, tmp_path):
    # Mitsuba's aov integrator names its depth channel dd.y.T; read_exr finds it. Mitsuba's
    # depth is the ray length from the near-clip plane: t = (z - n) / cos(angle), so read as
    # radial distance and converted with the field it is z - n everywhere on a flat wall
    scene = mi.load_dict({
        "type": "scene",
        "integrator": {"type": "aov", "aovs": "dd.y:depth", "img": {"type": "path"}},
        "sensor": {**eye_sensor(8, 6), "near_clip": 0.01},
        "wall": {"type": "rectangle", "to_world": mi.ScalarTransform4f().translate([0, 0, 2.0])
                 .scale(5.0)},
    })
    mi.render(scene)
    scene.sensors()[0].film().bitmap().write(str(tmp_path / "aov.exr"))
    from vrr.render.camera import pitch_arcmin_for_fov_x

    with pytest.raises(ValueError, match="radial distance"):
        vrr.read_exr(tmp_path / "aov.exr")  # the file does not say its field
    rgb, depth = vrr.read_exr(tmp_path / "aov.exr", pitch_arcmin=pitch_arcmin_for_fov_x(8, 30.0))
    assert rgb.shape == (6, 8, 3)
    # corners are 17 degrees off-axis: without the conversion they would read 4.6 % deeper.
    # Mitsuba's depth is averaged over its filter footprint (a pixel is 3.8 degrees here, over
    # which 1/cos changes by up to 1.2 %, half of it either side): 0.6 % allowed
    np.testing.assert_allclose(depth, 2.0 - 0.01, rtol=6e-3)
    radial = vrr.read_exr(tmp_path / "aov.exr", depth_kind="z")[1]
    assert radial[0, 0] / depth[0, 0] > 1.04


def test_progress_bar_path_renders(variant, capsys):
    scene = {"type": "scene", "sensor": eye_sensor(8, 6), "light": {"type": "constant"}}
    result = render_scene(scene, width=8, height=6, pitch_arcmin=1.0, spp=3, variant=variant,
                          progress=True)
    np.testing.assert_allclose(result.rgb, 1.0, rtol=1e-5)  # the sky's radiance, exactly
    assert "render" in capsys.readouterr().err


def test_impossible_work_is_refused_before_mitsuba_allocates(monkeypatch, tmp_path):
    # refused before a variant is even set: 20000^2 px would end the process (SIGSEGV)
    monkeypatch.setenv("VRR_MEMORY_GB", "8")
    with pytest.raises(vrr.memory.MemoryBudgetError,
                       match=r"rendering 20000x20000 px \(width=20000, height=20000, "
                             r"overscan_px=0\) x 1 layer\(s\) at spp=1024 \(the noise target's "
                             r"max_spp\) needs about 5\d\.\d GiB.*8\.0 GiB budget"):
        render_scene("cubes", width=20000, height=20000)
    with pytest.raises(ValueError, match=r"200640x200480 px .* limit of 2\^32"):
        render_scene("cubes", width=640, height=480, overscan_px=100000)
    with pytest.raises(ValueError, match=r"must end in \.exr"):
        render_scene("cubes", tmp_path / "x.png", width=8, height=6)
    from vrr.render.camera import BYTES_PER_PIXEL, BYTES_PER_PIXEL_LAYER, estimate_render_bytes

    assert estimate_render_bytes(20000, 20000, 1) == \
        20000**2 * (BYTES_PER_PIXEL + BYTES_PER_PIXEL_LAYER)


def _eye_scene(sensor_type, **sensor):
    return {
        "type": "scene",
        "sensor": {"type": sensor_type, "fov": 2.0, "film": {"type": "hdrfilm", "width": 16,
                                                             "height": 12}, **sensor,
                   "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 0], target=[0, 0, 1],
                                                               up=[0, 1, 0])},
        "light": {"type": "constant"},
        "wall": {"type": "rectangle", "to_world": mi.ScalarTransform4f().translate([0, 0, 1.0])
                 .rotate([0, 1, 0], 180).scale(0.1),
                 "bsdf": {"type": "diffuse", "reflectance": {
                     "type": "checkerboard", "to_uv": mi.ScalarTransform4f().scale(40)}}},
    }


def test_a_scene_whose_sensor_is_vrr_eye_renders_through_that_eye(variant):
    """The scene's vrr_eye (README snippet) = the same eye passed to render_scene; not the
    pinhole."""
    options = dict(width=16, height=12, pitch_arcmin=1.0, spp=16, variant=variant, progress=False)
    from vrr.render.plugins import register

    register()
    in_scene = render_scene(_eye_scene("vrr_eye", focus_distance_m=0.45, pupil_diameter_mm=4.0,
                                       eye="astigmatic"), **options)
    passed = render_scene(_eye_scene("perspective"), eye="astigmatic", pupil_diameter_mm=4.0,
                          focus_distance_m=0.45, **options)
    as_object = render_scene(_eye_scene("perspective"), eye=vrr.load_eye("astigmatic"),
                             pupil_diameter_mm=4.0, focus_distance_m=0.45, **options)
    pinhole = render_scene(_eye_scene("perspective"), **options)
    np.testing.assert_array_equal(in_scene.rgb, passed.rgb)
    np.testing.assert_array_equal(as_object.rgb, passed.rgb)
    assert np.abs(passed.rgb - pinhole.rgb).max() > 0.05  # the eye blurs the checkerboard
    assert "eye=astigmatic" in in_scene.attributes["vrr.sensor"]
    text = repr(in_scene)
    assert text.startswith("RenderResult(16x12 px") and len(text) < 300


def test_the_docs_vrr_eye_snippet_in_my_card_renders(variant, repo_root, tmp_path):
    """The docs' vrr_eye sensor snippet (rendering guide) dropped into the authoring guide's
    my_card.xml."""
    import re

    guide = repo_root / "docs" / "guide"
    authoring = (guide / "authoring-scenes.md").read_text(encoding="utf-8")
    rendering = (guide / "rendering.md").read_text(encoding="utf-8")
    card = re.search(r"Save this as\n`my_card.xml`.*?```xml\n(.*?)```", authoring, re.S).group(1)
    snippet = re.search(r'(<sensor type="vrr_eye">.*?</sensor>)', rendering, re.S).group(1)
    xml = re.sub(r'<sensor type="perspective">.*?</sensor>', lambda m: snippet, card, flags=re.S)
    assert 'type="vrr_eye"' in xml
    (tmp_path / "my_card.xml").write_text(xml, encoding="utf-8")
    result = render_scene(tmp_path / "my_card.xml", width=16, height=12, spp=2, variant=variant,
                          progress=False)
    sensor = result.attributes["vrr.sensor"]
    assert "vrr_eye" in sensor and "eye=astigmatic" in sensor
    assert np.isfinite(result.rgb).all()


def test_a_vrr_eye_scene_cannot_peel_layers(variant):
    from vrr.render.plugins import register

    register()
    with pytest.raises(ValueError, match="scene's sensor is vrr_eye.*perspective sensor"):
        render_scene(_eye_scene("vrr_eye", focus_distance_m=0.45), width=8, height=6, spp=1,
                     layers=2, variant=variant)
