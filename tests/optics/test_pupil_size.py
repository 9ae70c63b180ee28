"""Watson & Yellott (2012) unified pupil formula: its anchors, limits, the age effect, and the
``--pupil auto`` rule (the adapting luminance, the cap at the measured pupil)."""

from __future__ import annotations

import numpy as np
import pytest

from vrr.optics.pupil_size import (
    REFERENCE_AGE_YEARS,
    UNITS_CD_M2,
    adapted_pupil,
    adapting_luminance_cd_m2,
    luminance_cd_m2,
    unified_pupil_mm,
)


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


def _eye(pupil_mm: float, age: float | None):
    import vrr

    return vrr.Eye(vrr.Wavefront({}, pupil_mm), age_years=age)


def test_adapted_pupil_is_the_unified_one_for_the_eye_age_below_its_measured_pupil():
    chosen = adapted_pupil(_eye(8.0, 70), 0.5, 250.0)
    assert chosen.pupil_diameter_mm == chosen.unified_mm == unified_pupil_mm(0.5, 250.0, 70)
    assert "age 70" in chosen.describe() and "capped" not in chosen.describe()
    reference = adapted_pupil(_eye(8.0, None), 0.5, 250.0)
    assert reference.pupil_diameter_mm == unified_pupil_mm(0.5, 250.0)


def test_adapted_pupil_is_capped_at_the_measured_pupil_with_a_warning():
    eye = _eye(4.0, 25)
    assert unified_pupil_mm(0.01, 250.0, 25) > 4.0
    with pytest.warns(UserWarning, match="larger than the eye's measured 4 mm"):
        chosen = adapted_pupil(eye, 0.01, 250.0)
    assert chosen.pupil_diameter_mm == 4.0 and chosen.unified_mm > 4.0
    assert "capped at the measured 4 mm" in chosen.describe()


def test_adapting_luminance_stated_or_the_mean_of_a_frame_in_cd_m2():
    rgb = np.zeros((4, 5, 3))
    rgb[0, 0] = 20.0  # one lamp pixel of 20 cd/m^2 among 20
    assert adapting_luminance_cd_m2(rgb, units=UNITS_CD_M2) == (pytest.approx(1.0), "mean")
    assert adapting_luminance_cd_m2(rgb, units=None, stated_cd_m2=0.3) == (0.3, "stated")
    with pytest.raises(ValueError, match="--pupil auto needs the adapting luminance: x.exr is "
                                         "not in cd/m"):
        adapting_luminance_cd_m2(rgb, units=None, what="x.exr")
    with pytest.raises(ValueError, match="--adapting"):
        adapting_luminance_cd_m2(rgb, stated_cd_m2=-1.0)
