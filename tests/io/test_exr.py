"""EXR colour + depth files: round trips, overscan windows, layers, other renderers' channels."""

from __future__ import annotations

import numpy as np
import OpenEXR
import pytest

import vrr
from vrr.io import exr


def _random_layer(rng, height=6, width=8):
    rgb = rng.uniform(0.0, 50.0, (height, width, 3)).astype(np.float32)  # HDR: values > 1
    depth = rng.uniform(0.1, 10.0, (height, width)).astype(np.float32)
    depth[0, 0] = np.inf
    return rgb, depth


def _write_raw(path, channels, header=None):
    base = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    base.update(header or {})
    with OpenEXR.File(base, channels) as file:
        file.write(str(path))


def test_round_trip_is_bit_exact_float32_with_inf(tmp_path, rng):
    rgb, depth = _random_layer(rng)
    path = vrr.write_exr(tmp_path / "a.exr", rgb, depth)
    rgb2, depth2 = vrr.read_exr(path)
    assert rgb2.dtype == np.float32 and depth2.dtype == np.float32
    np.testing.assert_array_equal(rgb2, rgb)
    np.testing.assert_array_equal(depth2, depth)
    with OpenEXR.File(str(path), separate_channels=True) as file:
        channels = file.channels()
        assert set(channels) == {"R", "G", "B", "Z"}
        assert all(c.pixels.dtype == np.float32 for c in channels.values())


def test_layers_round_trip_front_to_back(tmp_path, rng):
    front, back, third = (_random_layer(rng) for _ in range(3))
    path = vrr.write_exr(tmp_path / "l.exr", *front, layers=[back, third])
    layers = vrr.read_layers(path)
    assert len(layers) == 3
    for (rgb, depth), (rgb2, depth2) in zip([front, back, third], layers, strict=True):
        np.testing.assert_array_equal(rgb2, rgb)
        np.testing.assert_array_equal(depth2, depth)
    with OpenEXR.File(str(path), separate_channels=True) as file:
        assert {"layer1.R", "layer1.Z", "layer2.B"} <= set(file.channels())


def test_overscan_data_window_exceeds_display_window(tmp_path, rng):
    rgb, depth = _random_layer(rng, height=14, width=20)
    path = vrr.write_exr(tmp_path / "o.exr", rgb, depth, overscan_px=3)
    with OpenEXR.File(str(path), separate_channels=True) as file:
        (dx0, dy0), (dx1, dy1) = (tuple(map(int, c)) for c in file.header()["dataWindow"])
        (wx0, wy0), (wx1, wy1) = (tuple(map(int, c)) for c in file.header()["displayWindow"])
    assert (dx0, dy0, dx1, dy1) == (-3, -3, 16, 10)
    assert (wx0, wy0, wx1, wy1) == (0, 0, 13, 7)
    rgb2, depth2, window = vrr.read_exr(path, with_window=True)
    np.testing.assert_array_equal(rgb2, rgb)  # the whole data window comes back
    assert window == exr.read_exr_window(path)
    assert (window.x, window.y, window.width, window.height) == (3, 3, 14, 8)
    assert window.overscan_px == 3
    np.testing.assert_array_equal(window.crop(depth2), depth[3:-3, 3:-3])
    layers, window2 = vrr.read_layers(path, with_window=True)
    assert window2 == window and len(layers) == 1


def test_targets_and_attributes_in_header(tmp_path, rng):
    targets = {"20/160": 0.4512, "20/20": 3.6096, "chart": 1.0}
    path = vrr.write_exr(tmp_path / "t.exr", *_random_layer(rng),
                         attributes={"vrr.targets": exr.format_targets(targets)})
    assert exr.read_exr_targets(path) == targets
    assert exr.read_exr_attributes(path)["vrr.targets"].startswith("20/160=")


@pytest.mark.parametrize("name", ["depth", "depth.V", "Z", "Depth.Z"])
def test_other_renderers_depth_channels_zero_means_no_hit(tmp_path, rng, name):
    rgb, depth = _random_layer(rng)
    depth[0, 0] = 0.0  # aov-style "no hit"
    channels = {c: rgb[..., k].copy() for k, c in enumerate("RGB")}
    channels[name] = depth
    _write_raw(tmp_path / "x.exr", channels)
    _, depth2 = vrr.read_exr(tmp_path / "x.exr")
    assert depth2[0, 0] == np.inf
    np.testing.assert_array_equal(depth2.ravel()[1:], depth.ravel()[1:])


