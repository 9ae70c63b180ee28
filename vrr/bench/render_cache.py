"""Renders the benchmarks reuse, cached on disk: a rerun of ``vrr bench`` does not re-render.

A render is named by the keyword arguments of :func:`vrr.render.render_scene` (and the scene
file's text, so an edited scene is rendered again). Its layers, targets and the wall time it
took are kept in one ``.npz`` per render under the cache folder, written atomically; the time is
the one measured when it was rendered (a benchmark quotes it as the cost of rendering).
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["CachedRender", "cached_render", "render_key"]


@dataclass(frozen=True)
class CachedRender:
    """What :func:`cached_render` returns: the render's layers, targets and original cost."""

    layers: list  #: [(rgb (H, W, 3) float32, depth_m (H, W) float32), ...], front to back
    targets: dict  #: named focus targets of the scene, m
    seconds: float  #: wall time of the render when it was made
    cached: bool  #: whether it came from the cache
    #: the colour's estimated noise, dB PSNR against converged as displayed
    #: (:mod:`vrr.render.noise`); ``None`` for a render cached before vrr estimated it
    noise_db: float | None = None

    @property
    def rgb(self) -> np.ndarray:
        return self.layers[0][0]


def render_key(scene: str | Path, options: dict[str, Any]) -> str:
    """Key of a render: hash of the scene's text (or name) and the render options."""
    from vrr.resources import scene_path

    text = Path(scene_path(str(scene))).read_text(encoding="utf-8")
    blob = json.dumps({"scene": text, "options": options}, sort_keys=True, default=repr)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def cached_render(cache_dir: str | Path, label: str, scene: str | Path, **options) -> CachedRender:
    """:func:`vrr.render.render_scene` of ``scene`` with ``options``, from ``cache_dir`` if there.

    ``label`` only makes the file name readable (``<label>-<key>.npz``).
    """
    from vrr.io.atomic import atomic_path

    folder = Path(cache_dir)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{label}-{render_key(scene, options)}.npz"
    if path.is_file():
        with np.load(path) as data:
            count = int(data["count"])
            layers = [(data[f"rgb{k}"], data[f"depth{k}"]) for k in range(count)]
            noise = float(data["noise_db"]) if "noise_db" in data.files else float("nan")
            return CachedRender(layers, json.loads(str(data["targets"])), float(data["seconds"]),
                                True, None if np.isnan(noise) else noise)
    from vrr.render import render_scene

    start = time.perf_counter()
    result = render_scene(str(scene), progress=False, **options)
    seconds = time.perf_counter() - start
    arrays = {"count": np.array(len(result.layers)), "seconds": np.array(seconds),
              "targets": np.array(json.dumps(result.targets)),
              "noise_db": np.array(np.nan if result.noise is None else result.noise.psnr_db)}
    for k, (rgb, depth) in enumerate(result.layers):
        arrays[f"rgb{k}"], arrays[f"depth{k}"] = rgb, depth
    with atomic_path(path) as temp, open(temp, "wb") as handle:
        np.savez(handle, **arrays)
    return CachedRender(list(result.layers), dict(result.targets), seconds, False,
                        None if result.noise is None else result.noise.psnr_db)
