"""Watson & Yellott (2012) unified pupil formula: its anchors, limits and the age effect."""

from __future__ import annotations

import pytest

from vrr.optics.pupil_size import REFERENCE_AGE_YEARS, luminance_cd_m2, unified_pupil_mm


def test_stanley_davies_anchors_at_the_reference_age():
    # F -> 0: 7.75 mm; F = 846 * 2^(1/0.41) makes (F/846)^0.41 = 2: 7.75 - 5.75/2
    assert unified_pupil_mm(0.0, 1.0) == pytest.approx(7.75)
    half = 846.0 * 2.0 ** (1.0 / 0.41)
    assert unified_pupil_mm(half, 1.0) == pytest.approx(7.75 - 5.75 / 2.0)
    assert unified_pupil_mm(half / 10.0, 10.0) == pytest.approx(7.75 - 5.75 / 2.0)  # F = L a
    assert unified_pupil_mm(1e16, 1.0) == pytest.approx(2.0, abs=1e-3)


def test_one_eye_needs_ten_times_the_flux():
    assert unified_pupil_mm(10.0, 100.0, eyes=1) == pytest.approx(unified_pupil_mm(1.0, 100.0))


def test_older_eyes_have_smaller_pupils_in_the_dark_and_the_effect_fades_in_daylight():
    dark = [unified_pupil_mm(0.01, 1000.0, age) for age in (20, 40, 60, 80)]
    assert dark == sorted(dark, reverse=True)
    assert unified_pupil_mm(0.01, 1000.0, REFERENCE_AGE_YEARS) == unified_pupil_mm(0.01, 1000.0)
    # Watson & Yellott: about 0.05 mm per year at low luminance, under 0.01 in bright light
    assert (dark[0] - dark[-1]) / 60.0 == pytest.approx(0.05, abs=0.02)
    bright = unified_pupil_mm(1e4, 1000.0, 20) - unified_pupil_mm(1e4, 1000.0, 80)
    assert abs(bright) < 0.25 * (dark[0] - dark[-1])


def test_pupil_shrinks_with_luminance():
    sizes = [unified_pupil_mm(luminance, 500.0, 50) for luminance in (1e-3, 1e-1, 10, 1e3)]
    assert sizes == sorted(sizes, reverse=True)


@pytest.mark.parametrize("kwargs,match", [
    (dict(luminance_cd_m2=-1.0, field_deg2=1.0), "luminance_cd_m2"),
    (dict(luminance_cd_m2=1.0, field_deg2=0.0), "field_deg2"),
    (dict(luminance_cd_m2=1.0, field_deg2=1.0, eyes=3), "eyes must be 1 or 2"),
    (dict(luminance_cd_m2=1.0, field_deg2=1.0, age_years=-5), "age_years"),
])
def test_bad_input_is_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        unified_pupil_mm(**kwargs)


def test_luminance_weights_sum_to_one():
    assert float(luminance_cd_m2([2.0, 2.0, 2.0])) == pytest.approx(2.0)