def test_grey_image_and_explicit_depth_channel(tmp_path, rng):
    grey = rng.uniform(0, 1, (4, 5)).astype(np.float32)
    depth = np.full((4, 5), 2.0, np.float32)
    _write_raw(tmp_path / "y.exr", {"Y": grey, "dist": depth})
    rgb, depth2 = vrr.read_exr(tmp_path / "y.exr", depth_channel="dist")
    np.testing.assert_array_equal(rgb, np.repeat(grey[..., None], 3, axis=-1))
    np.testing.assert_array_equal(depth2, depth)


def test_clear_errors(tmp_path, rng):
    rgb, depth = _random_layer(rng)
    _write_raw(tmp_path / "nodepth.exr", {c: rgb[..., k].copy() for k, c in enumerate("RGB")})
    with pytest.raises(ValueError, match="no depth channel"):
        vrr.read_exr(tmp_path / "nodepth.exr")
    with pytest.raises(ValueError, match="no depth channel 'nope'"):
        vrr.read_exr(tmp_path / "nodepth.exr", depth_channel="nope")
    _write_raw(tmp_path / "nocolour.exr", {"Z": depth})
    with pytest.raises(ValueError, match="no colour channels"):
        vrr.read_exr(tmp_path / "nocolour.exr")
    bad = depth.copy()
    bad[1, 1] = np.nan
    _write_raw(tmp_path / "nan.exr",
               {**{c: rgb[..., k].copy() for k, c in enumerate("RGB")}, "Z": bad})
    with pytest.raises(ValueError, match="NaN"):
        vrr.read_exr(tmp_path / "nan.exr")
    with pytest.raises(FileNotFoundError):
        vrr.read_exr(tmp_path / "missing.exr")
    (tmp_path / "text.exr").write_text("not an exr")
    with pytest.raises(ValueError, match="not an OpenEXR file"):
        vrr.read_exr(tmp_path / "text.exr")


def test_write_validates_and_leaves_no_partial_file(tmp_path, rng):
    rgb, depth = _random_layer(rng)
    with pytest.raises(ValueError, match="depth_m of layer 0 must be > 0"):
        vrr.write_exr(tmp_path / "bad.exr", rgb, np.zeros_like(depth))
    with pytest.raises(ValueError, match=r"shape \(H, W, 3\)"):
        vrr.write_exr(tmp_path / "bad.exr", rgb[..., :2], depth)
    with pytest.raises(ValueError, match="overscan_px"):
        vrr.write_exr(tmp_path / "bad.exr", rgb, depth, overscan_px=3)
    with pytest.raises(FileNotFoundError):
        vrr.write_exr(tmp_path / "nofolder" / "a.exr", rgb, depth)
    assert list(tmp_path.iterdir()) == []


def test_parse_targets_rejects_malformed():
    assert exr.parse_targets("") == {}
    with pytest.raises(ValueError, match="malformed"):
        exr.parse_targets("20/160=-1")
    with pytest.raises(ValueError, match="target name"):
        exr.format_targets({"a=b": 1.0})


# --------------------------------------------------------------------------- other renderers
#: float32 relative round-off of the radial -> z conversion (a sqrt and a division of
#: float32 values, each within half an ulp: 2 x 6e-8, with margin).
RADIAL_TOL = 5e-7


def _blender_channels(rgb, depth, layer="ViewLayer"):
    """Channels as Blender/Cycles writes a multilayer EXR: half colour + alpha, float Z."""
    channels = {f"{layer}.Combined.{c}": rgb[..., k].astype(np.float16)
                for k, c in enumerate("RGB")}
    channels[f"{layer}.Combined.A"] = np.ones(rgb.shape[:2], np.float16)
    channels[f"{layer}.Depth.Z"] = depth.astype(np.float32)
    return channels


