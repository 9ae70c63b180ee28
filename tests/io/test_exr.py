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


@pytest.mark.parametrize("name", ["depth", "depth.V", "dd.y.T", "Z"])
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
    _write_raw(tmp_path / "nan.exr", {**{c: rgb[..., k].copy() for k, c in enumerate("RGB")}, "Z": bad})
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
