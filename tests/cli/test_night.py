"""``vrr simulate`` on an EXR in cd/m^2: --pupil auto (Watson & Yellott) and the night tone."""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from vrr.cli import main
from vrr.optics.pupil_size import unified_pupil_mm


@pytest.fixture
def night_exr(tmp_path):
    rgb = np.full((41, 61, 3), 0.01, np.float32)
    rgb[20, 30] = 1e4
    depth = np.full((41, 61), 50.0, np.float32)
    path = tmp_path / "n.exr"
    vrr.write_exr(path, rgb, depth, attributes={"vrr.pitch_arcmin": "2.0", "vrr.units": "cd/m^2"})
    plain = tmp_path / "p.exr"
    vrr.write_exr(plain, rgb, depth, attributes={"vrr.pitch_arcmin": "2.0"})
    eye = tmp_path / "old.toml"
    eye.write_text('[wavefront]\npupil_diameter_mm = 8\n[eye]\nage_years = 70\n', "utf-8")
    return path, plain, eye, rgb


def test_pupil_auto_is_watson_yellott_for_the_frame(night_exr, tmp_path, capsys):
    path, _, eye, rgb = night_exr
    assert main(["simulate", str(path), "--eye", str(eye), "--pupil", "auto", "--focus", "inf",
                 "-o", str(tmp_path / "o.png")]) == 0
    err = capsys.readouterr().err
    mean = float((rgb @ np.array([0.2126, 0.7152, 0.0722], np.float32)).mean())
    want = unified_pupil_mm(mean, 41 * 61 * (2.0 / 60.0) ** 2, 70)
    assert f"--pupil auto: {want:.2f} mm" in err
    assert "tone photographic" in err and "adapting luminance 1 cd/m^2" in err


def test_pupil_auto_needs_physical_units(night_exr, tmp_path, capsys):
    _, plain, eye, _ = night_exr
    assert main(["simulate", str(plain), "--eye", str(eye), "--pupil", "auto", "--focus", "inf",
                 "-o", str(tmp_path / "o.png")]) == 2
    assert "--pupil auto needs the adapting luminance" in capsys.readouterr().err
    assert not (tmp_path / "o.png").exists()
    with pytest.raises(SystemExit) as stop:
        main(["simulate", str(plain), "--eye", str(eye), "--pupil", "big", "--focus", "inf",
              "-o", str(tmp_path / "o.png")])
    assert stop.value.code == 2


def test_a_stated_adapting_luminance_sets_the_pupil_of_any_exr(night_exr, tmp_path, capsys):
    _, plain, eye, _ = night_exr
    assert main(["simulate", str(plain), "--eye", str(eye), "--pupil", "auto", "--adapting",
                 "0.5", "--focus", "inf", "-o", str(tmp_path / "o.exr")]) == 0
    want = unified_pupil_mm(0.5, 41 * 61 * (2.0 / 60.0) ** 2, 70)
    assert f"--pupil auto: {want:.2f} mm (Watson & Yellott 2012: stated luminance 0.5 " in \
        capsys.readouterr().err


def test_render_pupil_auto_through_the_eye_takes_a_preview_of_a_scene_in_cd_m2(
        variant, tmp_path, capsys):
    from vrr.cli.render import PREVIEW_COARSER, PREVIEW_SPP
    from vrr.io.exr import read_exr_attributes
    from vrr.optics.pupil_size import adapted_pupil, luminance_cd_m2

    out = tmp_path / "seen.exr"
    size = ["--width", "32", "--height", "16", "--pitch", "8"]
    assert main(["render", "night-road", "-o", str(out), *size, "--spp", "2", "--focus", "inf",
                 "--eye", "cataract-advanced", "--pupil", "auto"]) == 0
    err = capsys.readouterr().err
    # the same preview, rendered again (same seed): its mean sets the pupil
    preview = vrr.render_scene("night-road", None, width=32 // PREVIEW_COARSER,
                               height=16 // PREVIEW_COARSER, pitch_arcmin=8.0 * PREVIEW_COARSER,
                               spp=PREVIEW_SPP, overscan_px=0, progress=False).rgb
    field = 32 * 16 * (8.0 / 60.0) ** 2
    want = adapted_pupil(vrr.load_eye("cataract-advanced"),
                         float(luminance_cd_m2(preview).mean()), field, source="mean",
                         warn=False)
    assert f"--pupil auto: {want.describe()} (a pinhole preview)" in err
    assert f"pupil_diameter_mm={round(want.pupil_diameter_mm, 3):g}" in \
        read_exr_attributes(out)["vrr.sensor"]


def test_render_pupil_auto_needs_the_adapting_luminance(variant, tmp_path, capsys):
    out = tmp_path / "x.exr"
    common = ["render", "road", "-o", str(out), "--width", "16", "--height", "8", "--spp", "1",
              "--focus", "inf"]
    assert main([*common, "--pupil", "auto"]) == 2
    assert "--pupil auto needs the adapting luminance: scene 'road' is not in cd/m^2" in \
        capsys.readouterr().err
    assert main([*common, "--pupil", "3", "--adapting", "1"]) == 2
    assert "--adapting sets --pupil auto's adapting luminance" in capsys.readouterr().err
    assert not out.exists()
