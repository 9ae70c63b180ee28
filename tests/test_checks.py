"""The shared validators: what each accepts, what it refuses, and that messages name the field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vrr import checks


@pytest.mark.parametrize("value", [0.5, 2, np.float32(1.5), np.int64(3)])
def test_finite_accepts_numbers_and_returns_floats(value):
    result = checks.finite(value, "x")
    assert isinstance(result, float) and result == float(value)


@pytest.mark.parametrize("value, words", [
    ("0.5", "must be a number"), (True, "must be a number"), (None, "must be a number"),
    ([1.0], "must be a number"), (math.nan, "must be finite"), (-math.inf, "must be finite"),
])
def test_finite_refuses_strings_booleans_and_non_finite(value, words):
    with pytest.raises(ValueError, match=f"pupil_diameter_mm {words}, got"):
        checks.finite(value, "pupil_diameter_mm")


def test_positive_and_non_negative_bounds():
    assert checks.positive(1e-300, "x") == 1e-300
    assert checks.non_negative(0.0, "x") == 0.0
    for check, bad, words in ((checks.positive, 0.0, "> 0"), (checks.non_negative, -1e-9, ">= 0")):
        with pytest.raises(ValueError, match=f"x must be a finite number {words}"):
            check(bad, "x")
    assert checks.positive(math.inf, "d", allow_inf=True) == math.inf
    with pytest.raises(ValueError, match="inf allowed"):
        checks.positive(-math.inf, "d", allow_inf=True)
    with pytest.raises(ValueError, match="must be finite"):
        checks.positive(math.inf, "d")


def test_fraction():
    assert checks.fraction(0.0, "f") == 0.0
    for bad in (1.0, -0.1):
        with pytest.raises(ValueError, match=r"f must lie in \[0, 1\)"):
            checks.fraction(bad, "f")
    with pytest.raises(ValueError, match=r"\(0, 1\)"):
        checks.fraction(0.0, "f", closed_low=False)


@pytest.mark.parametrize("value", [3, np.int32(3)])
def test_integer_accepts_python_and_numpy_integers(value):
    assert checks.integer(value, "n", minimum=1, odd=True) == 3


@pytest.mark.parametrize("value, kwargs, words", [
    (True, {}, "an integer"), (2.0, {}, "an integer"), ("3", {}, "an integer"),
    (0, {"minimum": 1}, "an integer >= 1"), (9, {"maximum": 8}, "an integer <= 8"),
    (4, {"odd": True, "minimum": 1, "maximum": 9}, r"an odd integer in \[1, 9\]"),
])
def test_integer_refusals_name_the_allowed_values(value, kwargs, words):
    with pytest.raises(ValueError, match=f"size_px must be {words}, got"):
        checks.integer(value, "size_px", **kwargs)


def test_one_of_and_boolean():
    assert checks.one_of("sum", "compositing", ("occlusion", "sum")) == "sum"
    with pytest.raises(ValueError,
                       match="compositing must be one of 'occlusion', 'sum'; got 'over'"):
        checks.one_of("over", "compositing", ("occlusion", "sum"))
    assert checks.boolean(np.bool_(True), "chromatic") is True
    with pytest.raises(ValueError, match="chromatic must be True or False, got 1"):
        checks.boolean(1, "chromatic")


def test_parse_focus():
    targets = {"20/160": 0.4512, "card": 0.5}
    assert checks.parse_focus(" 20/160 ", targets) == 0.4512
    assert checks.parse_focus("Infinity", targets) == math.inf
    assert checks.parse_focus("2.5", {}) == 2.5
    with pytest.raises(ValueError,
                       match=r"--focus must be a distance .* \(20/160, card\); got 'wall'"):
        checks.parse_focus("wall", targets)
    for bad in ("0", "-1", "nan"):
        with pytest.raises(ValueError, match="must be > 0 metres"):
            checks.parse_focus(bad, targets)
