"""One frame of a sweep, as a worker computes it: simulate, score against the sharp input, encode.

A worker gets the scene (:class:`SceneInput`, sent once per worker) and a small
:class:`~vrr.sweeps.tasks.FrameTask`, and returns a :class:`FrameResult`: the encoded file's
bytes (PNG or EXR, encoded on the worker) and the frame's metrics. It writes nothing on the
worker's disk except a temporary file it removes; the client writes the bytes atomically. So a
worker needs no access to the inputs or the output folder, and a worker that dies leaves
nothing behind.

The simulation is ``vrr simulate``'s own, :func:`vrr.layered.exr_frame.simulate_frame` with the
command's defaults (:data:`SIMULATE_SETTINGS`: every depth-peeled layer the EXR holds, the
EXR's pitch and overscan margin, planes up to the nearest depth present), so a frame is the
command's to the bit and its
PSFs come from vrr's PSF cache: in memory per worker process, and on disk in the folder
``VRR_PSF_CACHE`` names (shared when the workers share that folder). PNG frames are encoded as
``vrr simulate`` does by default (exposure 0, highlights clipped, 8 bits); EXR frames are linear
with the input's first-surface depth as ``Z``. PSNR and SSIM are those of
:func:`vrr.quality.display_scores` against the sharp input frame.
"""

from __future__ import annotations

import hashlib
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from vrr.io.exr import ExrWindow

if TYPE_CHECKING:
    from vrr.sweeps.tasks import FrameTask

__all__ = ["SIMULATE_SETTINGS", "PNG_SETTINGS", "SceneInput", "FrameResult", "read_scene",
           "render_frame"]

#: :func:`vrr.simulate` options of every sweep frame (part of each frame's content key;
#: ``scatter``: the eye's own intraocular scatter, on for an eye with an age or a log s).
SIMULATE_SETTINGS = {"step_dpt": "auto", "max_dpt": "auto", "compositing": "occlusion",
                     "method": "auto", "layers": "all", "scatter": "eye"}
#: :func:`vrr.io.png.write_png` options of PNG frames (part of the key).
PNG_SETTINGS = {"exposure_ev": 0.0, "tone": "clip", "bits": 8}
_CHUNK = 1 << 20


@dataclass(frozen=True, eq=False)
class SceneInput:
    """An input EXR in memory: what every frame of it needs, sent to each worker once."""

    path: str
    digest: str  #: SHA-256 of the file's bytes (the content the frames are keyed by)
    layers: list[tuple[np.ndarray, np.ndarray]] = field(repr=False)
    window: ExrWindow
    targets: dict[str, float]
    pitch_arcmin: float
    units: str = ""  #: what the colour is in (``vrr.units``: ``cd/m^2`` for the night road)
    #: the input's view shift (``vrr.view_shift_arcmin``, ``vrr render --line-of-sight``)
    view_shift_arcmin: tuple[float, float] | None = None

    @property
    def nbytes(self) -> int:
        return sum(rgb.nbytes + depth.nbytes for rgb, depth in self.layers)


@dataclass(frozen=True)
class FrameResult:
    """What a worker sends back for one frame."""

    data: bytes | None  #: the encoded file (None when the frame failed)
    seconds: float
    psnr_db: float | None
    ssim: float | None
    warnings: tuple[str, ...]
    error: str | None  #: the message of a ``ValueError`` / ``MemoryError``, else None


def file_digest(path: str | Path) -> str:
    """SHA-256 of a file's bytes, hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        while chunk := handle.read(_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def read_scene(path: str | Path) -> SceneInput:
    """Read an input EXR (every layer, the frame window, targets and pitch) and hash it."""
    from vrr.io.exr import (
        file_view_shift_arcmin,
        read_exr_attributes,
        read_exr_targets,
        read_layers,
    )

    layers, window = read_layers(path, with_window=True)
    attributes = read_exr_attributes(path)
    return SceneInput(str(path), file_digest(path), layers, window, read_exr_targets(path),
                      float(attributes.get("vrr.pitch_arcmin", 0.5)),
                      attributes.get("vrr.units", ""),
                      file_view_shift_arcmin(attributes))


def render_frame(scene: SceneInput, task: FrameTask) -> FrameResult:
    """Simulate, score and encode one frame (module notes); user errors become ``error``."""
    from vrr.layered.exr_frame import simulate_frame
    from vrr.quality import display_scores

    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            frame = simulate_frame(
                scene.layers, scene.window, task.eye, focus_distance_m=task.focus_m,
                pitch_arcmin=scene.pitch_arcmin, step_dpt=SIMULATE_SETTINGS["step_dpt"],
                max_dpt=SIMULATE_SETTINGS["max_dpt"],
                compositing=SIMULATE_SETTINGS["compositing"], method=SIMULATE_SETTINGS["method"],
                progress=False, view_shift_arcmin=scene.view_shift_arcmin,
            )
            rgb = scene.layers[0][0]
            psnr, ssim = display_scores(frame, scene.window.crop(rgb))
            data = _encode(frame, scene, task)
        except (ValueError, MemoryError) as exc:
            return FrameResult(None, time.perf_counter() - start, None, None,
                               _messages(caught), f"{type(exc).__name__}: {exc}")
    return FrameResult(data, time.perf_counter() - start, psnr, ssim, _messages(caught), None)


def _messages(caught: list[warnings.WarningMessage]) -> tuple[str, ...]:
    return tuple(dict.fromkeys(str(w.message) for w in caught))


def _encode(frame: np.ndarray, scene: SceneInput, task: FrameTask) -> bytes:
    from vrr.io.exr import write_exr
    from vrr.io.png import write_png

    suffix = Path(task.output).suffix
    with tempfile.TemporaryDirectory(prefix="vrr-frame-") as folder:
        path = Path(folder) / f"frame{suffix}"
        if suffix == ".png":
            write_png(path, frame, **PNG_SETTINGS)
        else:
            write_exr(path, frame, scene.window.crop(scene.layers[0][1]), attributes={
                "vrr.source": scene.path, "vrr.eye": task.eye_label,
                "vrr.focus_m": repr(task.focus_m), "vrr.pitch_arcmin": repr(scene.pitch_arcmin),
                "vrr.compositing": SIMULATE_SETTINGS["compositing"],
                "vrr.depth": "input first-surface z-depth (m)",
            })
        return path.read_bytes()
