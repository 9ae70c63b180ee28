"""``vrr simulate --subapertures auto|K``: passed to vrr.simulate, bad values refused."""

from __future__ import annotations

import numpy as np
import pytest

from tests.cli.test_simulate import scene_exr  # noqa: F401
from vrr.cli import main
from vrr.io.exr import read_exr


def test_subapertures_reach_simulate(scene_exr, tmp_path):  # noqa: F811
    path, _, _ = scene_exr
    common = ["simulate", str(path), "--eye", "astigmatic", "--pupil", "3", "--focus", "wall",
              "--method", "geometric"]
    outputs = {}
    for value in ("auto", "1", "2"):
        out = tmp_path / f"k{value}.exr"
        assert main([*common, "--subapertures", value, "-o", str(out)]) == 0
        outputs[value] = read_exr(out)[0]
    # the card over the wall, 2 D of astigmatism: auto takes cells, and 2 x 2 differs from 1
    assert not np.array_equal(outputs["1"], outputs["2"])
    assert not np.array_equal(outputs["auto"], outputs["1"])


@pytest.mark.parametrize("bad", ["0", "many", "-1"])
def test_bad_subapertures_are_refused(scene_exr, tmp_path, capsys, bad):  # noqa: F811
    path, _, _ = scene_exr
    with pytest.raises(SystemExit):
        main(["simulate", str(path), "--eye", "emmetrope", "--focus", "wall",
              "--subapertures", bad, "-o", str(tmp_path / "x.png")])
    assert "--subapertures" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()
