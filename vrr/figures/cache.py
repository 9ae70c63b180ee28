"""What figures keep between runs: renders (one EXR per scene and setting) and the PSF cache.

A render is stored as ``renders/<key>.exr`` under the cache folder, where the key hashes vrr's
version, the scene file's bytes and every argument of :func:`vrr.render_scene`, so a changed
scene or setting renders again and an unchanged one is read back. PSFs go to the engine's own
disk cache (``$VRR_PSF_CACHE``), pointed at ``psf/`` under the same folder unless the user has
set it: its keys are the engine's (:class:`vrr.PSFRequest`), so figures never decide when a
PSF is stale.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from vrr.pointspread.cache import ENV_CACHE_DIR, cache_folder

__all__ = ["FigureCache", "PSF_CACHE_ENV"]

#: The engine's environment variable for its on-disk PSF cache.
PSF_CACHE_ENV = ENV_CACHE_DIR


class FigureCache:
    """Renders and PSFs under one folder (``None``: nothing kept, every render made afresh)."""

    def __init__(self, folder: str | os.PathLike[str] | None) -> None:
        self.folder = None if folder is None else Path(folder)

    def render_path(self, scene: Path, arguments: dict[str, Any]) -> Path | None:
        """Where the render of ``scene`` with ``arguments`` is (or will be) kept."""
        if self.folder is None:
            return None
        import vrr

        text = json.dumps(
            {"vrr": vrr.__version__, "scene": scene.name, "arguments": arguments},
            sort_keys=True, default=repr,
        )
        digest = hashlib.sha256(text.encode() + scene.read_bytes()).hexdigest()[:20]
        folder = self.folder / "renders"
        folder.mkdir(parents=True, exist_ok=True)
        return folder / f"{scene.stem}-{digest}.exr"

    @contextlib.contextmanager
    def psfs(self) -> Iterator[None]:
        """Within the block the engine keeps PSFs on disk here (unless ``$VRR_PSF_CACHE`` is
        set)."""
        if self.folder is None or os.environ.get(PSF_CACHE_ENV, "").strip():
            yield
            return
        folder = self.folder / "psf"
        folder.mkdir(parents=True, exist_ok=True)
        with cache_folder(folder):
            yield
