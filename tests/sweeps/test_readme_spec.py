"""The docs' sweep spec plans as written (issue 24: 3): its 5 mm pupils are taken for the 4 mm
aberration-free and prescription eyes, and its "pop/" folder and focus targets are found.

The spec is the block the docs mark ``<!-- test-file: study.toml -->`` (README.md or a docs/
page); running its 24 frames takes minutes, so the docs' sweep commands are marked skip-test and
this test plans the same spec on a small input with the road's targets.
"""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from tests.helpers import texture
from tests.test_doc_examples import BLOCKS
from vrr.cli import main
from vrr.io.exr import format_targets
from vrr.sweeps import plan_sweep, read_spec


def test_the_docs_sweep_spec_plans_every_frame(tmp_path, rng):
    specs = [b for b in BLOCKS if b.file == "study.toml"]
    if not specs:
        pytest.skip("no docs block is marked <!-- test-file: study.toml -->")
    spec = tmp_path / "study.toml"
    spec.write_text(specs[0].code, encoding="utf-8")
    depth = np.full((12, 16), 3.0, np.float32)
    vrr.write_exr(tmp_path / "road.exr", texture(rng, (12, 16)), depth, attributes={
        "vrr.targets": format_targets({"20/20": 3.61, "20/160": 0.451}),
        "vrr.pitch_arcmin": "0.5"})
    assert main(["eye", "population", "2", "--seed", "1", "-o", str(tmp_path / "pop")]) == 0
    parsed = read_spec(spec)
    plan = plan_sweep(parsed, tmp_path / "out")  # raised "viewing pupil 5 mm is larger" before
    eyes = {t.eye_label for t in plan.tasks}
    assert {"emmetrope", "myope-2d"} <= eyes and len(eyes) == 4
    assert len(plan.tasks) == len(parsed.inputs) * 4 * len(parsed.focus) * len(parsed.pupils_mm)
    assert {t.pupil_mm for t in plan.tasks} == {3.0, 5.0}
