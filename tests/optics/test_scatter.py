"""The eye's glare spread function against the CIE 146:2002 General equation, written here again.

The reference below is typed from CIE 146:2002 (General Disability Glare equation,
0.1° <= theta <= 100°), independently of :mod:`vrr.optics.scatter`; integrals are checked by
scipy's adaptive quadrature, which shares nothing with the module's Gauss-Legendre sums.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import integrate

import vrr
from vrr.optics.scatter import METER_RING_DEG, GlareSpread

#: Relative agreement of two quadratures of a smooth integrand (both converge to ~1e-10).
QUAD_TOL = 1e-7
ANGLES_DEG = (0.1, 0.5, 1.0, 2.0, 4.0, 8.0, 12.0, 30.0, 100.0)


def cie_general(theta_deg: float, age: float, p: float) -> float:
    """CIE 146:2002 General equation, L_veil / E_glare in sr^-1 (theta in degrees)."""
    return (10.0 / theta_deg**3 + (5.0 / theta_deg**2 + 0.1 * p / theta_deg)
            * (1.0 + (age / 62.5) ** 4) + 0.0025 * p)


def ring_mean_s(gsf, ring=METER_RING_DEG) -> float:
    """Solid-angle mean of s = theta^2 GSF over the straylight meter's ring (small angles)."""
    top, _ = integrate.quad(lambda t: t**2 * gsf(t) * t, *ring, epsabs=0, epsrel=1e-12)
    return top / ((ring[1] ** 2 - ring[0] ** 2) / 2.0)


@pytest.mark.parametrize("age", [25.0, 45.0, 70.0, 85.0])
@pytest.mark.parametrize("p", [0.0, 0.5, 1.0])
def test_gsf_is_the_cie_general_equation(age, p):
    glare = GlareSpread.from_age(age, p)
    got = glare.deg_sr(np.array(ANGLES_DEG))
    want = [cie_general(t, age, p) for t in ANGLES_DEG]
    np.testing.assert_allclose(got, want, rtol=1e-12)


def test_gsf_is_zero_outside_its_domain_and_never_nan():
    glare = GlareSpread.from_age(30)
    values = glare.deg_sr(np.array([0.0, 0.05, 100.5, 180.0]))
    assert np.all(values == 0.0)


@pytest.mark.parametrize("age,p", [(25, 0.5), (70, 1.0), (0, 0.0)])
def test_scattered_fraction_is_the_gsf_integral(age, p):
    glare = GlareSpread.from_age(age, p)

    def integrand(t):
        return cie_general(t, age, p) * 2 * math.pi * math.sin(math.radians(t)) * math.pi / 180

    # split at each decade: the integrand falls as 1/theta^2 near 0.1 deg
    want = sum(integrate.quad(integrand, a, b, epsabs=0, epsrel=1e-12)[0]
               for a, b in ((0.1, 1.0), (1.0, 10.0), (10.0, 100.0)))
    assert glare.scattered_fraction == pytest.approx(want, rel=QUAD_TOL)


@pytest.mark.parametrize("age,p", [(25, 0.5), (70, 0.5), (70, 1.0)])
def test_log_s_is_the_meters_ring_mean(age, p):
    glare = GlareSpread.from_age(age, p)
    want = math.log10(ring_mean_s(lambda t: cie_general(t, age, p)))
    assert glare.straylight_log_s == pytest.approx(want, abs=1e-9)


def test_log_s_of_normal_eyes_is_near_the_straylight_meters_norm():
    # van den Berg et al. (2007, Am J Ophthalmol 144:358): log s about 0.9 at 25, 1.25 at 70,
    # within the 0.1 SD of normal eyes; the CIE equation is not fitted to it, hence 0.15
    assert GlareSpread.from_age(25).straylight_log_s == pytest.approx(0.9, abs=0.15)
    assert GlareSpread.from_age(70).straylight_log_s == pytest.approx(1.25, abs=0.15)
    assert GlareSpread.from_age(70).straylight_log_s > GlareSpread.from_age(25).straylight_log_s


@pytest.mark.parametrize("log_s,age", [(0.8, 25), (1.1, None), (1.4, 70), (1.8, 70), (1.6, None)])
def test_measured_log_s_is_read_back_by_the_meter(log_s, age):
    glare = GlareSpread.from_log_s(log_s, 0.5, age_years=age)
    assert ring_mean_s(glare.deg_sr) == pytest.approx(10**log_s, rel=1e-9)
    assert 0.0 < glare.scattered_fraction < 1.0


def test_cataract_adds_straylight_at_every_angle_and_keeps_the_near_tail():
    normal = GlareSpread.from_age(70)
    cataract = GlareSpread.from_log_s(1.8, age_years=70)
    theta = np.array(ANGLES_DEG)
    assert np.all(cataract.deg_sr(theta) > normal.deg_sr(theta))
    # below 1 deg the excess flattens: the ratio to the normal eye falls towards 0.1 deg
    ratio = cataract.deg_sr(theta) / normal.deg_sr(theta)
    assert ratio[0] < ratio[2] < ratio[5]
    assert cataract.scattered_fraction > normal.scattered_fraction


@pytest.mark.parametrize("kwargs,match", [
    (dict(pigmentation=-0.1), "pigmentation"),
    (dict(pigmentation=2.0), r"pigmentation must lie in \[0, 1.5\]"),
    (dict(pigmentation=float("nan")), "pigmentation"),
    (dict(straylight_log_s=0.05), "straylight_log_s must be >"),
    (dict(straylight_log_s=2.5), "scatters"),
    (dict(straylight_log_s="1.2"), "straylight_log_s must be a number"),
    (dict(straylight_log_s=float("inf")), "straylight_log_s"),
])
def test_eye_refuses_bad_scatter_fields(kwargs, match):
    with pytest.raises(ValueError, match=match):
        vrr.Eye(vrr.Wavefront({}, 4.0), age_years=40, **kwargs)


