"""The main job end to end, on a tiny frame: render, simulate, write PNGs and a contact sheet."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from vrr.cli.demo import run_demo


@pytest.mark.slow
def test_demo_runs_end_to_end(tmp_path):
    paths = run_demo(tmp_path, [("myope-2d", "inf")], width=96, height=72, spp=4)
    assert [p.name for p in paths] == ["road_sharp.png", "road_myope-2d_inf.png", "demo.png"]
    sharp = np.asarray(Image.open(paths[0]), dtype=np.float64)
    seen = np.asarray(Image.open(paths[1]), dtype=np.float64)
    assert sharp.shape == seen.shape == (72, 96, 3)
    # a -2 D myope looking at the distant road blurs it: less local contrast than the render
    def contrast(image):
        return np.abs(np.diff(image, axis=1)).mean()
    assert contrast(seen) < 0.8 * contrast(sharp)
    assert (tmp_path / "road.exr").stat().st_size > 0


def test_demo_rejects_bad_views():
    from vrr.cli import main

    assert main(["demo", "--view", "typical-6mm"]) == 2
    assert main(["demo", "--view", "nobody@inf", "-o", "/nonexistent/x"]) == 2
