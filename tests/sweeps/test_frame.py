"""One sweep frame, made in-process: the same pixels as vrr.simulate, scores and optics checked."""

from __future__ import annotations

import math

import numpy as np

import vrr
from vrr.optics.strehl import marechal_strehl
from vrr.quality import display_scores
from vrr.sweeps import plan_sweep, read_spec
from vrr.sweeps.frame import render_frame
from vrr.sweeps.records import store_frame

#: The tiny spec's SA eye: c(4,0) = 0.1 µm over 6 mm, viewed through 3 mm. Restricting Z(4,0)
#: to the inner disk of radius ratio s gives s^4 Z(4,0) plus defocus and piston only, so the
#: higher-order RMS is exactly 0.1 s^4 (s = 1/2).
SA_HO_RMS_UM = 0.1 / 16
#: Maréchal's exp(-(2π σ/λ)^2) differs from the exact Strehl by O((2π σ/λ)^4) ≈ 2.5e-5 here.
MARECHAL_TOL = 1e-4


def test_a_frame_is_what_vrr_simulate_gives_and_its_row_says_so(tiny_spec, tmp_path):
    plan = plan_sweep(read_spec(tiny_spec), tmp_path / "out")
    assert len(plan.tasks) == 6 and len(plan.pending) == 6
    task = next(t for t in plan.tasks if t.eye_label == "sa" and t.focus == "near")
    assert task.focus_m == 0.5 and task.output == "frames/tiny/sa/3mm/near.exr"
    scene = plan.scenes[task.input_index]
    result = render_frame(scene, task)
    assert result.error is None
    # the tiny input has no margin, so the only warning a frame may record is the border's
    assert all(w.startswith("the outer ") and "are approximate" in w for w in result.warnings)
    row = store_frame(plan.out_dir, task, result)
    assert row["status"] == "done"

    rgb, depth = vrr.read_exr(tiny_spec.parent / "tiny.exr")
    eye = vrr.load_eye(tiny_spec.parent / "sa.toml", pupil_diameter_mm=3.0)
    expected = vrr.simulate(rgb, depth, eye, focus_distance_m=0.5, progress=False)
    frame, frame_depth = vrr.read_exr(plan.out_dir / task.output)
    np.testing.assert_array_equal(frame, expected)  # same code, same PSFs: bit for bit
    np.testing.assert_array_equal(frame_depth, depth)
    psnr, ssim = display_scores(expected, rgb)
    assert math.isclose(row["psnr_db"], psnr, abs_tol=1e-3)
    assert math.isclose(row["ssim"], ssim, abs_tol=1e-5)
    assert 0.0 < ssim < 1.0  # blurred: neither identical nor unrelated


def test_the_eyes_strehl_and_higher_order_rms_at_the_pupil(tiny_spec, tmp_path):
    plan = plan_sweep(read_spec(tiny_spec), tmp_path / "out")
    sa = next(t for t in plan.tasks if t.eye_label == "sa")
    assert math.isclose(sa.higher_order_rms_um, SA_HO_RMS_UM, rel_tol=1e-9)
    assert abs(sa.strehl - marechal_strehl(SA_HO_RMS_UM, 555.0)) < MARECHAL_TOL
    emmetrope = next(t for t in plan.tasks if t.eye_label == "emmetrope")
    assert emmetrope.higher_order_rms_um == 0.0
    assert math.isclose(emmetrope.strehl, 1.0, rel_tol=1e-12)


def test_a_frame_that_cannot_be_made_is_a_failed_row_not_a_file(tiny_spec, tmp_path, monkeypatch):
    plan = plan_sweep(read_spec(tiny_spec), tmp_path / "out")
    task = plan.tasks[0]
    monkeypatch.setenv("VRR_MEMORY_GB", "1e-9")  # every plan is refused by vrr.memory.require
    result = render_frame(plan.scenes[0], task)
    assert result.data is None and "MemoryBudgetError" in result.error
    row = store_frame(plan.out_dir, task, result)
    assert row["status"].startswith("failed: MemoryBudgetError")
    assert not (plan.out_dir / task.output).exists() and not (plan.out_dir / task.record).exists()
