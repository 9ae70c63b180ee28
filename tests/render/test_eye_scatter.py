"""The ray-traced eye's intraocular scatter against the CIE 146 General equation (issue 25).

The veil a point source casts at ``θ`` is, by reciprocity, what a pixel gathers from a source
at ``θ`` from it. So a dark scene holds three thin emitting rings around the view axis, at 2°,
4° and 8° (red, green and blue; a second scene a ring at 12°), and a tiny frame of pixels on
the axis (2′ pitch) gathers

    ``L_ring × 2π ∫ GSF(θ) sin θ dθ``  over the ring's angles,

computed here by adaptive quadrature of the CIE equation typed again below, not by vrr. A
second scene, an emitting disc of 0.5° radius on the axis, leaves the central pixels
``1 − f + 2π ∫_{0.1°}^{0.5°} GSF sin θ dθ`` of its radiance: the scattered fraction ``f``.
"""

from __future__ import annotations

import math

import mitsuba as mi
import numpy as np
import pytest
from scipy.integrate import quad

from vrr.optics.eye import Eye
from vrr.optics.wavefront import Wavefront
from vrr.render import render_scene

#: Rays per render: 10 x 10 pixels x 4096 spp. The 8° ring (0.5° wide, GSF about 0.26 sr⁻¹
#: at age 70) is hit by ~2e-3 of the rays, ~800 hits: a binomial 1σ of 3.6 % (2°: 1.7 %).
#: The method's own error (the inverse-CDF tables, the pixels' 0.17° from the axis) is below
#: 0.5 %, so 10 % is about 3σ of the Monte Carlo noise at 8° and a wrong GSF, angle or weight
#: (a factor of sin θ / θ, or degrees for radians) fails it.
VEIL_RTOL = 0.10
#: The disc's centre sees (1 - f) of it, with ~4e5 rays and f chosen by a stratified
#: dimension: 1 % of the light is several standard deviations.
FRACTION_ATOL = 0.01
RING_DEG = (2.0, 4.0, 8.0)
WIDE_RING_DEG = 12.0
RING_HALF_WIDTH_DEG = 0.25
DISC_RADIUS_DEG = 0.5
DISTANCE_M = 10.0
SPP = 4096


def _gsf_deg_sr(theta_deg, age_years, p):
    # CIE 146:2002 General Disability Glare equation, typed from the standard
    factor = 1.0 + (age_years / 62.5) ** 4
    return 10.0 / theta_deg**3 + (5.0 / theta_deg**2 + 0.1 * p / theta_deg) * factor + 0.0025 * p


def _cone_integral(low_deg, high_deg, age_years, p):
    value, _ = quad(lambda t: _gsf_deg_sr(t, age_years, p) * math.sin(math.radians(t)),
                    low_deg, high_deg, limit=200)
    return 2.0 * math.pi * value * math.radians(1.0)