def test_blender_multilayer_half_colour_and_sky(tmp_path, rng):
    rgb, depth = _random_layer(rng)
    depth[0, 0] = 1e10  # Blender's sky
    _write_raw(tmp_path / "b.exr", _blender_channels(rgb, depth))
    rgb2, depth2 = vrr.read_exr(tmp_path / "b.exr")
    np.testing.assert_array_equal(rgb2, rgb.astype(np.float16).astype(np.float32))
    assert depth2[0, 0] == np.inf
    np.testing.assert_array_equal(depth2.ravel()[1:], depth.ravel()[1:])
    # the depth channel by its full name, or after the layer's prefix, reads the same
    for name in ("ViewLayer.Depth.Z", "Depth.Z"):
        np.testing.assert_array_equal(vrr.read_exr(tmp_path / "b.exr", depth_channel=name)[1],
                                      depth2)


def test_several_view_layers_need_a_choice(tmp_path, rng):
    front, back = _random_layer(rng), _random_layer(rng)
    _write_raw(tmp_path / "b2.exr", {**_blender_channels(*front, "ViewLayer"),
                                     **_blender_channels(*back, "RenderLayer")})
    with pytest.raises(ValueError, match=r"2 layers .*'RenderLayer', 'ViewLayer'.*layer=NAME"):
        vrr.read_exr(tmp_path / "b2.exr")
    np.testing.assert_array_equal(vrr.read_exr(tmp_path / "b2.exr", layer="RenderLayer")[1],
                                  back[1])
    np.testing.assert_array_equal(vrr.read_exr(tmp_path / "b2.exr", layer="ViewLayer")[1],
                                  front[1])
    with pytest.raises(ValueError, match="no layer 'Nope'"):
        vrr.read_exr(tmp_path / "b2.exr", layer="Nope")


def test_multipart_colour_and_depth_in_separate_parts(tmp_path, rng):
    rgb, depth = _random_layer(rng)
    def header():
        return {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}

    parts = [OpenEXR.Part(header(), {c: rgb[..., k].copy() for k, c in enumerate("RGB")},
                          name="colour"),
             OpenEXR.Part(header(), {"Z": depth}, name="depth")]
    OpenEXR.File(parts).write(str(tmp_path / "mp.exr"))
    rgb2, depth2 = vrr.read_exr(tmp_path / "mp.exr")
    np.testing.assert_array_equal(rgb2, rgb)
    np.testing.assert_array_equal(depth2, depth)


def _windowed(path, rng, data, display):
    (x0, y0), (x1, y1) = data
    shape = (y1 - y0 + 1, x1 - x0 + 1)
    grey = rng.uniform(0.1, 1.0, shape).astype(np.float32)
    _write_raw(path, {"R": grey, "G": grey, "B": grey, "Z": np.full(shape, 2.0, np.float32)}, {
        "dataWindow": (np.array([x0, y0], np.int32), np.array([x1, y1], np.int32)),
        "displayWindow": (np.array(display[0], np.int32), np.array(display[1], np.int32)),
    })
    return grey


@pytest.mark.parametrize("data", [((48, 36), (207, 155)), ((16, 16), (79, 63))])
def test_uncovered_frame_pixels_are_refused_or_filled(tmp_path, rng, data):
    display = ((0, 0), (63, 47)) if data[0][0] == 16 else ((0, 0), (255, 191))
    grey = _windowed(tmp_path / "w.exr", rng, data, display)
    with pytest.raises(ValueError, match="does not cover its display window"):
        vrr.read_exr(tmp_path / "w.exr")
    rgb, depth, window = vrr.read_exr(tmp_path / "w.exr", uncovered="fill", with_window=True)
    (x0, y0), (x1, y1) = data
    # the arrays cover display and data; the frame is the display window
    assert (window.width, window.height) == (display[1][0] + 1, display[1][1] + 1)
    assert (window.x, window.y) == (0, 0)
    np.testing.assert_array_equal(rgb[y0 : y1 + 1, x0 : x1 + 1, 1], grey)
    frame_rgb, frame_depth = window.crop(rgb), window.crop(depth)
    assert frame_rgb[0, 0].tolist() == [0.0, 0.0, 0.0] and frame_depth[0, 0] == np.inf
    covered = np.zeros(depth.shape, bool)
    covered[y0 : y1 + 1, x0 : x1 + 1] = True
    assert np.all(np.isinf(depth[~covered])) and np.all(depth[covered] == 2.0)


