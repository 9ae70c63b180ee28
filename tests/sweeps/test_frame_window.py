"""A sweep frame of an input with an overscan margin is ``vrr simulate``'s frame (issue 24, 1)."""

from __future__ import annotations

import numpy as np

import vrr
from tests.helpers import texture, write_text
from vrr.cli import main
from vrr.io.exr import format_targets
from vrr.sweeps import plan_sweep, read_spec
from vrr.sweeps.frame import render_frame
from vrr.sweeps.records import store_frame

#: Frame and margin, px, at 1' per pixel: the 3 mm eye focused at 2 m sees the card at 0.3 m
#: 2.8 D out of focus, a blur radius of 0.5 * 3 mm * 2.8 D = 4.3 mrad = 14.6', within the margin.
HEIGHT, WIDTH, MARGIN = 24, 32, 20

SPEC = """
inputs = ["card.exr"]
eyes = ["emmetrope"]
focus = [2.0]
pupils_mm = [3.0]
format = "exr"
"""


def _card_over_wall(path, rng):
    """A flat card at 0.3 m over the left half of a textured wall at 2 m, one layer (so what the
    card hides is filled, which depends on the window the engine works on)."""
    h, w = HEIGHT + 2 * MARGIN, WIDTH + 2 * MARGIN
    wall = 0.2 + 0.7 * texture(rng, (h, w))
    card = np.arange(w)[None, :] < w // 2
    rgb = np.where(card[..., None], np.float32(0.9), wall).astype(np.float32)
    depth = np.where(card, 0.3, 2.0) * np.ones((h, 1), np.float32)
    return vrr.write_exr(path, rgb, depth.astype(np.float32), overscan_px=MARGIN, attributes={
        "vrr.targets": format_targets({"wall": 2.0}), "vrr.pitch_arcmin": "1"})


def test_a_sweep_frame_is_vrr_simulates_frame_and_knows_the_margin(tmp_path, rng, capsys):
    _card_over_wall(tmp_path / "card.exr", rng)
    spec = write_text(tmp_path, SPEC, "study.toml")
    plan = plan_sweep(read_spec(spec), tmp_path / "out")
    (task,) = plan.tasks
    result = render_frame(plan.scenes[task.input_index], task)
    assert result.error is None
    # the margin covers the blur: no border is approximate, and the row must not say one is
    assert not [w for w in result.warnings if "approximate" in w], result.warnings
    store_frame(plan.out_dir, task, result)
    frame, _ = vrr.read_exr(plan.out_dir / task.output)

    single = tmp_path / "single.exr"
    assert main(["simulate", str(tmp_path / "card.exr"), "--eye", "emmetrope", "--pupil", "3",
                 "--focus", "2", "-o", str(single)]) == 0
    assert "approximate" not in capsys.readouterr().err
    expected, _ = vrr.read_exr(single)
    assert frame.shape == (HEIGHT, WIDTH, 3)
    np.testing.assert_array_equal(frame, expected)  # one code path: bit for bit
