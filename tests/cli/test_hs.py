"""``vrr hs fit`` and ``vrr hs synth``: spot images and slope files to an eye file, one-line
errors."""

from __future__ import annotations

import numpy as np

from vrr.cli import main
from vrr.optics.eyefile import load_eye, read_eye_file
from vrr.shack_hartmann import lenslet_grid, write_slopes_csv

PRESET = "typical-6mm"  # a 6th-order eye over a 6 mm pupil
SENSOR_ARGS = ["--pitch", "0.4", "--focal", "24", "--pixel", "9", "--pupil", "6"]
#: Spot images written by `vrr hs synth` (noise 1 % of a spot peak, 16-bit PNG) fit to well
#: inside the issue's 0.01 µm RMS requirement for noisy images.
IMAGE_RMS_TOL_UM = 0.01
#: Slope CSV round trip: slopes are written with repr (17 digits), so only the solve's
#: round-off remains (cond ~ 2).
CSV_TOL_UM = 1e-9


def rms_error(a, b) -> float:
    return float(np.sqrt(np.sum((a.coefficients_um - b.coefficients_um)[1:] ** 2)))


def test_synth_then_fit_images(tmp_path, capsys):
    spots, ref, out = tmp_path / "spots.png", tmp_path / "ref.png", tmp_path / "eye.toml"
    assert main(["hs", "synth", PRESET, "-o", str(spots), "--reference-out", str(ref)]) == 0
    code = main(["hs", "fit", str(spots), "--reference", str(ref), *SENSOR_ARGS, "-o", str(out)])
    assert code == 0
    printed = capsys.readouterr().out
    assert "condition number" in printed and "lenslets used      145" in printed
    fitted = read_eye_file(out).wavefront
    truth = load_eye(PRESET).wavefront
    assert rms_error(fitted, truth) < IMAGE_RMS_TOL_UM
    assert fitted.pupil_diameter_mm == 6.0


def test_synth_then_fit_slope_csv(tmp_path):
    slopes, out = tmp_path / "slopes.csv", tmp_path / "eye.toml"
    assert main(["hs", "synth", PRESET, "-o", str(tmp_path / "s.png"),
                 "--slopes-out", str(slopes)]) == 0
    assert main(["hs", "fit", str(slopes), "--pitch", "0.4", "--pupil", "6", "-o", str(out)]) == 0
    fitted = read_eye_file(out).wavefront
    truth = load_eye(PRESET).wavefront
    np.testing.assert_allclose(fitted.coefficients_um[1:], truth.coefficients_um[1:],
                               atol=CSV_TOL_UM)


def test_refused_fit_is_one_line_and_writes_nothing(tmp_path, capsys):
    slopes, out = tmp_path / "slopes.csv", tmp_path / "eye.toml"
    x, y = lenslet_grid(6.0, 0.4)
    write_slopes_csv(slopes, x, y, 0 * x, 0 * y)
    code = main(["hs", "fit", str(slopes), "--pitch", "0.4", "--pupil", "6",
                 "--max-order", "14", "-o", str(out)])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("vrr: error: ") and "rank-deficient" in err and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slopes.csv"]


def test_image_needs_sensor_options(tmp_path, capsys):
    spots = tmp_path / "spots.png"
    assert main(["hs", "synth", PRESET, "-o", str(spots)]) == 0
    assert main(["hs", "fit", str(spots), "--pupil", "6", "-o", str(tmp_path / "e.toml")]) == 2
    assert "needs --reference, --pitch, --focal, --pixel" in capsys.readouterr().err
