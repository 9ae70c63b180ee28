"""``vrr render --line-of-sight`` and ``vrr simulate`` taking the recorded view shift back out."""

from __future__ import annotations

import numpy as np
import pytest

from vrr.cli import main
from vrr.io.exr import (
    VIEW_SHIFT_ATTRIBUTE,
    parse_view_shift,
    read_exr,
    read_exr_attributes,
    write_exr,
)
from vrr.optics.eyefile import load_eye
from vrr.optics.line_of_sight import line_of_sight_arcmin
from vrr.resources import scenes_dir

CHART = str(scenes_dir() / "chart.xml")


def test_render_records_the_eyes_line_of_sight(variant, tmp_path, capsys):
    out = tmp_path / "along.exr"
    assert main(["render", CHART, "-o", str(out), "--width", "32", "--height", "24", "--spp",
                 "2", "--overscan", "4", "--eye", "lasik-night", "--pupil", "3.8",
                 "--line-of-sight", "--variant", variant]) == 0
    err = capsys.readouterr().err
    expected = line_of_sight_arcmin(load_eye("lasik-night", pupil_diameter_mm=3.8))
    assert expected[1] > 0.2  # its coma, given over 7 mm, moves the image down
    attributes = read_exr_attributes(out)
    assert parse_view_shift(attributes[VIEW_SHIFT_ATTRIBUTE]) == pytest.approx(expected)
    assert attributes["vrr.sensor"] == "pinhole" and "line of sight of lasik-night" in err


@pytest.mark.parametrize("extra, message", [
    ([], "needs --eye"),
    (["--eye", "lasik-night", "--focus", "1"], "pinhole render"),
    (["--eye", "lasik-night", "--no-chromatic"], "--eye and --pupil only"),
])
def test_render_refuses_a_line_of_sight_it_cannot_honour(variant, tmp_path, capsys, extra,
                                                         message):
    out = tmp_path / "x.exr"
    assert main(["render", CHART, "-o", str(out), "--spp", "1", "--line-of-sight",
                 *extra]) == 2
    assert message in capsys.readouterr().err and not out.exists()


def test_simulate_moves_the_psfs_back_by_the_recorded_shift(tmp_path, capsys, rng):
    # one frame written twice, once saying it was rendered 1' to the right: the simulated
    # frames differ by the 2 px the PSFs are moved back
    rgb = rng.random((40, 48, 3)).astype(np.float32)
    depth = np.full((40, 48), 1.0, dtype=np.float32)
    frames = []
    for name, extra in (("plain", {}), ("moved", {VIEW_SHIFT_ATTRIBUTE: "1.0,0.0"})):
        source = tmp_path / f"{name}.exr"
        write_exr(source, rgb, depth, attributes={"vrr.pitch_arcmin": "0.5", **extra})
        out = tmp_path / f"{name}-seen.exr"
        assert main(["simulate", str(source), "--eye", "emmetrope", "--pupil", "2",
                     "--focus", "1", "-o", str(out)]) == 0
        frames.append(read_exr(out)[0])
    assert "shifted +1.000' right" in capsys.readouterr().err
    plain, moved = frames
    inner = (slice(6, -6), slice(6, -6))
    # (the wave PSF's sampling of the steeper phase: 1e-4 of a 0.5 mean, tests/optics/
    # test_line_of_sight.py)
    assert np.abs(moved - np.roll(plain, -2, axis=1))[inner].max() < 1e-3
    assert np.abs(moved - np.roll(plain, 2, axis=1))[inner].max() > 0.1


def test_simulate_refuses_a_malformed_view_shift(tmp_path, capsys):
    source = tmp_path / "bad.exr"
    write_exr(source, np.zeros((8, 8, 3), np.float32), np.ones((8, 8), np.float32),
              attributes={"vrr.pitch_arcmin": "0.5", VIEW_SHIFT_ATTRIBUTE: "1.0"})
    assert main(["simulate", str(source), "--eye", "emmetrope", "--focus", "1", "-o",
                 str(tmp_path / "out.exr")]) == 2
    assert VIEW_SHIFT_ATTRIBUTE in capsys.readouterr().err
    assert not (tmp_path / "out.exr").exists()


def test_sweeps_and_the_viewer_read_the_recorded_shift(tmp_path):
    from vrr.sweeps.frame import read_scene
    from vrr.viewer.source import load_source

    source = tmp_path / "along.exr"
    write_exr(source, np.zeros((24, 32, 3), np.float32), np.ones((24, 32), np.float32),
              attributes={"vrr.pitch_arcmin": "0.5", VIEW_SHIFT_ATTRIBUTE: "0.25,-0.5"})
    assert read_scene(source).view_shift_arcmin == (0.25, -0.5)
    assert load_source(str(source), say=lambda _: None).view_shift_arcmin == (0.25, -0.5)
