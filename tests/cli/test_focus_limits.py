"""A focus no eye reaches, or a defocus beyond human refraction, is refused before any work, in
the words of the flag given (issue 24: 5), not in the PSF engine's (size_px, memory)."""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from tests.helpers import texture
from vrr.cli import main


@pytest.fixture
def small_exr(tmp_path, rng):
    rgb = texture(rng, (12, 16))
    return vrr.write_exr(tmp_path / "s.exr", rgb, np.full((12, 16), 2.0, np.float32),
                         attributes={"vrr.pitch_arcmin": "0.5"})


@pytest.mark.parametrize("focus", ["1e-9", "0.001", "0.01", "0.049"])
def test_simulate_refuses_a_focus_nearer_than_any_eye_reaches(small_exr, tmp_path, capsys,
                                                              focus, monkeypatch):
    calls = []
    monkeypatch.setattr("vrr.layered.pipeline.psf_rgb_planes", lambda *a, **k: calls.append(a))
    out = tmp_path / "o.png"
    assert main(["simulate", str(small_exr), "--eye", "emmetrope", "--focus", focus,
                 "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vrr: error: --focus must be at least 0.05 m (20 D") and \
        err.count("\n") == 1
    assert "size_px" not in err and "memory" not in err and not out.exists() and not calls


def test_the_python_api_refuses_it_too(rng):
    eye = vrr.load_eye("emmetrope")
    with pytest.raises(ValueError, match=r"focus_distance_m must be at least 0.05 m"):
        vrr.simulate(texture(rng, (8, 8)), np.ones((8, 8)), eye, focus_distance_m=0.01)


@pytest.mark.parametrize(("argv", "message"), [
    (["--defocus", "1e9"], "--defocus: a defocus of +1e+09 D is beyond ±30 D"),
    (["--focus", "0.001", "--distance", "1"], "--focus must be at least 0.05 m"),
    (["--focus", "inf", "--distance", "0.01"], "--focus inf --distance 0.01: a defocus of +100 D"),
])
def test_psf_refuses_what_no_eye_shows(tmp_path, capsys, argv, message):
    out = tmp_path / "p.png"
    assert main(["psf", "emmetrope", *argv, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and "size_px" not in err and not out.exists()


def test_the_nearest_focus_is_taken(small_exr, tmp_path):
    # 0.05 m is 20 D: a child's accommodation; the 16 x 12 image simulates in moments
    assert main(["simulate", str(small_exr), "--eye", "emmetrope", "--pupil", "2",
                 "--focus", "0.05", "-o", str(tmp_path / "near.png")]) == 0
