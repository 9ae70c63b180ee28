"""The automatic margin (``--overscan auto``): its size from the blur, the depth probe, the cap."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vrr.io.exr import read_exr, read_exr_attributes
from vrr.render.margin import (
    DEFAULT_MAX_PUPIL_MM,
    MAX_DPT,
    auto_margin,
    fitting_margin_px,
    margin_px,
)


def _rectangle(z: float, half: float, *, y: float = 0.0, ground: bool = False) -> dict:
    import mitsuba as mi

    transform = mi.ScalarTransform4f().translate([0.0, y, z]).scale([half, half, 1.0])
    if ground:  # horizontal, facing up, below the eye
        transform = (mi.ScalarTransform4f().translate([0.0, y, z])
                     .rotate([1.0, 0.0, 0.0], -90.0).scale([half, half, 1.0]))
    else:  # facing the eye (Mitsuba's rectangle faces +z; turn it to -z)
        transform = transform @ mi.ScalarTransform4f().rotate([0.0, 1.0, 0.0], 180.0)
    return {"type": "rectangle", "to_world": transform,
            "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.5, 0.5, 0.5]}}}


def _scene(*shapes: dict) -> dict:
    import mitsuba as mi

    scene = {"type": "scene", "light": {"type": "constant"}}
    scene["eye"] = {"type": "perspective", "fov": 10.0, "to_world": mi.ScalarTransform4f().look_at(
        origin=[0, 0, 0], target=[0, 0, 1], up=[0, 1, 0]), "film": {"type": "hdrfilm", "width": 8,
                                                                  "height": 6}}
    for k, shape in enumerate(shapes):
        scene[f"shape{k}"] = shape
    return scene


def _plan(scene_dict: dict, width: int, height: int, pitch: float, **kwargs):
    from vrr.render import camera, load_scene

    loaded = load_scene(scene_dict)
    pose, _, near = camera.pose(loaded)
    return auto_margin(loaded, pose, width, height, pitch, near, **kwargs)


class TestMarginPx:
    def test_the_issue_case(self):
        # 6 mm pupil, 9 D: blur radius 3 mm · 9 D = 27 mrad = 92.8′ = 185.6 px at 0.5′, so
        # 186 px hold it, plus one for the bilinear splat
        assert margin_px(9.0, 6.0, 0.5) == 187
        assert margin_px(9.0, 6.0, 1.0) == 94  # 92.8 px at 1′
        assert margin_px(0.0, 8.0, 0.5) == 0

    def test_bad_values(self):
        with pytest.raises(ValueError, match="max_pupil_diameter_mm"):
            margin_px(1.0, 0.0, 0.5)
        with pytest.raises(ValueError, match="pitch_arcmin"):
            margin_px(1.0, 8.0, -1.0)

    def test_fitting_margin_bisects_the_simulation_estimate(self):
        from vrr.layered import estimate_memory_bytes

        needed = 120
        budget = estimate_memory_bytes((100 + 2 * 50, 80 + 2 * 50), 2 * needed + 1, "occlusion")
        assert fitting_margin_px(80, 100, needed, budget) == 50
        assert fitting_margin_px(80, 100, needed, 10 * budget) == needed
        assert fitting_margin_px(80, 100, needed, 1.0) == -1


class TestAutoMargin:
    def test_card_over_wall(self, variant):
        # a card at 0.5 m (2 D) over a wall at 2 m (0.5 D); the eye's sharp vergence may lie
        # anywhere in 0 … 10 D, so the largest defocus is max(2, 10 − 0.5) = 9.5 D through 8 mm
        scene = _scene(_rectangle(0.5, 0.002), _rectangle(2.0, 5.0))
        plan = _plan(scene, 40, 30, 2.0)
        assert plan.near_dpt == pytest.approx(2.0, rel=1e-5)
        assert plan.far_dpt == pytest.approx(0.5, rel=1e-5)
        assert plan.overscan_px == plan.needed_px == margin_px(9.5, DEFAULT_MAX_PUPIL_MM, 2.0)
        assert plan.reason == "" and plan.describe().startswith(f"auto: {plan.overscan_px} px")
        smaller = _plan(scene, 40, 30, 2.0, max_pupil_diameter_mm=4.0)
        assert smaller.overscan_px == margin_px(9.5, 4.0, 2.0) < plan.overscan_px

    def test_one_wall_and_a_wall_nearer_than_max_dpt(self, variant):
        # a chart-like wall at 1 m seen by an eye focused at 0.1 m: 9 D of defocus
        wall = _plan(_scene(_rectangle(1.0, 5.0)), 40, 30, 2.0)
        assert wall.overscan_px == margin_px(MAX_DPT - 1.0, DEFAULT_MAX_PUPIL_MM, 2.0)
        near = _plan(_scene(_rectangle(0.05, 5.0)), 20, 16, 30.0)  # 20 D, nearer than 0.1 m
        assert near.near_dpt == near.far_dpt == MAX_DPT
        assert near.overscan_px == margin_px(MAX_DPT, DEFAULT_MAX_PUPIL_MM, 30.0)

    def test_ground_below_the_frame_is_probed(self, variant):
        # the eye 1 cm above a ground plane that meets a wall at 0.12 m (8.33 D): the wall
        # fills the view above 4.76° below the axis, the ground below it comes nearer. A frame
        # 300 rows of 1′ high below the centre shows ground down to tan θ = 300 tan 1′, 8.73 D;
        # that blur (122 px) reaches rows whose ground is nearer than 0.1 m, so the probe of
        # frame + margin finds the 10 D bound and the margin holds 10 D (139 px at 1′)
        h, pitch = 0.01, 1.0
        scene = _scene(_rectangle(0.5, 1.0, y=-h, ground=True), _rectangle(0.12, 1.0))
        plan = _plan(scene, 40, 600, pitch)
        frame_only = (300 * math.tan(pitch * math.pi / 10800)) / h
        assert plan.far_dpt == pytest.approx(1 / 0.12, rel=1e-4)
        assert margin_px(frame_only, DEFAULT_MAX_PUPIL_MM, pitch) == 122
        assert plan.near_dpt == MAX_DPT
        assert plan.overscan_px == margin_px(MAX_DPT, DEFAULT_MAX_PUPIL_MM, pitch) == 139

    def test_capped_by_the_memory_budget_with_a_warning(self, variant, monkeypatch):
        from vrr.layered import estimate_memory_bytes

        scene = _scene(_rectangle(0.5, 0.002), _rectangle(2.0, 5.0))
        needed = margin_px(9.5, DEFAULT_MAX_PUPIL_MM, 2.0)
        # a budget that holds the simulation with half the margin, not with all of it
        half = estimate_memory_bytes((30 + needed, 40 + needed), 2 * needed + 1, "occlusion")
        monkeypatch.setenv("VRR_MEMORY_GB", repr(half / 2**30))
        with pytest.warns(UserWarning, match="memory budget") as record:
            plan = _plan(scene, 40, 30, 2.0)
        assert record[0].filename == __file__
        assert plan.needed_px == needed and plan.overscan_px == needed // 2
        assert "capped" in plan.reason


class TestRenderScene:
    def test_auto_renders_and_records_the_margin(self, variant, tmp_path):
        from vrr.render import render_scene

        scene = _scene(_rectangle(0.5, 0.002), _rectangle(2.0, 5.0))
        result = render_scene(scene, tmp_path / "a.exr", width=16, height=12, pitch_arcmin=4.0,
                              spp=1, overscan_px="auto", variant=variant)
        m = margin_px(9.5, DEFAULT_MAX_PUPIL_MM, 4.0)
        assert result.overscan_px == m and result.rgb.shape == (12 + 2 * m, 16 + 2 * m, 3)
        _, _, window = read_exr(tmp_path / "a.exr", with_window=True)
        assert (window.x, window.y, window.width, window.height) == (m, m, 16, 12)
        assert read_exr_attributes(tmp_path / "a.exr")["vrr.overscan"].startswith(f"auto: {m} px")
        seen = render_scene(scene, width=16, height=12, pitch_arcmin=4.0, spp=1, overscan_px="auto",
                            focus_distance_m=1.0, variant=variant)
        assert seen.overscan_px == 0 and "ray-traced eye" in seen.attributes["vrr.overscan"]
        with pytest.raises(ValueError, match="overscan_px"):
            render_scene(scene, overscan_px="wide", variant=variant)
        with pytest.raises(ValueError, match="max_pupil_diameter_mm"):
            render_scene(scene, overscan_px="auto", max_pupil_diameter_mm=0.0, variant=variant)


class TestCommandLine:
    def test_auto_is_the_default_and_zero_keeps_none(self, variant, tmp_path, monkeypatch, capsys):
        from vrr.cli import main

        monkeypatch.chdir(tmp_path)
        common = ["--width", "32", "--height", "24", "--spp", "1", "--pitch", "4",
                  "--variant", variant]
        assert main(["render", "cubes", "-o", "auto.exr", *common]) == 0
        assert "overscan auto:" in capsys.readouterr().err
        _, _, window = read_exr(tmp_path / "auto.exr", with_window=True)
        # the cubes: nearest face at 0.1 m (10 D), so the whole 0 … 10 D of defocus
        assert window.x == margin_px(10.0, DEFAULT_MAX_PUPIL_MM, 4.0)
        assert main(["render", "cubes", "-o", "small.exr", "--max-pupil", "4", *common]) == 0
        assert read_exr(tmp_path / "small.exr", with_window=True)[2].x < window.x
        assert main(["render", "cubes", "-o", "none.exr", "--overscan", "0", *common]) == 0
        none = read_exr(tmp_path / "none.exr", with_window=True)[2]
        assert none.x == 0 and "vrr.overscan" not in read_exr_attributes(tmp_path / "none.exr")
        capsys.readouterr()
        with pytest.raises(SystemExit) as exit_:  # argparse's own usage error
            main(["render", "cubes", "-o", "x.exr", "--overscan", "wide"])
        assert exit_.value.code == 2 and "--overscan" in capsys.readouterr().err
        assert main(["render", "cubes", "-o", "x.exr", "--overscan", "3", "--max-pupil", "4"]) == 2
        assert "--max-pupil" in capsys.readouterr().err
        assert not (tmp_path / "x.exr").exists()
        assert np.isfinite(read_exr(tmp_path / "auto.exr")[0]).all()
