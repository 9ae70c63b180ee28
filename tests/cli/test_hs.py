"""``vrr hs fit`` / ``vrr hs synth`` and slope CSV files."""

from __future__ import annotations

import numpy as np
import pytest

from vrr.cli import main
from vrr.optics.eyefile import load_eye
from vrr.optics.eyefile import read_eye_file
from vrr.shack_hartmann import (
    fit_slopes,
    lenslet_grid,
    lenslet_slopes,
    read_slopes_csv,
    write_slopes_csv,
)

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
    np.testing.assert_allclose(fitted.coefficients_um[1:], truth.coefficients_um[1:], atol=CSV_TOL_UM)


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


class TestSlopeCsv:
    def test_header_in_any_order_with_weights(self, tmp_path, rng):
        x, y = lenslet_grid(6.0, 0.4)
        truth = load_eye(PRESET).wavefront
        sx, sy = lenslet_slopes(truth, x, y, lenslet_pitch_mm=0.4)
        weights = rng.uniform(0.5, 2.0, x.size)
        lines = ["# measured on a test bench", "weight,slope_y,slope_x,y_mm,x_mm,comment"]
        lines += [f"{w!r},{b!r},{a!r},{v!r},{u!r},ok" for u, v, a, b, w in zip(
            x.tolist(), y.tolist(), sx.tolist(), sy.tolist(), weights.tolist()
        )]
        path = tmp_path / "s.csv"
        path.write_text("\n".join(lines) + "\n")
        rx, ry, rsx, rsy, rw = read_slopes_csv(path)
        np.testing.assert_array_equal(rx, x)
        np.testing.assert_array_equal(rsy, sy)
        np.testing.assert_array_equal(rw, weights)
        fitted = fit_slopes(rx, ry, rsx, rsy, weights=rw, pupil_diameter_mm=6.0, lenslet_pitch_mm=0.4)
        np.testing.assert_allclose(fitted.coefficients_um[1:], truth.coefficients_um[1:], atol=CSV_TOL_UM)

    def test_no_header(self, tmp_path):
        path = tmp_path / "s.csv"
        path.write_text("0.0,0.0,1e-4,-2e-4\n0.4,0.0,0,0\n")
        _x, _y, sx, sy, w = read_slopes_csv(path)
        assert w is None and sx.tolist() == [1e-4, 0.0] and sy[0] == -2e-4

    @pytest.mark.parametrize(
        "text, message",
        [
            ("x_mm,y_mm,slope_x\n0,0,0\n", "lacks column"),
            ("x_mm,y_mm,slope_x,slope_y\n0,0,abc,0\n", r"line 2: slope_x must be a number, got 'abc'"),
            ("0,0,0\n", "line 1: expected 4 columns"),
            ("0,0,nan,0\n", "line 1: slope_x must be finite"),
            ("# only a comment\n", "no slope rows"),
        ],
    )
    def test_malformed(self, tmp_path, text, message):
        path = tmp_path / "s.csv"
        path.write_text(text)
        with pytest.raises(ValueError, match=message):
            read_slopes_csv(path)
