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
    assert "--pupil auto needs an EXR whose colour is in cd/m^2" in capsys.readouterr().err
    assert not (tmp_path / "o.png").exists()
    with pytest.raises(SystemExit) as stop:
        main(["simulate", str(plain), "--eye", str(eye), "--pupil", "big", "--focus", "inf",
              "-o", str(tmp_path / "o.png")])
    assert stop.value.code == 2
