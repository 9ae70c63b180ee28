"""``vrr render``: writes the EXR, resolves named focus targets, fails cleanly."""

from __future__ import annotations

import pytest

from vrr.cli import main
from vrr.io.exr import read_exr, read_exr_attributes, read_exr_targets
from vrr.resources import scenes_dir

SCENES = scenes_dir()




def test_render_writes_exr_with_params_overscan_and_targets(variant, tmp_path):
    out = tmp_path / "chart.exr"
    rc = main(["render", str(SCENES / "chart.xml"), "-o", str(out), "--width", "40", "--height",
               "30", "--spp", "2", "--overscan", "4", "--layers", "2", "-D", "distance_m=0.5",
               "--variant", variant])
    assert rc == 0
    rgb, depth, window = read_exr(out, with_window=True)
    assert rgb.shape == (38, 48, 3) and (window.width, window.height, window.x) == (40, 30, 4)
    assert read_exr_targets(out) == {"chart": pytest.approx(0.5)}
    attributes = read_exr_attributes(out)
    assert attributes["vrr.pitch_arcmin"] == "0.5" and attributes["vrr.sensor"] == "pinhole"


def test_focus_by_target_name_renders_through_the_eye(variant, tmp_path):
    out = tmp_path / "seen.exr"
    rc = main(["render", str(SCENES / "road.xml"), "-o", str(out), "--width", "32", "--height",
               "24", "--spp", "2", "--eye", "emmetrope", "--focus", "20/160"])
    assert rc == 0
    sensor = read_exr_attributes(out)["vrr.sensor"]
    assert sensor.startswith("vrr_eye") and "focus_distance_m=0.4512" in sensor


def test_errors_are_one_line_and_leave_no_file(variant, tmp_path, capsys):
    out = tmp_path / "x.exr"
    assert main(["render", str(SCENES / "chart.xml"), "-o", str(out), "-D", "nope=1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vrr: error:") and "nope" in err and err.count("\n") == 1
    assert main(["render", str(tmp_path / "missing.xml"), "-o", str(out)]) == 2
    assert main(["render", str(SCENES / "road.xml"), "-o", str(out), "--focus", "20/17"]) == 2
    assert main(["render", str(SCENES / "road.xml")]) == 2  # no -o
    assert list(tmp_path.iterdir()) == []


def test_targets_listing(variant, capsys):
    assert main(["render", str(SCENES / "road.xml"), "--targets"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split("\t")[0] for line in lines] == [
        "20/20", "20/40", "20/80", "20/160", "20/320", "20/640"]


def test_bundled_scene_by_name_from_another_folder(variant, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["render", "cubes", "-o", "c.exr", "--width", "32", "--height", "24",
                 "--spp", "2", "--variant", variant]) == 0
    assert read_exr_targets(tmp_path / "c.exr")["white"] == pytest.approx(0.1, rel=1e-4)
    assert main(["render", "--list"]) == 0
    listed = dict(line.split("\t") for line in capsys.readouterr().out.splitlines())
    assert set(listed) == {"chart", "cubes", "night-road", "road", "meshes"}
    assert listed["road"] == str(SCENES / "road.xml")


def test_output_must_be_an_exr_and_is_checked_before_rendering(variant, tmp_path, capsys):
    assert main(["render", "road", "-o", str(tmp_path / "x.png")]) == 2
    assert main(["render", "road", "-o", str(tmp_path / "missing" / "x.exr")]) == 2
    err = capsys.readouterr().err
    assert "-o must end in .exr, got" in err and "does not exist" in err
    assert list(tmp_path.iterdir()) == []
