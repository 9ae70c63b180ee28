"""The bundled scenes: geometry as specified (distances, letter sizes), plain-Mitsuba loading."""

from __future__ import annotations

import math

import mitsuba as mi
import numpy as np
import pytest

from vrr.io.exr import read_exr_targets
from vrr.render import render_scene, targets
from vrr.render.meshes import DEPTH, GLYPHS, letter_mesh, make_assets
from vrr.resources import meshes_dir, scenes_dir

SCENES = scenes_dir()
ARCMIN = math.radians(1.0 / 60.0)
E_HEIGHT_M = 5.25e-3
ACUITY = {"20/20": 1, "20/40": 2, "20/80": 4, "20/160": 8, "20/320": 16, "20/640": 32}
#: Pixel-centre sampling of an edge quantises a height to whole pixels: the spec's ±1 px.
HEIGHT_TOL_PX = 1
#: Distances are authored to 0.1 mm in the XML (3.6096 m for 3.60963...): 1e-4 relative.
DISTANCE_RTOL = 1e-4


def _rows_span(mask):
    rows = np.flatnonzero(mask.any(axis=1))
    return 0 if rows.size == 0 else int(rows[-1] - rows[0] + 1)


def test_road_targets_are_where_each_e_subtends_5_arcmin_times_k(variant):
    found = targets(SCENES / "road.xml", variant=variant)
    assert list(found) == list(ACUITY)  # farthest (20/20) first
    for name, k in ACUITY.items():
        assert found[name] == pytest.approx(E_HEIGHT_M / (5 * k * ARCMIN), rel=DISTANCE_RTOL)


def test_road_e_posts_are_10_20_40_pixels_tall_at_half_arcmin(variant, tmp_path):
    result = render_scene(SCENES / "road.xml", tmp_path / "road.exr", spp=1, variant=variant)
    depth = result.depth_m
    assert depth.shape == (768, 1024)
    assert np.isposinf(depth[0]).all()  # sky at infinity above the horizon
    assert read_exr_targets(tmp_path / "road.exr") == pytest.approx(result.targets)
    for name, k in ACUITY.items():
        d = result.targets[name]
        # the letter's front face is at d; its plate 0.25 mm behind, the letter 0.21 mm deep
        letter = (depth >= d * (1 - 1e-5)) & (depth <= d + 0.1e-3)
        # only inside the sign's plate (6 mm square at x = ±5.5 mm): the road and grass also
        # reach depth d, far below the sign
        tan_p = math.tan(0.5 * ARCMIN)
        tx = (depth.shape[1] / 2 - (np.arange(depth.shape[1]) + 0.5)) * tan_p * d  # world x
        ty = (depth.shape[0] / 2 - (np.arange(depth.shape[0]) + 0.5)) * tan_p * d  # world y
        plate = (np.abs(ty)[:, None] < 3e-3) & (np.abs(np.abs(tx) - 5.5e-3) < 3e-3)[None, :]
        letter &= plate
        height = _rows_span(letter)
        width = _rows_span(letter.T)
        assert height == pytest.approx(10 * k, abs=HEIGHT_TOL_PX), name
        assert width == pytest.approx(10 * k, abs=HEIGHT_TOL_PX), name  # a square E


def test_cubes_distances_colours_and_overlap(variant):
    found = targets(SCENES / "cubes.xml", variant=variant)
    for name, d in (("white", 0.1), ("red", 0.2), ("green", 0.3), ("blue", 0.4), ("backdrop", 0.6)):
        assert found[name] == pytest.approx(d, rel=1e-6)
    width, height = 640, 480
    result = render_scene(SCENES / "cubes.xml", width=width, height=height, spp=4, variant=variant)
    tan_p = math.tan(0.5 * ARCMIN)

    def pixel(right_arcmin, up_arcmin):
        col = width / 2 - 0.5 + math.tan(right_arcmin * ARCMIN) / tan_p
        row = height / 2 - 0.5 - math.tan(up_arcmin * ARCMIN) / tan_p
        return int(round(row)), int(round(col))

    centres = {"white": (-60, -40, 0.1), "red": (-20, -13, 0.2), "green": (20, 13, 0.3),
               "blue": (60, 40, 0.4)}
    channel = {"red": 0, "green": 1, "blue": 2}
    for name, (u, v, d) in centres.items():
        row, col = pixel(u + 30, v + 30)  # upper right: no nearer cube there
        assert result.depth_m[row, col] == pytest.approx(d, rel=1e-4), name
        colour = result.rgb[row - 2 : row + 3, col - 2 : col + 3].mean(axis=(0, 1))
        if name in channel:
            assert np.argmax(colour) == channel[name]
            assert colour[channel[name]] > 3 * np.delete(colour, channel[name]).max()
        else:
            assert colour.min() > 0.8 * colour.max()
    # the red cube's centre is hidden by the white one: a depth edge between them
    assert result.depth_m[pixel(-20, -13)] == pytest.approx(0.1, rel=1e-4)
    assert result.depth_m[0, 0] == pytest.approx(0.6, rel=1e-4)  # backdrop fills the frame


