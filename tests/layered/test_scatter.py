"""Intraocular scatter on the image: a point source's veil against CIE 146:2002, energy, the hook.

The reference GSF is the CIE General equation typed again here (not imported); integrals of it
are scipy's adaptive quadrature.
"""

from __future__ import annotations

import math
from itertools import pairwise

import numpy as np
import pytest
from scipy import integrate

import vrr
from vrr.layered.scatter import scatter_light
from vrr.optics.scatter import GlareSpread

#: The issue's bound on the veil: the coarse level (4') and its bilinear return blur the
#: kernel by < 0.1 % at 2 deg, and the solid-angle factor sin(theta)/theta is 0.7 % at 12 deg.
VEIL_TOL = 0.10
#: Scattered fraction: the issue's 2 %.
FRACTION_TOL = 0.02
#: Energy: float32 pixels summed in float64 over a 1e6-pixel frame.
ENERGY_TOL = 1e-6


def cie_general(theta_deg, age, p):
    """CIE 146:2002 General equation, L_veil / E_glare, sr^-1 (theta in degrees)."""
    t = np.asarray(theta_deg, dtype=np.float64)
    return 10.0 / t**3 + (5.0 / t**2 + 0.1 * p / t) * (1.0 + (age / 62.5) ** 4) + 0.0025 * p