def test_eye_has_scatter_only_when_it_states_an_age_or_straylight():
    flat = vrr.Wavefront({}, 4.0)
    assert vrr.Eye(flat).glare_spread is None
    assert vrr.Eye(flat, pigmentation=1.0).glare_spread is None
    assert vrr.Eye(flat, age_years=40).glare_spread == GlareSpread.from_age(40)
    measured = vrr.Eye(flat, straylight_log_s=1.3, pigmentation=1.0)
    assert measured.glare_spread.straylight_log_s == pytest.approx(1.3)
    assert measured.glare_spread.pigmentation == 1.0


def test_eye_file_round_trips_the_scatter_fields(tmp_path):
    eye = vrr.Eye(vrr.Wavefront({4: 0.1}, 5.0), age_years=66, pigmentation=1.0,
                  straylight_log_s=1.5, name="x")
    path = vrr.optics.write_eye_file(eye, tmp_path / "x.toml")
    back = vrr.load_eye(path)
    assert (back.pigmentation, back.straylight_log_s) == (1.0, 1.5)
    assert back.glare_spread == eye.glare_spread


def test_eye_file_names_the_bad_field(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[wavefront]\npupil_diameter_mm = 4\n[eye]\nage_years = 50\n'
                    'pigmentation = 7\n', encoding="utf-8")
    with pytest.raises(ValueError, match=r"bad.toml.*pigmentation"):
        vrr.load_eye(path)
    path.write_text('[wavefront]\npupil_diameter_mm = 4\n[eye]\nstraylight_log_s = "high"\n',
                    encoding="utf-8")
    with pytest.raises(ValueError, match=r"bad.toml.*eye.straylight_log_s"):
        vrr.load_eye(path)


def test_replace_keeps_the_scatter_in_step():
    eye = vrr.Eye(vrr.Wavefront({}, 4.0), age_years=25)
    older = dataclasses.replace(eye, age_years=70)
    assert older.glare_spread.straylight_log_s > eye.glare_spread.straylight_log_s


def test_eye_show_prints_log_s_and_the_scattered_fraction(capsys):
    from vrr.cli import main

    assert main(["eye", "show", "presbyope-60"]) == 0
    out = capsys.readouterr().out
    glare = vrr.load_eye("presbyope-60").glare_spread
    assert f"log s {glare.straylight_log_s:.2f}" in out
    assert f"{glare.scattered_fraction:.1%}" in out
    assert main(["eye", "show", "emmetrope"]) == 0
    assert "scatter: none" in capsys.readouterr().out


def test_presets_stated_ages_reproduce_their_log_s():
    import tomllib

    from vrr.resources import preset_names, presets_dir

    aged = 0
    for name in preset_names():
        table = tomllib.loads((presets_dir() / f"{name}.toml").read_text("utf-8")).get("eye", {})
        eye = vrr.load_eye(name)
        if "straylight_log_s" in table:
            assert eye.glare_spread.straylight_log_s == pytest.approx(table["straylight_log_s"])
            age = table["age_years"]
            p = table.get("pigmentation", 0.5)
            norm = math.log10(ring_mean_s(lambda t, age=age, p=p: cie_general(t, age, p)))
            assert eye.glare_spread.straylight_log_s > norm + 0.1, name  # a cataract's excess
        elif "age_years" in table:
            aged += 1
            age, p = table["age_years"], table.get("pigmentation", 0.5)
            norm = math.log10(ring_mean_s(lambda t, age=age, p=p: cie_general(t, age, p)))
            assert eye.glare_spread.straylight_log_s == pytest.approx(norm, abs=1e-9), name
        else:
            assert eye.glare_spread is None, name
    assert aged >= 3  # myope-2d, presbyope-60, lasik-night


def test_cataract_presets_grade_their_straylight():
    early, advanced = vrr.load_eye("cataract-early"), vrr.load_eye("cataract-advanced")
    normal = GlareSpread.from_age(70)
    theta = np.array([1.0, 3.0, 10.0, 30.0])
    assert np.all(normal.deg_sr(theta) < early.glare_spread.deg_sr(theta))
    assert np.all(early.glare_spread.deg_sr(theta) < advanced.glare_spread.deg_sr(theta))
    # nuclear cataract: negative spherical aberration (Kuroda et al. 2002)
    assert advanced.wavefront.coefficient(4, 0) < 0 < early.wavefront.coefficient(4, 0)


def test_sampled_angles_follow_the_gsf(rng):
    """Importance samples for a ray tracer: the share beyond each angle is the GSF's."""
    glare = GlareSpread.from_age(70, 1.0)
    theta = glare.sample_deg(rng.random(200_000))
    assert theta.min() >= 0.1 and theta.max() <= 100.0

    def beyond(t0):
        def f(t):
            return cie_general(t, 70, 1.0) * math.sin(math.radians(t))

        edges = [t0] + [e for e in (1.0, 10.0) if e > t0] + [100.0]
        return sum(integrate.quad(f, a, b, epsrel=1e-10)[0] for a, b in zip(edges[:-1], edges[1:],
                                                                          strict=True))

    total = beyond(0.1)
    for t0 in (0.3, 1.0, 5.0, 30.0):
        share = beyond(t0) / total
        # binomial noise of 2e5 samples: 4 sigma
        sigma = math.sqrt(share * (1 - share) / theta.size)
        assert np.mean(theta > t0) == pytest.approx(share, abs=4 * sigma + 1e-3), t0
