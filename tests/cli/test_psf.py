"""``vrr psf``: every preset makes its figure and its numbers; the numbers are physical."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from PIL import Image

import vrr
from vrr.cli import main
from vrr.resources import preset_names

#: The tests draw at 2′ pixels (PSFs a sixteenth of the area of 0.5′) to stay fast.
PITCH = "2"


def _centred(image, n):
    margin = (n - image.shape[0]) // 2
    return image, margin


def read_table(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(line for line in handle if not line.startswith("#")))


@pytest.mark.parametrize("name", preset_names())
def test_every_preset_draws_its_figure_and_writes_its_numbers(tmp_path, name):
    png, npy, table = tmp_path / f"{name}.png", tmp_path / f"{name}.npy", tmp_path / f"{name}.csv"
    for path in (png, npy, table):
        assert main(["psf", name, "--defocus", "0", "1", "--pitch", PITCH, "-o", str(path)]) == 0
        assert path.stat().st_size > 0
    with Image.open(png) as image:
        assert image.width > 1000 and image.height > 500
        # a drawn figure: many colours, not a blank canvas
        assert len(image.convert("RGB").getcolors(1 << 20)) > 500
    stack = np.load(npy)
    assert stack.ndim == 3 and stack.shape[0] == 2 and stack.shape[1] % 2 == 1
    assert np.array_equal(stack[0], np.pad(*_centred(vrr.psf(vrr.load_eye(name), pitch_arcmin=2.0),
                                                      stack.shape[1])))
    assert stack.dtype == np.float64
    assert np.allclose(stack.sum(axis=(1, 2)), 1.0) and stack.min() >= 0.0
    rows = read_table(table)
    strehl = [float(r["value"]) for r in rows if r["quantity"] == "strehl"]
    assert strehl and all(0.0 <= s <= 1.0 + 1e-12 for s in strehl)  # 1 + round-off
    mtf = [r for r in rows if r["quantity"] == "mtf" and float(r["defocus_dpt"]) == 0.0]
    assert float(mtf[0]["value"]) == pytest.approx(1.0)  # the MTF is 1 at zero frequency
    limit = {float(r["abscissa"]): float(r["value"]) for r in rows
             if r["quantity"] == "mtf_diffraction_limit"}
    for r in mtf:  # no eye beats its pupil's diffraction limit (a little round-off allowed)
        assert float(r["value"]) <= limit[float(r["abscissa"])] + 0.02


def test_focus_and_distance_give_the_eyes_own_defocus(tmp_path):
    out = tmp_path / "near.csv"
    assert main(["psf", "emmetrope", "--focus", "inf", "--distance", "0.5", "--pitch", PITCH,
                 "-o", str(out)]) == 0
    defocus = {float(r["defocus_dpt"]) for r in read_table(out) if r["quantity"] == "ee"}
    assert defocus == {vrr.load_eye("emmetrope").defocus_dpt(0.5, float("inf"))} == {2.0}


def test_the_strehl_ratio_of_the_aberration_free_eye_peaks_at_one_in_focus(tmp_path):
    out = tmp_path / "e.csv"
    assert main(["psf", "emmetrope", "--defocus", "0", "--pitch", PITCH, "--wavelength", "555",
                 "-o", str(out)]) == 0
    strehl = {float(r["defocus_dpt"]): float(r["value"]) for r in read_table(out)
              if r["quantity"] == "strehl"}
    assert strehl[0.0] == pytest.approx(1.0, abs=1e-9)
    assert max(strehl, key=strehl.get) == 0.0
    # Maréchal at small defocus: S ≈ exp(-(2π σ/λ)²), σ = |c20| = Δ R²/(4√3)
    sigma_um = 0.1 * 2.0**2 / (4 * np.sqrt(3))
    assert strehl[0.1] == pytest.approx(np.exp(-(2 * np.pi * sigma_um / 0.555) ** 2), rel=0.02)


@pytest.mark.parametrize("args, message", [
    (["psf", "emmetrope", "-o", "x.txt"], "-o must end in"),
    (["psf", "emmetrope", "--focus", "1", "-o", "x.png"], "--focus and --distance go together"),
    (["psf", "nobody", "-o", "x.png"], "nobody"),
    # 11 mm is no human pupil (9 mm is an emmetrope opened wider: allowed, issue 24)
    (["psf", "emmetrope", "--pupil", "11", "-o", "x.png"], "--pupil must be a human pupil"),
])
def test_bad_input_is_one_clear_line(tmp_path, monkeypatch, capsys, args, message):
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("vrr: error: ") and message in err
    assert not any(tmp_path.iterdir())