def test_chart_distance_and_letter_size_are_parameters(variant):
    distance, letter_mm = 0.5, 2.909  # 20' tall at 0.5 m -> 40 px
    found = targets(SCENES / "chart.xml", variant=variant, distance_m=distance)
    assert found == {"chart": pytest.approx(distance, rel=1e-6)}
    result = render_scene(SCENES / "chart.xml", spp=1, variant=variant, distance_m=distance,
                          letter_mm=letter_mm)
    letters = result.depth_m < distance * (1 - 1e-6)
    rows = np.flatnonzero(letters.any(axis=1))
    top_row = rows[: np.flatnonzero(np.diff(rows) > 1)[0] + 1]
    expected = letter_mm * 1e-3 / distance / math.tan(0.5 * ARCMIN)
    assert top_row.size == pytest.approx(expected, abs=HEIGHT_TOL_PX)
    # four rows, 0.1 logMAR apart
    assert (np.diff(rows) > 1).sum() == 3


@pytest.mark.parametrize("name", ["cubes.xml", "road.xml", "chart.xml"])
def test_scenes_render_in_plain_mitsuba_at_the_stated_pitch(variant, name):
    scene = mi.load_file(str(SCENES / name), width=32, height=24, spp=1)
    image = np.array(mi.render(scene))
    assert image.shape == (24, 32, 3) and np.isfinite(image).all() and image.min() >= 0
    # the XML's own sensor: 0.5' per pixel at the centre for the default width
    default = mi.load_file(str(SCENES / name))
    sensor = default.sensors()[0]
    width = int(sensor.film().size()[0])
    fov = float(mi.traverse(sensor)["x_fov"][0])
    expected = math.degrees(2 * math.atan(width / 2 * math.tan(0.5 * ARCMIN)))
    assert fov == pytest.approx(expected, abs=1e-3)


def test_letter_meshes_are_unit_glyphs_and_assets_are_current(tmp_path):
    e = letter_mesh("E")
    np.testing.assert_allclose(e.bounds, [[-0.5, -0.5, 0.0], [0.5, 0.5, DEPTH]])
    # the front face (normal toward the eye, -z) is 17 of the 25 strokes: spine 5 + 3 arms of 4
    front = e.area_faces[e.face_normals[:, 2] < -0.5].sum()
    assert front == pytest.approx(17 / 25)
    # the opening faces the image's right = world -x: the spine is at world +x (image left)
    triangles = e.triangles[e.face_normals[:, 2] < -0.5][:, :, :2]

    def covered(x, y):
        a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
        def cross(p, q, r):
            return (q[:, 0] - p[:, 0]) * (r[1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[0] - p[:, 0])
        point = np.array([x, y])
        s1, s2, s3 = cross(a, b, point), cross(b, c, point), cross(c, a, point)
        return bool(np.any(((s1 >= 0) & (s2 >= 0) & (s3 >= 0))
                           | ((s1 <= 0) & (s2 <= 0) & (s3 <= 0))))

    assert covered(0.4, 0.2)       # spine
    assert not covered(-0.2, 0.2)  # gap between the arms, on the image's right
    assert covered(-0.2, 0.0)      # middle arm
    written = make_assets(tmp_path)
    assert sorted(p.name for p in written) == sorted(f"letter_{c}.ply" for c in GLYPHS)
    for path in written:
        committed = meshes_dir() / path.name
        assert path.stat().st_size < 4096
        assert committed.read_bytes() == path.read_bytes(), "rerun python -m vrr.render.meshes"


def test_a_scene_of_your_own_names_a_bundled_mesh_by_file_name(variant, tmp_path, monkeypatch):
    """vrr puts its meshes folder on Mitsuba's search path: a scene anywhere finds letter_E.ply."""
    scene = tmp_path / "card.xml"
    scene.write_text("""<scene version="3.0.0">
        <sensor type="perspective"><float name="fov" value="2"/>
            <transform name="to_world">
                <lookat origin="0,0,0" target="0,0,1" up="0,1,0"/></transform>
            <film type="hdrfilm">
                <integer name="width" value="64"/><integer name="height" value="48"/></film>
        </sensor>
        <shape type="ply" id="target:E">
            <string name="filename" value="letter_E.ply"/>
            <transform name="to_world"><scale value="0.01"/><translate z="0.5"/></transform>
        </shape>
    </scene>""")
    monkeypatch.chdir(tmp_path)
    assert targets("card.xml", variant=variant) == {"E": pytest.approx(0.5, rel=DISTANCE_RTOL)}
    depth = render_scene("card.xml", spp=1, variant=variant).depth_m
    # the E, 10 mm tall at 0.5 m, spans 69′ = 138 px at 0.5′: it fills the 64 × 48 frame
    assert np.isfinite(depth).mean() > 0.3 and np.nanmin(depth) == pytest.approx(0.5, rel=1e-3)
