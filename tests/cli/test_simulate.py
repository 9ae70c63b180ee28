"""The ``vrr simulate`` command: EXR in, PNG or EXR out, one-line errors, no partial files."""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from vrr.cli import main
from vrr.io.png import read_png


@pytest.fixture
def scene_exr(tmp_path, rng):
    """A card (0.5 m) over a wall (1 m), two layers, a 4 px overscan and named targets."""
    from vrr.io import exr
    margin, h, w = 4, 24, 32
    wall = (0.2 + 0.6 * rng.random((h + 2 * margin, w + 2 * margin, 3))).astype(np.float32)
    card = np.zeros_like(wall) + np.float32([0.9, 0.1, 0.1])
    on_card = np.zeros(wall.shape[:2], bool)
    on_card[:, : (w + 2 * margin) // 2] = True
    front = np.where(on_card[..., None], card, wall)
    depth = np.where(on_card, 0.5, 1.0).astype(np.float32)
    behind = (np.where(on_card[..., None], wall, 0).astype(np.float32),
              np.where(on_card, 1.0, np.inf).astype(np.float32))
    path = tmp_path / "scene.exr"
    exr.write_exr(path, front, depth, layers=[behind], overscan_px=margin,
                  attributes={"vrr.targets": exr.format_targets({"card": 0.5, "wall": 1.0}),
                              "vrr.pitch_arcmin": "0.5"})
    return path, front, margin


class TestCommand:
    def test_png_and_exr_outputs(self, scene_exr, tmp_path, capsys):
        path, front, margin = scene_exr
        png = tmp_path / "out.png"
        assert main(["simulate", str(path), "--eye", "emmetrope", "--pupil", "1.5",
                     "--focus", "wall", "-o", str(png)]) == 0
        image = read_png(png)
        assert image.shape == (24, 32, 3)  # the frame, overscan cropped
        exr_out = tmp_path / "out.exr"
        assert main(["simulate", str(path), "--eye", "emmetrope", "--pupil", "1.5",
                     "--focus", "1.0", "--compositing", "sum", "--step", "auto",
                     "-o", str(exr_out)]) == 0
        import OpenEXR

        from vrr.io.exr import read_exr_attributes

        with OpenEXR.File(str(exr_out)) as handle:
            channels = handle.channels()
            linear = (channels["RGB"].pixels if "RGB" in channels
                      else np.stack([channels[c].pixels for c in "RGB"], -1))
        assert linear.shape == (24, 32, 3) and linear.dtype == np.float32
        assert read_exr_attributes(exr_out)["vrr.compositing"] == "sum"
        # it reads back with vrr.read_exr: the simulated colour and the input's frame depth
        again_rgb, again_depth = vrr.read_exr(exr_out)
        np.testing.assert_array_equal(again_rgb, linear)
        _, source_depth, window = vrr.read_exr(path, with_window=True)
        np.testing.assert_array_equal(again_depth, window.crop(source_depth))
        # the wall (right half, focused) keeps its texture; PNG and EXR agree there
        wall = (slice(4, 20), slice(22, 30))
        np.testing.assert_allclose(image[wall], np.clip(linear[wall], 0, 1), atol=0.03)
        assert "wrote" in capsys.readouterr().err

    @pytest.mark.parametrize("argv, message", [
        (["--focus", "nowhere"], "target name"),
        (["--focus", "-1"], "--focus"),
        (["--focus", "1", "--eye", "no-such-eye"], "no-such-eye"),
        (["--focus", "1", "--step", "0"], "--step must be"),
        (["--focus", "1", "--step", "1e-6"], "more than the 1002 vrr allows"),
    ])
    def test_errors_are_one_line_and_leave_no_file(
        self, scene_exr, tmp_path, capsys, argv, message
    ):
        path, _, _ = scene_exr
        out = tmp_path / "bad.png"
        # a repeated --eye overrides the first (argparse keeps the last)
        args = ["simulate", str(path), "--eye", "emmetrope", *argv, "-o", str(out)]
        assert main(args) == 2
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err
        assert not out.exists()

    def test_output_suffix_and_folder_checked_first(self, scene_exr, tmp_path, capsys):
        path, _, _ = scene_exr
        assert main(["simulate", str(path), "--eye", "emmetrope", "--focus", "1",
                     "-o", str(tmp_path / "x.jpg")]) == 2
        assert main(["simulate", str(path), "--eye", "emmetrope", "--focus", "1",
                     "-o", str(tmp_path / "missing" / "x.png")]) == 2
        assert "does not exist" in capsys.readouterr().err

    def test_memory_guard_is_one_line(self, scene_exr, tmp_path, capsys, monkeypatch):
        monkeypatch.setattr(vrr.memory, "available_bytes", lambda: 1 << 20)
        path, _, _ = scene_exr
        out = tmp_path / "big.png"
        assert main(["simulate", str(path), "--eye", "emmetrope", "--pupil", "1.5",
                     "--focus", "wall", "-o", str(out)]) == 2
        err = capsys.readouterr().err
        assert "GiB" in err and "Traceback" not in err and not out.exists()

    def test_no_layers_fills_instead(self, scene_exr, tmp_path):
        path, _, _ = scene_exr
        outs = []
        for extra in ([], ["--no-layers"]):
            out = tmp_path / f"o{len(extra)}.exr"
            assert main(["simulate", str(path), "--eye", "emmetrope", "--pupil", "3",
                         "--focus", "wall", *extra, "-o", str(out)]) == 0
            import OpenEXR

            with OpenEXR.File(str(out)) as handle:
                channels = handle.channels()
                outs.append(channels["RGB"].pixels if "RGB" in channels
                            else np.stack([channels[c].pixels for c in "RGB"], -1))
        # the card's blurred edge reveals the wall behind it only when the layer is used
        assert np.abs(outs[0] - outs[1]).max() > 1e-3



# --------------------------------------------------------------------------- other renderers
def _blender_exr(path, rgb, depth_m, layers=("ViewLayer",)):
    """Write an EXR the way Blender/Cycles writes a multilayer file: per view layer half
    ``Combined.R/G/B/A`` and float ``Depth.Z`` (z-depth, metres; ~1e10 for the sky), ZIP,
    no vrr attributes."""
    import OpenEXR

    channels = {}
    for layer in layers:
        for k, c in enumerate("RGB"):
            channels[f"{layer}.Combined.{c}"] = rgb[..., k].astype(np.float16)
        channels[f"{layer}.Combined.A"] = np.ones(depth_m.shape, np.float16)
        channels[f"{layer}.Depth.Z"] = np.where(np.isinf(depth_m), 1e10, depth_m).astype(np.float32)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, channels) as file:
        file.write(str(path))


