"""Slope CSV files: header in any order, weights, no header, and clear errors per line."""

from __future__ import annotations

import numpy as np
import pytest

from vrr.optics.eyefile import load_eye
from vrr.shack_hartmann import fit_slopes, lenslet_grid, lenslet_slopes, read_slopes_csv

PRESET = "typical-6mm"  # a 6th-order eye over a 6 mm pupil
#: Slopes are written with repr (17 digits), so only the solve's round-off remains (cond ~ 2).
CSV_TOL_UM = 1e-9


class TestSlopeCsv:
    def test_header_in_any_order_with_weights(self, tmp_path, rng):
        x, y = lenslet_grid(6.0, 0.4)
        truth = load_eye(PRESET).wavefront
        sx, sy = lenslet_slopes(truth, x, y, lenslet_pitch_mm=0.4)
        weights = rng.uniform(0.5, 2.0, x.size)
        lines = ["# measured on a test bench", "weight,slope_y,slope_x,y_mm,x_mm,comment"]
        lines += [f"{w!r},{b!r},{a!r},{v!r},{u!r},ok" for u, v, a, b, w in zip(
            x.tolist(), y.tolist(), sx.tolist(), sy.tolist(), weights.tolist(), strict=True
        )]
        path = tmp_path / "s.csv"
        path.write_text("\n".join(lines) + "\n")
        rx, ry, rsx, rsy, rw = read_slopes_csv(path)
        np.testing.assert_array_equal(rx, x)
        np.testing.assert_array_equal(rsy, sy)
        np.testing.assert_array_equal(rw, weights)
        fitted = fit_slopes(rx, ry, rsx, rsy, weights=rw, pupil_diameter_mm=6.0,
                            lenslet_pitch_mm=0.4)
        np.testing.assert_allclose(fitted.coefficients_um[1:], truth.coefficients_um[1:],
                                   atol=CSV_TOL_UM)

    def test_no_header(self, tmp_path):
        path = tmp_path / "s.csv"
        path.write_text("0.0,0.0,1e-4,-2e-4\n0.4,0.0,0,0\n")
        _x, _y, sx, sy, w = read_slopes_csv(path)
        assert w is None and sx.tolist() == [1e-4, 0.0] and sy[0] == -2e-4

    @pytest.mark.parametrize(
        "text, message",
        [
            ("x_mm,y_mm,slope_x\n0,0,0\n", "lacks column"),
            ("x_mm,y_mm,slope_x,slope_y\n0,0,abc,0\n",
             r"line 2: slope_x must be a number, got 'abc'"),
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
