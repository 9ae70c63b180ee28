"""Eye: viewing pupil, ideal vs natural focusing, chromatic shift, Stiles-Crawford."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vrr
from vrr import Eye, Wavefront
from vrr.optics.wavefront import defocus_to_c20_um

INF = math.inf


def myope(age=25.0):
    return Eye(Wavefront.from_prescription(-2.0, pupil_diameter_mm=5.0), focusing="natural",
               age_years=age)


def test_viewing_pupil_defaults_to_measured_and_may_only_shrink():
    w = Wavefront({4: 0.3, 12: 0.1}, 6.0)
    assert Eye(w).pupil_diameter_mm == 6.0
    small = Eye(w, pupil_diameter_mm=4.0)
    assert small.viewing_wavefront == w.rescaled(4.0)
    with pytest.raises(ValueError, match="pupil_diameter_mm.*larger"):
        Eye(w, pupil_diameter_mm=7.0)


@pytest.mark.parametrize("kwargs, field", [
    ({"focusing": "auto"}, "focusing"),
    ({"focusing": "natural"}, "age_years or accommodation_amplitude_dpt"),
    ({"age_years": -3}, "age_years"),
    ({"stiles_crawford_rho": -0.1}, "stiles_crawford_rho"),
    ({"chromatic": "yes"}, "chromatic"),
    ({"pupil_diameter_mm": 0.0}, "pupil_diameter_mm"),
])
def test_bad_parameters(kwargs, field):
    with pytest.raises(ValueError, match=field):
        Eye(Wavefront({}, 6.0), **kwargs)


def test_ideal_focusing_is_the_tuned_lens():
    w = Wavefront({3: 0.05, 4: 1.7, 7: 0.2, 12: 0.1}, 6.0)
    eye = Eye(w, focusing="ideal", chromatic=False)
    assert eye.defocus_dpt(0.5, 2.0) == pytest.approx(2.0 - 0.5)
    assert eye.defocus_dpt(INF, INF) == 0.0
    at = eye.wavefront_at(1.5)
    assert at.coefficient(2, 0) == pytest.approx(-1.5 * 9 / (4 * math.sqrt(3)))
    # the eye's own defocus is nulled; everything else kept
    assert eye.wavefront_at(0.0).coefficient(2, 0) == 0.0
    for n, m in [(2, -2), (3, -1), (4, 0)]:
        assert at.coefficient(n, m) == w.coefficient(n, m)


def test_myope_sees_half_a_metre_sharp_without_accommodating():
    eye = myope()
    assert eye.refraction_dpt == pytest.approx(-2.0)
    assert eye.accommodation_dpt(0.5) == pytest.approx(0.0, abs=1e-12)
    assert eye.defocus_dpt(0.5, 0.5) == pytest.approx(0.0, abs=1e-12)
    assert eye.in_focus_distance_m(0.5) == pytest.approx(0.5)


def test_myope_cannot_focus_at_infinity():
    eye = myope()
    assert eye.accommodation_dpt(INF) == 0.0
    assert eye.in_focus_distance_m(INF) == pytest.approx(0.5)
    # an object at infinity is 2 D "farther" than the plane in focus
    assert eye.defocus_dpt(INF, INF) == pytest.approx(-2.0)
    # and its wavefront is the measured one (myopic defocus back in place)
    assert eye.wavefront_at(eye.defocus_dpt(INF, INF)).coefficient(2, 0) == pytest.approx(
        eye.wavefront.coefficient(2, 0))


def test_myope_accommodates_for_near():
    eye = myope()
    assert eye.accommodation_dpt(0.25) == pytest.approx(2.0)
    assert eye.defocus_dpt(0.25, 0.25) == pytest.approx(0.0, abs=1e-12)


def test_sixty_year_old_cannot_focus_at_25_cm():
    eye = Eye(Wavefront({}, 4.0), focusing="natural", age_years=60)
    assert eye.amplitude_dpt == pytest.approx(18.5 - 0.3 * 60)  # 0.5 D (Hofstetter)
    assert eye.accommodation_dpt(0.25) == pytest.approx(0.5)
    assert eye.defocus_dpt(0.25, 0.25) == pytest.approx(4.0 - 0.5)
    assert eye.in_focus_distance_m(0.25) == pytest.approx(2.0)
    # a 20-year-old (12.5 D) can
    young = Eye(Wavefront({}, 4.0), focusing="natural", age_years=20)
    assert young.defocus_dpt(0.25, 0.25) == pytest.approx(0.0, abs=1e-12)


def test_given_amplitude_overrides_age():
    eye = Eye(Wavefront({}, 4.0), focusing="natural", age_years=60, accommodation_amplitude_dpt=3.0)
    assert eye.accommodation_dpt(0.25) == 3.0


def test_hyperope_uses_accommodation_for_distance():
    eye = Eye(Wavefront.from_prescription(+1.5, pupil_diameter_mm=4.0), focusing="natural",
              age_years=60)
    # 0.5 D of amplitude cannot cover +1.5 D at infinity: 1 D residual, relatively hyperopic
    assert eye.defocus_dpt(INF, INF) == pytest.approx(1.0)


def test_chromatic_eye_is_myopic_in_the_blue():
    eye = Eye(Wavefront({12: 0.1}, 6.0, wavelength_nm=550.0))
    # Thibos et al. 1992: about 0.80 D more myopic at 450 nm than at 550 nm
    assert eye.chromatic_defocus_dpt(450.0) == pytest.approx(-0.80, abs=0.01)
    assert eye.chromatic_defocus_dpt(650.0) == pytest.approx(+0.43, abs=0.01)
    blue = eye.wavefront_at(0.0, 450.0)
    assert blue.wavelength_nm == 450.0
    # myopic shift = positive c(2,0) = as if the object were 0.8 D farther than the focus
    assert blue.coefficient(2, 0) == pytest.approx(defocus_to_c20_um(-0.7994, 6.0), abs=1e-3)
    off = Eye(Wavefront({12: 0.1}, 6.0, wavelength_nm=550.0), chromatic=False)
    assert off.wavefront_at(0.0, 450.0).coefficient(2, 0) == 0.0


def test_chromatic_wavelength_range_checked():
    with pytest.raises(ValueError, match="wavelength_nm"):
        Eye(Wavefront({}, 6.0)).wavefront_at(0.0, 1200.0)


def test_stiles_crawford_amplitude():
    eye = Eye(Wavefront({}, 6.0), stiles_crawford_rho=0.05)
    amplitude = eye.pupil_amplitude(np.array([0.0, 2.0, 3.0, 3.1]), np.zeros(4))
    assert amplitude == pytest.approx(
        [1.0, math.sqrt(10 ** (-0.05 * 4)), math.sqrt(10 ** (-0.05 * 9)), 0.0])


@pytest.mark.parametrize("distance", [0.0, -1.0, math.nan, "far"])
def test_bad_distances(distance):
    eye = Eye(Wavefront({}, 6.0))
    with pytest.raises(ValueError, match="object_distance_m"):
        eye.defocus_dpt(distance, 1.0)
    with pytest.raises(ValueError, match="focus_distance_m"):
        eye.defocus_dpt(1.0, distance)


def test_presets_load_and_model_what_they_say(repo_root):
    names = vrr.optics.preset_names()
    assert set(names) >= {"emmetrope", "myope-2d", "astigmatic", "lasik-night", "keratoconus",
                          "typical-6mm", "presbyope-60"}
    astig = vrr.load_eye("astigmatic").wavefront
    m_dpt, j0, j45 = astig.power_vector()
    assert j0 == pytest.approx(1.0) and j45 == pytest.approx(0.0)  # with the rule
    assert astig.to_prescription() == pytest.approx((0.0, -2.0, 180.0))
    kc = vrr.load_eye("keratoconus").wavefront
    higher = {(n, m): abs(c) for j, n, m, c in kc.modes() if n >= 3}
    assert max(higher, key=higher.get) == (3, -1)
    night = vrr.load_eye("lasik-night")
    assert night.pupil_diameter_mm == 7.0
    assert (night.viewing_wavefront.rescaled(4.5).higher_order_rms_um
            < 0.1 * night.viewing_wavefront.higher_order_rms_um)
    presbyope = vrr.load_eye("presbyope-60")
    assert presbyope.focusing == "natural" and presbyope.amplitude_dpt == pytest.approx(0.5)
    assert vrr.load_eye("myope-2d").in_focus_distance_m(INF) == pytest.approx(0.5, rel=0.05)


def test_typical_eye_is_the_population_mean(repo_root):
    data = repo_root.parent / "shared" / "data" / "thibos2002_6mm.csv"
    if not data.exists():
        pytest.skip("shared/data not beside the checkout")
    rows = [line.split(",") for line in data.read_text().splitlines() if line and line[0].isdigit()]
    w = vrr.load_eye("typical-6mm").wavefront
    assert w.pupil_diameter_mm == 6.0
    for _, n, m, mean, _ in rows:
        assert w.coefficient(int(n), int(m)) == pytest.approx(float(mean), abs=1e-12)
