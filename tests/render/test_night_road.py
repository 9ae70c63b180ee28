"""The bundled night road: physical units (cd/m^2) spanning night sky to headlamp lenses."""

from __future__ import annotations

import numpy as np
import pytest

from vrr.optics.pupil_size import luminance_cd_m2
from vrr.render import render_scene, targets


@pytest.fixture(scope="module")
def night(variant, tmp_path_factory):
    out = tmp_path_factory.mktemp("night") / "night.exr"
    return render_scene("night-road", out, width=320, height=180, pitch_arcmin=4.0, spp=4,
                        variant=variant)


def test_night_road_records_cd_per_m2(night):
    import vrr
    from vrr.io.exr import read_exr_plan

    assert night.attributes["vrr.units"] == "cd/m^2"
    assert read_exr_plan(night.path).attributes["vrr.units"] == "cd/m^2"
    assert vrr.read_exr(night.path)[0].shape == night.rgb.shape


def test_night_road_spans_night_sky_to_headlamps(night):
    y = luminance_cd_m2(night.rgb)
    sky = y[: y.shape[0] // 5]  # above the lamps' heads: the night sky, 0.003 cd/m^2
    assert np.median(sky) == pytest.approx(0.003, rel=0.3)
    # the headlamp lenses (1e5 cd/m^2, 9.2' across) fill whole 4' pixels
    assert y.max() > 5e4
    assert y.max() / np.median(sky) > 1e6  # about 0.01 to 1e5 and beyond, as the issue asks
    # lamp-lit road under class M lighting: 0.05 to a few cd/m^2 (the lower middle of the view)
    road = y[-y.shape[0] // 6:, y.shape[1] // 3: 2 * y.shape[1] // 3]
    assert 0.02 < np.median(road) < 5.0


def test_night_road_targets(variant):
    found = targets("night-road", variant=variant)
    assert set(found) == {"E15", "E30", "E60", "car"}
    for name in ("E15", "E30", "E60"):
        assert found[name] == pytest.approx(float(name[1:]), rel=1e-3)