def _disc(radius_deg, distance_m, emitter=None):
    radius = distance_m * math.tan(math.radians(radius_deg))
    shape = {"type": "disk", "flip_normals": True,
             "to_world": mi.ScalarTransform4f().translate([0.0, 0.0, distance_m]).scale(radius),
             "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.0] * 3}}}
    if emitter is not None:
        shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": emitter}}
    return shape


def _scene(shapes):
    sensor = {"type": "perspective", "to_world": mi.ScalarTransform4f().look_at(
        origin=[0, 0, 0], target=[0, 0, 1], up=[0, 1, 0]),
        "film": {"type": "hdrfilm", "width": 10, "height": 10}}
    scene = {"type": "scene", "integrator": {"type": "path", "max_depth": 1}, "sensor": sensor}
    scene.update({f"shape{k}": shape for k, shape in enumerate(shapes)})
    return scene


def _rings(rings=tuple((theta, RING_HALF_WIDTH_DEG) for theta in RING_DEG)):
    """Rings ``(angle, half width)``, deg, in red, green and blue, nearest first."""
    shapes = []
    for k, (theta, half) in enumerate(rings):
        # an emitting disc out to the ring's outer edge, a black one in front of it inside
        far = DISTANCE_M * 2.0**k
        colour = [1.0 if c == k else 0.0 for c in range(3)]
        shapes.append(_disc(theta + half, far, colour))
        shapes.append(_disc(theta - half, far * 0.999))
    return _scene(shapes)


def _render(scene, eye, variant, **options):
    return render_scene(scene, eye=eye, focus_distance_m=math.inf, pitch_arcmin=2.0, spp=SPP,
                        variant=variant, progress=False, seed=5, **options).rgb


@pytest.mark.parametrize("age_years, p", [(25.0, 0.5), (70.0, 1.0)])
def test_the_eyes_veil_around_a_source_follows_the_cie_equation(variant, age_years, p):
    eye = Eye(Wavefront({}, 3.0), age_years=age_years, pigmentation=p)
    rgb = _render(_rings(), eye, variant).reshape(-1, 3).mean(axis=0)
    for channel, theta in enumerate(RING_DEG):
        expected = _cone_integral(theta - RING_HALF_WIDTH_DEG, theta + RING_HALF_WIDTH_DEG,
                                  age_years, p)
        assert rgb[channel] == pytest.approx(expected, rel=VEIL_RTOL), (theta, rgb, expected)
    # 12°, on a ring twice as wide (the GSF is lower there: ~1.1e3 hits, 1σ about 3 %)
    wide = _render(_rings(((WIDE_RING_DEG, 2.0 * RING_HALF_WIDTH_DEG),)), eye, variant)
    expected = _cone_integral(WIDE_RING_DEG - 2.0 * RING_HALF_WIDTH_DEG,
                              WIDE_RING_DEG + 2.0 * RING_HALF_WIDTH_DEG, age_years, p)
    assert float(wide[..., 0].mean()) == pytest.approx(expected, rel=VEIL_RTOL)
    off = render_scene(_rings(), eye=eye, focus_distance_m=math.inf, pitch_arcmin=2.0, spp=16,
                       variant=variant, progress=False, scatter=False)
    assert np.all(off.rgb == 0.0)  # no scatter: the rings are outside the (unblurred) frame
    assert off.attributes["vrr.scatter"] == "none"


def test_the_scattered_fraction_leaves_a_source_and_no_scatter_keeps_it(variant):
    eye = Eye(Wavefront({}, 3.0), age_years=70.0, pigmentation=0.5)
    scene = _scene([_disc(DISC_RADIUS_DEG, DISTANCE_M, [1.0, 1.0, 1.0])])
    result = render_scene(scene, eye=eye, focus_distance_m=math.inf, pitch_arcmin=2.0,
                          spp=SPP, variant=variant, progress=False, seed=5)
    kept = float(result.rgb.mean())
    assert "scattered fraction" in result.attributes["vrr.scatter"]
    inside = _cone_integral(0.1, DISC_RADIUS_DEG, 70.0, 0.5)
    fraction = eye.glare_spread.scattered_fraction
    assert fraction == pytest.approx(_cone_integral(0.1, 100.0, 70.0, 0.5), rel=1e-3)
    assert kept == pytest.approx(1.0 - fraction + inside, abs=FRACTION_ATOL)
    assert float(_render(scene, eye, variant, scatter=False).mean()) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="scatter=True needs an eye"):
        _render(scene, Eye(Wavefront({}, 3.0)), variant, scatter=True)


def test_scatter_needs_the_eye_and_the_cli_says_so(variant, tmp_path, capsys):
    from vrr.cli import main

    with pytest.raises(ValueError, match="scatter=True needs the ray-traced eye"):
        render_scene("cubes", width=8, height=6, spp=2, scatter=True, variant=variant,
                     progress=False)
    code = main(["render", "cubes", "-o", str(tmp_path / "c.exr"), "--no-scatter",
                 "--width", "8", "--height", "6", "--spp", "2"])
    assert code != 0 and "--no-scatter need --focus" in capsys.readouterr().err
    assert not (tmp_path / "c.exr").exists()
