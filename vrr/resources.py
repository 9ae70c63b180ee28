"""The data vrr ships inside the package: eye presets, scenes and meshes (``vrr/data/``).

Read with :mod:`importlib.resources`, so a plain (non-editable) install finds them from any
folder. The repository's top-level ``scenes/`` and ``assets/eyes``, ``assets/meshes`` are links to
these folders, kept for people browsing the source.

* ``eyes/NAME.toml``: the presets (``vrr eye list``), loaded by name with ``vrr.load_eye``.
* ``scenes/NAME.xml``: the bundled Mitsuba scenes, rendered by name (``vrr render road``).
* ``meshes/letter_X.ply``: the letter meshes the scenes use (``../meshes/`` from a scene).
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

__all__ = [
    "data_dir",
    "presets_dir",
    "preset_names",
    "scenes_dir",
    "scene_names",
    "meshes_dir",
    "scene_path",
]


def data_dir() -> Path:
    """The package's ``data`` folder (a real folder: vrr is installed unzipped)."""
    return Path(str(resources.files("vrr") / "data"))


def presets_dir() -> Path:
    """Folder of the bundled eye presets."""
    return data_dir() / "eyes"


def scenes_dir() -> Path:
    """Folder of the bundled scenes."""
    return data_dir() / "scenes"


def meshes_dir() -> Path:
    """Folder of the bundled meshes (letters)."""
    return data_dir() / "meshes"


def _names(folder: Path, suffix: str) -> list[str]:
    return sorted(p.stem for p in folder.glob(f"*{suffix}")) if folder.is_dir() else []


def preset_names() -> list[str]:
    """Names of the bundled eye presets."""
    return _names(presets_dir(), ".toml")


def scene_names() -> list[str]:
    """Names of the bundled scenes (``road``, ``cubes``, ``chart``)."""
    return _names(scenes_dir(), ".xml")


def scene_path(scene: str | os.PathLike[str]) -> Path:
    """A scene XML file: ``scene`` itself when that file exists, else a bundled scene by name.

    ``"road"`` (or ``"road.xml"``) names the bundled road unless a file of that name exists in
    the current folder; a path to your own XML is used as given.

    Raises
    ------
    FileNotFoundError
        If ``scene`` is neither an existing file nor a bundled scene's name (the message lists
        the bundled scenes).
    """
    path = Path(scene)
    if path.is_file():
        return path
    if path.parent == Path(".") and path.suffix in ("", ".xml"):
        bundled = scenes_dir() / f"{path.stem}.xml"
        if bundled.is_file():
            return bundled
    names = ", ".join(scene_names()) or "none"
    raise FileNotFoundError(
        f"scene {str(scene)!r} is neither a file nor a bundled scene (bundled: {names})"
    )