def point_source(n: int) -> np.ndarray:
    image = np.zeros((n, n, 3), np.float32)
    image[n // 2, n // 2] = 1.0
    return image


@pytest.mark.parametrize("age", [25.0, 70.0])
@pytest.mark.parametrize("p", [0.5, 1.0])
def test_point_source_veil_is_the_cie_equation(age, p):
    pitch = 2.0
    n = 2 * 370 + 1  # holds 12 deg on every side
    out = scatter_light(point_source(n), GlareSpread.from_age(age, p), pitch_arcmin=pitch)
    c = n // 2
    e_glare = math.radians(pitch / 60.0) ** 2  # one pixel of radiance 1
    for theta in (2.0, 4.0, 8.0, 12.0):
        k = int(round(theta * 60.0 / pitch))
        veil = np.mean([out[c, c + k], out[c, c - k], out[c + k, c], out[c - k, c]])
        assert veil / e_glare == pytest.approx(cie_general(theta, age, p), rel=VEIL_TOL), theta


def _beyond(theta_deg, age, p):
    def f(t):
        return cie_general(t, age, p) * 2 * math.pi * math.sin(math.radians(t)) * math.pi / 180

    edges = [theta_deg] + [e for e in (1.0, 10.0) if e > theta_deg] + [100.0]
    return sum(integrate.quad(f, a, b, epsrel=1e-10)[0] for a, b in pairwise(edges))


@pytest.fixture(scope="module")
def wide_frame():
    """A point source in a frame that holds the GSF's 100 deg on every side (12' pixels)."""
    pitch = 12.0
    n = 2 * 502 + 1
    glare = GlareSpread.from_age(70.0, 1.0)
    image = point_source(n)
    out = scatter_light(image, glare, pitch_arcmin=pitch, coarse_pitch_arcmin=24.0)
    return image, out, pitch, glare


def test_energy_is_conserved_in_a_frame_that_holds_the_gsf(wide_frame):
    image, out, _, _ = wide_frame
    assert out.sum(dtype=np.float64) == pytest.approx(image.sum(dtype=np.float64),
                                                      rel=ENERGY_TOL)
    assert out.min() >= 0.0


def test_scattered_fraction_is_the_gsf_integral(wide_frame):
    # beyond 3 deg (7.5 of the 24' level's pixels): the level's bilinear return moves light by
    # about a coarse pixel (variance 1/6 px^2), which shifts the share beyond theta by
    # ~0.25 (px/theta)^2 of it, 0.5 % here; the 2' frame below checks 0.5 and 1 deg at 4'
    image, out, pitch, glare = wide_frame
    n = image.shape[0]
    yy, xx = np.mgrid[:n, :n] - n // 2
    theta = np.hypot(yy, xx) * pitch / 60.0
    for start in (3.0, 10.0):
        found = out[theta >= start, 0].sum(dtype=np.float64)
        assert found == pytest.approx(_beyond(start, 70.0, 1.0), rel=FRACTION_TOL), start
    assert _beyond(0.1, 70.0, 1.0) == pytest.approx(glare.scattered_fraction, rel=1e-6)


@pytest.mark.parametrize("start", [0.5, 1.0, 3.0])
def test_scattered_fraction_in_an_annulus_at_two_arcmin(start):
    pitch, n = 2.0, 2 * 370 + 1
    out = scatter_light(point_source(n), GlareSpread.from_age(25.0, 0.5), pitch_arcmin=pitch)
    yy, xx = np.mgrid[:n, :n] - n // 2
    theta = np.hypot(yy, xx) * pitch / 60.0
    found = out[(theta >= start) & (theta <= 12.0), 0].sum(dtype=np.float64)
    assert found == pytest.approx(_beyond(start, 25.0, 0.5) - _beyond(12.0, 25.0, 0.5),
                                  rel=FRACTION_TOL)


def test_a_margin_only_crops_the_result():
    glare = GlareSpread.from_age(60.0)
    rng = np.random.default_rng(3)
    image = rng.random((70, 90, 3)).astype(np.float32)
    whole = scatter_light(image, glare, pitch_arcmin=1.0)
    for margin in (3, 8, 9):
        np.testing.assert_allclose(scatter_light(image, glare, pitch_arcmin=1.0,
                                                 margin_px=margin),
                                   whole[margin:-margin, margin:-margin], rtol=1e-6)
    with pytest.raises(ValueError, match="margin_px must leave a frame"):
        scatter_light(image, glare, pitch_arcmin=1.0, margin_px=35)


def test_light_from_the_margin_scatters_into_the_frame():
    glare = GlareSpread.from_age(60.0)
    image = np.zeros((200, 200, 3), np.float32)
    image[5, 5] = 100.0  # a lamp in the render's margin
    out = scatter_light(image, glare, pitch_arcmin=2.0)
    frame = out[40:160, 40:160]
    assert frame.min() > 0.0
    assert np.allclose(out[..., 0], out[..., 2])  # grey scatter on grey light


def test_a_lamp_just_outside_the_frame_veils_its_edge_as_the_gsf_says():
    # through vrr.simulate with a render margin: the lamp 1 deg beyond the frame's edge adds
    # L dOmega GSF(theta) to the edge pixel in line with it; without the margin, nothing
    pitch, margin, lamp = 2.0, 40, 1.0e4
    glare = GlareSpread.from_age(70.0)
    eye = vrr.Eye(vrr.Wavefront({}, 3.0), age_years=70)
    rgb = np.full((200 + 2 * margin, 300 + 2 * margin, 3), 1e-3, np.float32)
    depth = np.full(rgb.shape[:2], 10.0, np.float32)
    row, col = margin + 100, margin - 30  # 30 px = 1 deg left of the frame
    rgb[row, col] = lamp
    common = dict(focus_distance_m=10.0, pitch_arcmin=pitch, overscan_px=margin)
    seen = vrr.simulate(rgb, depth, eye, **common)
    dark = rgb.copy()
    dark[row, col] = 1e-3
    unlit = vrr.simulate(dark, depth, eye, **common)
    cropped = vrr.simulate(rgb[margin:-margin, margin:-margin], depth[margin:-margin,
                                                                     margin:-margin], eye,
                           focus_distance_m=10.0, pitch_arcmin=pitch)
    added = seen[100, 0, 1] - unlit[100, 0, 1]
    omega = math.radians(pitch / 60.0) ** 2
    assert added == pytest.approx(lamp * omega * cie_general(1.0, 70.0, glare.pigmentation),
                                  rel=VEIL_TOL)
    assert added > 10.0 * abs(cropped[100, 0, 1] - unlit[100, 0, 1])
    assert seen[100, 0, 1] > seen[100, 150, 1] > unlit[100, 150, 1]  # fading into the frame


def test_scatter_is_linear():
    # to float32's round-off: every step (box sums, FFTs, bilinear returns) is linear
    glare = GlareSpread.from_age(40.0)
    rng = np.random.default_rng(1)
    a = rng.random((64, 96, 3)).astype(np.float32)
    b = rng.random((64, 96, 3)).astype(np.float32)
    sa, sb = (scatter_light(x, glare, pitch_arcmin=1.0) for x in (a, b))
    np.testing.assert_allclose(scatter_light(a + 2 * b, glare, pitch_arcmin=1.0), sa + 2 * sb,
                               rtol=1e-5, atol=1e-6)


def _flat_scene(n=241):
    rgb = np.zeros((n, n, 3), np.float32)
    rgb[n // 2, n // 2] = 50.0
    return rgb, np.full((n, n), 10.0, np.float32)


def test_simulate_scatters_for_an_eye_with_an_age_and_not_when_told():
    rgb, depth = _flat_scene()
    eye = vrr.Eye(vrr.Wavefront({}, 3.0), age_years=70)
    common = dict(focus_distance_m=10.0, pitch_arcmin=2.0)
    plain = vrr.simulate(rgb, depth, eye, scatter=False, **common)
    seen = vrr.simulate(rgb, depth, eye, **common)
    c = rgb.shape[0] // 2
    assert seen[c, c + 60, 1] > 1e3 * max(plain[c, c + 60, 1], 1e-12)  # the veil at 2 deg
    assert seen.sum(dtype=np.float64) < plain.sum(dtype=np.float64)  # some left the frame
    assert seen[c, c, 1] < plain[c, c, 1]


def test_simulate_without_age_or_straylight_has_no_scatter():
    rgb, depth = _flat_scene(61)
    eye = vrr.Eye(vrr.Wavefront({}, 3.0))
    common = dict(focus_distance_m=10.0, pitch_arcmin=2.0)
    np.testing.assert_array_equal(vrr.simulate(rgb, depth, eye, **common),
                                  vrr.simulate(rgb, depth, eye, scatter=False, **common))
    with pytest.raises(ValueError, match="scatter=True needs an eye with age_years"):
        vrr.simulate(rgb, depth, eye, scatter=True, **common)
    with pytest.raises(ValueError, match="scatter must be True, False or None"):
        vrr.simulate(rgb, depth, eye, scatter="yes", **common)


def test_cli_no_scatter_turns_it_off(tmp_path):
    from vrr.cli import main

    rgb, depth = _flat_scene(61)
    source = tmp_path / "in.exr"
    vrr.write_exr(source, rgb, depth, attributes={"vrr.pitch_arcmin": "2.0"})
    eye = tmp_path / "old.toml"
    eye.write_text('[wavefront]\npupil_diameter_mm = 3\n[eye]\nage_years = 70\n', encoding="utf-8")
    common = [str(source), "--eye", str(eye), "--focus", "10"]
    assert main(["simulate", *common, "-o", str(tmp_path / "on.exr")]) == 0
    assert main(["simulate", *common, "--no-scatter", "-o", str(tmp_path / "off.exr")]) == 0
    on, off = (vrr.read_exr(tmp_path / f"{k}.exr")[0] for k in ("on", "off"))
    assert on[30, 50, 1] > 1e3 * max(off[30, 50, 1], 1e-12)