class TestOtherRenderers:
    @pytest.fixture
    def frame(self, rng):
        """A card at 0.5 m over a wall at 1 m and sky: half-exact colours (k/256)."""
        h, w = 24, 32
        rgb = (rng.integers(16, 240, (h, w, 3)) / 256.0).astype(np.float32)
        depth = np.full((h, w), 1.0, np.float32)
        depth[:, : w // 2] = 0.5
        depth[:4] = np.inf
        return rgb, depth

    def test_blender_file_round_trip(self, frame, tmp_path, capsys):
        """vrr simulate on Blender's file = vrr simulate on vrr's own file of the same frame."""
        from vrr.io import exr
        from vrr.render.camera import fov_x_for_pitch_deg

        rgb, depth = frame
        fov = fov_x_for_pitch_deg(rgb.shape[1], 2.0)  # Blender's camera field for 2' pixels
        _blender_exr(tmp_path / "blender.exr", rgb, depth)
        exr.write_exr(tmp_path / "vrr.exr", rgb, depth, attributes={"vrr.pitch_arcmin": "2.0"})
        common = ["--eye", "myope-2d", "--pupil", "3", "--focus", "1"]
        assert main(["simulate", str(tmp_path / "blender.exr"), "--fov", repr(fov), *common,
                     "-o", str(tmp_path / "b.exr")]) == 0
        err = capsys.readouterr().err
        assert "layer 'ViewLayer'" in err and "ViewLayer.Depth.Z (z-depth)" in err
        assert "pitch 2 arcmin" in err
        assert main(["simulate", str(tmp_path / "vrr.exr"), *common,
                     "-o", str(tmp_path / "v.exr")]) == 0
        blender_seen, blender_depth = vrr.read_exr(tmp_path / "b.exr")
        vrr_seen, vrr_depth = vrr.read_exr(tmp_path / "v.exr")
        np.testing.assert_allclose(blender_seen, vrr_seen, rtol=1e-6, atol=1e-7)
        np.testing.assert_array_equal(blender_depth, vrr_depth)  # Blender's sky read as inf
        # the myope's blur did something: the simulation is not the input
        assert np.abs(vrr_seen - rgb).max() > 0.05

    def test_blender_file_needs_the_field_and_a_layer_choice(self, frame, tmp_path, capsys):
        rgb, depth = frame
        _blender_exr(tmp_path / "b.exr", rgb, depth)
        _blender_exr(tmp_path / "b2.exr", rgb, depth, layers=("ViewLayer", "Sky"))
        args = ["--eye", "emmetrope", "--focus", "1", "-o", str(tmp_path / "o.png")]
        assert main(["simulate", str(tmp_path / "b.exr"), *args]) == 2
        assert ("give --pitch ARCMIN or the camera's horizontal field --fov DEG"
                in capsys.readouterr().err)
        assert main(["simulate", str(tmp_path / "b2.exr"), "--pitch", "1", *args]) == 2
        assert "choose one with --layer NAME" in capsys.readouterr().err
        assert main(["simulate", str(tmp_path / "b2.exr"), "--pitch", "1", "--layer", "Sky",
                     *args]) == 0
        assert main(["simulate", str(tmp_path / "b2.exr"), "--pitch", "1",
                     "--depth-channel", "Sky.Depth.Z", *args]) == 0

    def test_integer_depth_and_uncovered_pixels_speak_in_flags(self, frame, tmp_path, capsys):
        import OpenEXR

        rgb, _ = frame
        base = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
                "vrr.pitch_arcmin": "1.0"}
        channels = {c: rgb[..., k].copy() for k, c in enumerate("RGB")}
        z_mm = np.full(rgb.shape[:2], 800, np.uint32)
        with OpenEXR.File(dict(base), {**channels, "Z": z_mm}) as f:
            f.write(str(tmp_path / "mm.exr"))
        header = {**base, "dataWindow": (np.array([8, 8], np.int32), np.array([39, 31], np.int32)),
                  "displayWindow": (np.array([0, 0], np.int32), np.array([31, 23], np.int32))}
        with OpenEXR.File(header, {**channels, "Z": np.ones(rgb.shape[:2], np.float32)}) as f:
            f.write(str(tmp_path / "shifted.exr"))
        args = ["--eye", "emmetrope", "--focus", "1", "-o", str(tmp_path / "o.png")]
        assert main(["simulate", str(tmp_path / "mm.exr"), *args]) == 2
        assert "give --depth-scale in metres per unit" in capsys.readouterr().err
        assert main(["simulate", str(tmp_path / "mm.exr"), "--depth-scale", "0.001", *args]) == 0
        assert main(["simulate", str(tmp_path / "shifted.exr"), *args]) == 2
        err = capsys.readouterr().err
        assert "does not cover its display window" in err and "--uncovered fill" in err
        assert main(["simulate", str(tmp_path / "shifted.exr"), "--uncovered", "fill", *args]) == 0
        assert read_png(tmp_path / "o.png").shape == (24, 32, 3)  # the display window

    def test_outputs_are_protected(self, scene_exr, tmp_path, capsys):
        path, _, _ = scene_exr
        before = path.read_bytes()
        common = ["--eye", "emmetrope", "--focus", "1"]
        assert main(["simulate", str(path), *common, "-o", str(path)]) == 2
        assert "is the input" in capsys.readouterr().err and path.read_bytes() == before
        assert main(["simulate", str(path), *common, "-o", str(tmp_path)]) == 2
        assert "is a folder" in capsys.readouterr().err
        assert main(["simulate", str(path), *common, "--exposure", "1", "-o",
                     str(tmp_path / "o.exr")]) == 2
        assert "--exposure applies to PNG output only" in capsys.readouterr().err
        assert not (tmp_path / "o.exr").exists()

    def test_tolerance_and_stiles_crawford_change_the_psfs(self, scene_exr, tmp_path):
        path, _, _ = scene_exr
        common = ["--eye", "myope-2d", "--pupil", "4", "--focus", "wall", "--method", "wave"]
        outs = {}
        for name, extra in [("plain", []), ("rho", ["--stiles-crawford", "0.2"]),
                            ("tol", ["--tolerance", "0.2"])]:
            out = tmp_path / f"{name}.exr"
            assert main(["simulate", str(path), *common, *extra, "-o", str(out)]) == 0
            outs[name] = vrr.read_exr(out)[0]
        # apodisation narrows the blur; a coarse tolerance truncates the PSFs
        assert np.abs(outs["rho"] - outs["plain"]).max() > 1e-3
        assert np.abs(outs["tol"] - outs["plain"]).max() > 1e-4
        assert main(["simulate", str(path), *common, "--tolerance", "-1", "-o",
                     str(tmp_path / "x.exr")]) == 2


def test_focus_at_infinity_is_said_as_infinity(scene_exr, tmp_path, capsys):
    # issue 24, 15: the last line said "focus inf m"
    path, _, _ = scene_exr
    assert main(["simulate", str(path), "--eye", "emmetrope", "--pupil", "1.5", "--focus", "inf",
                 "-o", str(tmp_path / "far.png")]) == 0
    err = capsys.readouterr().err
    assert "focus infinity" in err and "inf m" not in err
