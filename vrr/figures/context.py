"""What every figure is made with: its size, output folder, cache, progress lines and timings.

A figure module asks its :class:`FigureContext` for renders (:meth:`~FigureContext.render`,
pinhole with depth-peeled layers; :meth:`~FigureContext.ray_traced`, through the ray-traced
eye) and for what an eye sees of one (:meth:`~FigureContext.see`, :func:`vrr.simulate`). Each
step prints one progress line on stderr and adds its wall time to :class:`Timings`: rendering,
PSFs (with the simulation's set-up) and blur (the planes' convolution and compositing, as
:func:`vrr.simulate` reports them through ``on_plane``).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import numpy.typing as npt

from vrr.figures.cache import FigureCache
from vrr.figures.sizes import FigureSize
from vrr.optics.eye import Eye
from vrr.resources import scene_path

__all__ = ["FigureContext", "Render", "Timings", "NATIVE_FRAMES", "view_label"]

#: Native frame of each bundled scene at 0.5′ per pixel (width, height), as their films say.
NATIVE_FRAMES = {"road": (1024, 768), "cubes": (640, 480), "chart": (640, 480)}


@dataclass
class Timings:
    """Wall time spent, seconds, by kind of work."""

    render_s: float = 0.0
    psf_s: float = 0.0
    blur_s: float = 0.0
    other_s: float = 0.0

    @property
    def total_s(self) -> float:
        return self.render_s + self.psf_s + self.blur_s + self.other_s

    def add(self, other: Timings) -> None:
        self.render_s += other.render_s
        self.psf_s += other.psf_s
        self.blur_s += other.blur_s
        self.other_s += other.other_s

    def line(self) -> str:
        return (f"{self.total_s:.1f} s: rendering {self.render_s:.1f} s, PSFs {self.psf_s:.1f} s, "
                f"blur {self.blur_s:.1f} s, plots and files {self.other_s:.1f} s")


@dataclass
class Render:
    """One render: layers front to back ``[(rgb, depth_m), ...]``, targets, pitch, label."""

    layers: list[tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]]
    targets: dict[str, float]
    pitch_arcmin: float
    path: Path | None = None
    #: The colour's estimated noise, dB PSNR against converged as displayed
    #: (:mod:`vrr.render.noise`); ``None`` where the render did not record one.
    noise_db: float | None = None

    @property
    def rgb(self) -> npt.NDArray[np.float32]:
        return self.layers[0][0]

    @property
    def depth_m(self) -> npt.NDArray[np.float32]:
        return self.layers[0][1]


def view_label(eye: Eye, focus: str, mode: str) -> str:
    """A panel title: eye, pupil, focus and mode (every panel of every figure says all four)."""
    return f"{eye.name or 'eye'}, {eye.pupil_diameter_mm:g} mm pupil\nfocus {focus}, {mode}"


def _channel_kernels(eye: Eye, pitch_arcmin: float, method: str, wavelengths: int):
    """:func:`vrr.psf_rgb` with ``wavelengths`` per channel, as a ``kernels`` provider."""
    import vrr

    def kernels(defocus_dpt: float) -> npt.NDArray[np.float64]:
        return np.asarray(vrr.psf_rgb(eye, defocus_dpt=defocus_dpt, pitch_arcmin=pitch_arcmin,
                                      method=method, n_wavelengths=wavelengths), dtype=np.float64)

    return kernels


@dataclass
class FigureContext:
    """Size, output folder, cache and bookkeeping of one ``vrr figure`` run."""

    size: FigureSize
    out: Path
    cache: FigureCache
    seed: int = 0
    stream: TextIO | None = field(default_factory=lambda: sys.stderr)
    progress: bool | None = None
    timings: Timings = field(default_factory=Timings)
    figure: str = ""

    def say(self, text: str) -> None:
        """One progress line on ``stream`` (``None``: silent)."""
        if self.stream is not None:
            print(f"[{self.figure or 'figure'}] {text}", file=self.stream, flush=True)

    def folder(self) -> Path:
        """This figure's panel folder (created)."""
        path = self.out / self.figure
        path.mkdir(parents=True, exist_ok=True)
        return path

    # ------------------------------------------------------------------ renders
    def render(self, scene: str, *, layers: int = 2, **params: Any) -> Render:
        """A pinhole render of a bundled scene at this size (colour, depth, peeled layers)."""
        return self._render(scene, layers=layers, spp=self.size.spp, **params)

    def ray_traced(self, scene: str, *, eye: str, focus_distance_m: float,
                   **options: Any) -> Render:
        """A render through the ray-traced eye (``vrr_eye`` sensor) at ``truth_spp``."""
        return self._render(scene, layers=1, spp=self.size.truth_spp, eye=eye,
                            focus_distance_m=focus_distance_m, **options)

    def _render(self, scene: str, **arguments: Any) -> Render:
        import vrr
        from vrr.io.exr import read_exr_attributes, read_exr_targets

        path = scene_path(scene)
        width, height = self.size.frame(NATIVE_FRAMES[scene])
        arguments = dict(arguments, width=width, height=height,
                         pitch_arcmin=self.size.pitch_arcmin, seed=self.seed)
        kept = self.cache.render_path(path, arguments)
        what = f"{scene} {width}x{height} at {self.size.pitch_arcmin:g}′, {arguments['spp']} spp"
        if "eye" in arguments:
            what += f", ray-traced eye {arguments['eye']}"
        if kept is not None and kept.is_file():
            self.say(f"render {what}: from the cache")
            noise = read_exr_attributes(kept).get("vrr.noise_psnr_db")
            return Render(vrr.read_layers(kept), read_exr_targets(kept), self.size.pitch_arcmin,
                          kept, None if noise is None else float(noise))
        started = time.perf_counter()
        result = vrr.render_scene(path, kept, progress=self.progress, **arguments)
        seconds = time.perf_counter() - started
        self.timings.render_s += seconds
        self.say(f"render {what}: {seconds:.1f} s")
        return Render(result.layers, dict(result.targets), self.size.pitch_arcmin, kept,
                      None if result.noise is None else result.noise.psnr_db)

    # ------------------------------------------------------------------ simulation
    def see(
        self,
        render: Render,
        eye: Eye,
        focus: str,
        *,
        compositing: str = "occlusion",
        method: str = "auto",
        behind: bool = True,
        kernels=None,
    ) -> npt.NDArray[np.float32]:
        """What ``eye`` sees of ``render`` focusing at ``focus`` (metres, ``inf`` or a target).

        Planes are ``size.step_dpt`` apart; ``kernels`` replaces the engine's ``psf_rgb`` as in
        :func:`vrr.simulate`.
        """
        import vrr
        from vrr.checks import parse_focus

        focus_m = parse_focus(focus, render.targets, name=f"focus {focus!r}")
        if kernels is None and self.size.wavelengths_per_channel is not None:
            kernels = _channel_kernels(eye, render.pitch_arcmin, method,
                                       self.size.wavelengths_per_channel)
        blur = []
        started = time.perf_counter()
        seen = vrr.simulate(
            render.rgb, render.depth_m, eye, focus_distance_m=focus_m,
            pitch_arcmin=render.pitch_arcmin, step_dpt=self.size.step_dpt,
            compositing=compositing, method=method, kernels=kernels,
            behind=render.layers[1:] if behind and compositing == "occlusion" else None,
            progress=self.progress, on_plane=lambda record: blur.append(record.seconds),
        )
        seconds = time.perf_counter() - started
        self.timings.blur_s += sum(blur)
        self.timings.psf_s += seconds - sum(blur)
        shown = "inf" if math.isinf(focus_m) else f"{focus_m:.3g} m"
        if focus in render.targets:
            shown = f"{focus} ({shown})"
        self.say(f"{eye.name}, {eye.pupil_diameter_mm:g} mm, focus {shown}, "
                 f"{compositing}: {seconds:.1f} s (blur {sum(blur):.1f} s)")
        return seen