def test_integer_depth_needs_a_scale(tmp_path, rng):
    rgb, _ = _random_layer(rng)
    channels = {c: rgb[..., k].copy() for k, c in enumerate("RGB")}
    channels["Z"] = np.full(rgb.shape[:2], 2000, np.uint32)
    channels["Z"][0, 0] = 0
    _write_raw(tmp_path / "mm.exr", channels)
    with pytest.raises(ValueError, match="holds integers.*depth_scale="):
        vrr.read_exr(tmp_path / "mm.exr")
    depth = vrr.read_exr(tmp_path / "mm.exr", depth_scale=0.001)[1]
    assert depth[0, 0] == np.inf
    assert np.all(depth.ravel()[1:] == np.float32(2000 * np.float32(0.001)))


@pytest.mark.parametrize("name", ["distance.Y", "dd.y.T"])
def test_radial_distance_becomes_z_depth(tmp_path, name):
    """A wall at z = 2 m: radial distance 2 sqrt(1 + tx^2 + ty^2) reads back as z = 2."""
    height, width, pitch = 6, 8, 30.0  # coarse pitch: a 4° field, so the ray angles matter
    step = np.tan(np.radians(pitch / 60.0))
    tx = (np.arange(width) + 0.5 - width / 2) * step
    ty = (np.arange(height) + 0.5 - height / 2) * step
    radial = (2.0 * np.sqrt(1.0 + tx[None, :] ** 2 + ty[:, None] ** 2)).astype(np.float32)
    assert radial.max() > 2.001  # the conversion is not a no-op
    grey = np.ones((height, width), np.float32)
    _write_raw(tmp_path / "r.exr", {"Y": grey, name: radial}, {"vrr.pitch_arcmin": repr(pitch)})
    depth = vrr.read_exr(tmp_path / "r.exr")[1]
    np.testing.assert_allclose(depth, 2.0, rtol=RADIAL_TOL)
    # read as z-depth when told so; without a pitch the conversion is refused
    np.testing.assert_array_equal(vrr.read_exr(tmp_path / "r.exr", depth_kind="z")[1], radial)
    _write_raw(tmp_path / "r2.exr", {"Y": grey, name: radial})
    with pytest.raises(ValueError, match="radial distance.*pitch_arcmin="):
        vrr.read_exr(tmp_path / "r2.exr")
    np.testing.assert_allclose(vrr.read_exr(tmp_path / "r2.exr", pitch_arcmin=pitch)[1], 2.0,
                               rtol=RADIAL_TOL)


@pytest.mark.parametrize("cut", [10, 0.5, -7])
def test_truncated_files_give_one_clear_error(tmp_path, rng, capfd, cut):
    rgb, depth = _random_layer(rng, 32, 40)
    data = vrr.write_exr(tmp_path / "a.exr", rgb, depth).read_bytes()
    if isinstance(cut, int) and cut > 0:
        size = cut
    elif 0 < cut < 1:
        size = int(len(data) * cut)
    else:
        size = len(data) + cut
    (tmp_path / "cut.exr").write_bytes(data[:size])
    capfd.readouterr()
    with pytest.raises(ValueError, match=r"'.*cut\.exr': truncated or not a readable OpenEXR file"):
        vrr.read_exr(tmp_path / "cut.exr")
    out, err = capfd.readouterr()
    assert out == "" and err == ""  # OpenEXR's own chatter is in the message, not on the terminal


def test_size_is_refused_from_the_header_before_reading_pixels(tmp_path, rng, monkeypatch):
    rgb, depth = _random_layer(rng, 64, 64)
    data = vrr.write_exr(tmp_path / "a.exr", rgb, depth).read_bytes()
    # cut the pixel data off: a refusal that comes before any pixel is read still says "memory"
    (tmp_path / "head.exr").write_bytes(data[: len(data) // 3])
    monkeypatch.setenv("VRR_MEMORY_GB", str(64 * 64 * 4 * 4 / 2**30))  # less than the pixels
    with pytest.raises(vrr.memory.MemoryBudgetError, match=r"reading '.*head\.exr' \(64x64 px"):
        vrr.read_exr(tmp_path / "head.exr")


def test_outputs_format_follows_the_suffix(tmp_path, rng):
    rgb, depth = _random_layer(rng)
    with pytest.raises(ValueError, match=r"must end in \.exr"):
        vrr.write_exr(tmp_path / "x.png", rgb, depth)
    with pytest.raises(ValueError, match="is a folder"):
        vrr.write_exr(tmp_path, rgb, depth)
    assert list(tmp_path.iterdir()) == []
