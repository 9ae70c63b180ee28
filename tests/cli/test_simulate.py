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
    def test_errors_are_one_line_and_leave_no_file(self, scene_exr, tmp_path, capsys, argv, message):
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

