"""The data inside the package: presets, scenes and meshes found by name from any folder."""

from __future__ import annotations

import fnmatch
import tomllib
from pathlib import Path

import pytest

from vrr import resources

REPO = Path(__file__).resolve().parents[1]


def test_bundled_names():
    assert set(resources.preset_names()) >= {
        "emmetrope", "myope-2d", "astigmatic", "lasik-night", "keratoconus", "typical-6mm",
        "presbyope-60",
    }
    assert resources.scene_names() == ["chart", "cubes", "night-road", "road"]
    assert {p.name for p in resources.meshes_dir().glob("*.ply")} >= {"letter_E.ply"}


def test_every_data_file_ships_in_the_wheel():
    """Each file under vrr/data matches a package-data pattern of pyproject.toml."""
    patterns = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"]["vrr"]
    files = [p.relative_to(REPO / "vrr").as_posix() for p in resources.data_dir().rglob("*")
             if p.is_file()]
    assert len(files) >= 7 + 3 + 11
    unshipped = [f for f in files if not any(fnmatch.fnmatch(f, pattern) for pattern in patterns)]
    assert unshipped == []


def test_scene_path_by_name_or_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert resources.scene_path("road") == resources.scenes_dir() / "road.xml"
    assert resources.scene_path("cubes.xml") == resources.scenes_dir() / "cubes.xml"
    mine = tmp_path / "road.xml"
    mine.write_text("<scene version='3.0.0'/>")
    assert resources.scene_path("road.xml") == Path("road.xml")  # a file here wins
    assert resources.scene_path(mine) == mine
    with pytest.raises(FileNotFoundError,
                       match=r"'nowhere' is neither a file nor a bundled "
                             r"scene \(bundled: chart, cubes, night-road, road\)"):
        resources.scene_path("nowhere")
    with pytest.raises(FileNotFoundError, match="bundled"):
        resources.scene_path("sub/road.xml")  # a path is never taken as a name
