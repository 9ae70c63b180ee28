"""A sweep's ``pupils_mm = ["auto"]``: each input's Watson & Yellott pupil, as --pupil auto."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vrr
from vrr.optics.pupil_size import luminance_cd_m2, unified_pupil_mm
from vrr.sweeps.spec import SweepSpec
from vrr.sweeps.tasks import plan_sweep


def _input(path, luminance, units):
    rgb = np.full((12, 16, 3), luminance, np.float32)
    rgb[3, 4] = 200.0 * luminance  # a lamp
    depth = np.full((12, 16), 5.0, np.float32)
    attributes = {"vrr.pitch_arcmin": "8.0", **({"vrr.units": units} if units else {})}
    vrr.write_exr(path, rgb, depth, attributes=attributes)
    return rgb


def test_auto_is_each_inputs_adapted_pupil_for_each_eyes_age(tmp_path):
    dim = _input(tmp_path / "dim.exr", 0.01, "cd/m^2")
    bright = _input(tmp_path / "bright.exr", 10.0, "cd/m^2")
    spec = SweepSpec.from_dict({"inputs": ["dim.exr", "bright.exr"],
                                "eyes": ["presbyope-60", "myope-2d"], "focus": ["inf"],
                                "pupils_mm": ["auto", 3.0]}, tmp_path)
    field = 12 * 16 * (8.0 / 60.0) ** 2
    with pytest.warns(UserWarning, match="larger than the eye's measured"):
        tasks = plan_sweep(spec, tmp_path / "out").tasks
    assert len(tasks) == 2 * 2 * 2
    auto = tasks[0::2]  # per input, per eye: "auto", then 3 mm
    assert all(t.pupil_mm == 3.0 for t in tasks[1::2])
    for task in auto:
        eye = vrr.load_eye(task.eye_label)
        rgb = dim if task.input_name == "dim" else bright
        want = min(unified_pupil_mm(float(luminance_cd_m2(rgb).mean()), field, eye.age_years),
                   eye.wavefront.pupil_diameter_mm)
        assert task.pupil_mm == math.floor(want * 100) / 100, task
        assert task.output.split("/")[3] == f"{task.pupil_mm:g}mm"
    pupil = {(t.input_name, t.eye_label): t.pupil_mm for t in auto}
    assert pupil["bright", "presbyope-60"] < pupil["dim", "presbyope-60"]


def test_auto_needs_an_input_in_cd_m2(tmp_path):
    _input(tmp_path / "plain.exr", 0.5, None)
    spec = SweepSpec.from_dict({"inputs": ["plain.exr"], "eyes": ["emmetrope"],
                                "focus": ["inf"], "pupils_mm": ["auto"]}, tmp_path)
    with pytest.raises(ValueError, match="input plain.exr is not in cd/m.2 .*give pupils_mm "
                                         "numbers"):
        plan_sweep(spec, tmp_path / "out")
    with pytest.raises(ValueError, match="must be a number or 'auto'"):
        SweepSpec.from_dict({"inputs": ["plain.exr"], "eyes": ["emmetrope"], "focus": ["inf"],
                             "pupils_mm": ["big"]}, tmp_path)
