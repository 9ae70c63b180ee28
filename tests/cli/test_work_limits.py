"""What no eye needs is refused before any work, naming the flag and the limit (issue 24: 10)."""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from tests.helpers import texture
from vrr.cli import main


@pytest.fixture
def no_render(monkeypatch):
    """Any call into Mitsuba fails the test: the refusals come first."""
    def refuse(*args, **kwargs):
        raise AssertionError("render_scene was called")

    monkeypatch.setattr("vrr.render.scene.render_scene", refuse)


@pytest.mark.parametrize(("argv", "message"), [
    (["--pitch", "1000"], "--pitch must be at most 10 arcmin"),
    (["--width", "100000"], "--width must be an integer in [1, 16384], got 100000"),
    (["--height", "20000"], "--height must be an integer in [1, 16384]"),
    (["--layers", "100"], "--layers must be an integer in [1, 8], got 100"),
])
def test_render_refuses_absurd_work_first(no_render, tmp_path, capsys, argv, message):
    out = tmp_path / "r.exr"
    assert main(["render", "cubes", *argv, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and not out.exists()


@pytest.mark.parametrize(("argv", "message"), [
    (["--pitch", "1000"], "--pitch must be at most 10 arcmin"),
    (["--fov", "170"], "the pitch of --fov 170 over 16 px must be at most 10 arcmin"),
])
def test_simulate_refuses_a_pitch_no_eye_resolves(tmp_path, rng, capsys, argv, message):
    path = vrr.write_exr(tmp_path / "s.exr", texture(rng, (12, 16)),
                         np.full((12, 16), 2.0, np.float32))
    assert main(["simulate", str(path), "--eye", "emmetrope", "--focus", "2", *argv,
                 "-o", str(tmp_path / "o.png")]) == 2
    assert message in capsys.readouterr().err


def test_psf_refuses_a_50_mm_pupil_and_a_1000_arcmin_pixel(tmp_path, capsys):
    assert main(["psf", "emmetrope", "--pupil", "50", "-o", str(tmp_path / "p.png")]) == 2
    assert "--pupil must be a human pupil diameter in [1, 10] mm" in capsys.readouterr().err
    assert main(["psf", "emmetrope", "--pitch", "1000", "-o", str(tmp_path / "p.png")]) == 2
    assert "--pitch must be at most 10 arcmin" in capsys.readouterr().err


def test_the_python_simulation_refuses_the_pitch_too(rng):
    with pytest.raises(ValueError, match="pitch_arcmin must be at most 10 arcmin"):
        vrr.simulate(texture(rng, (8, 8)), np.ones((8, 8)), vrr.load_eye("emmetrope"),
                     focus_distance_m=1.0, pitch_arcmin=1000.0)
