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
from typing import TYPE_CHECKING, Any, TextIO

import numpy as np
import numpy.typing as npt

from vrr.figures.cache import FigureCache
from vrr.figures.sizes import FigureSize
from vrr.optics.eye import Eye
from vrr.render.scene import RenderResult
from vrr.resources import scene_path

if TYPE_CHECKING:
    from vrr.figures.sheet import Panel

__all__ = ["FigureContext", "Render", "Timings", "NATIVE_FRAMES", "view_label"]

#: Native frame of each bundled scene at 0.5′ per pixel (width, height), as their films say.
NATIVE_FRAMES = {"road": (1024, 768), "cubes": (640, 480), "chart": (640, 480),
                 "night-road": (2560, 1440)}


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


#: One render of a figure, fresh or from the figure cache: what :func:`vrr.render_scene` returns
#: (figures render no overscan margin).
Render = RenderResult


def view_label(eye: Eye, focus: str, mode: str, *, focus_distance_m: float | None = None) -> str:
    """A panel title: eye, pupil, focus and mode (every panel of every figure says all four).

    With ``focus_distance_m`` (where the eye tries to focus, m), a third line says where it
    actually focuses when that differs by 0.01 D or more (a presbyope cannot reach a near
    target, a myope never sees infinity sharp): :meth:`vrr.Eye.in_focus_distance_m`.
    """
    label = f"{eye.name or 'eye'}, {eye.pupil_diameter_mm:g} mm pupil\nfocus {focus}, {mode}"
    if focus_distance_m is None:
        return label
    sharp = eye.in_focus_distance_m(focus_distance_m)
    if abs(1.0 / sharp - 1.0 / focus_distance_m) >= _FOCUS_SHOWN_DPT:
        label += f"\nbut sharp only at {distance_text(sharp)}"
    return label


def distance_text(distance_m: float) -> str:
    """``"infinity"`` or ``"0.451 m"``."""
    return "infinity" if math.isinf(distance_m) else f"{distance_m:.3g} m"


def _channel_kernels(eye: Eye, pitch_arcmin: float, method: str, wavelengths: int):
    """:func:`vrr.psf_rgb` with ``wavelengths`` per channel, as a ``kernels`` provider."""
    import vrr

    def kernels(defocus_dpt: float) -> npt.NDArray[np.float64]:
        return np.asarray(vrr.psf_rgb(eye, defocus_dpt=defocus_dpt, pitch_arcmin=pitch_arcmin,
                                      method=method, n_wavelengths=wavelengths), dtype=np.float64)

    return kernels


#: Smallest difference between the requested and the achieved focus a panel title shows, D.
_FOCUS_SHOWN_DPT = 0.01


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

    def sheet(self, panels: list[Panel], render: Render, *, title: str, detail: str = "",
              columns: int = 4, scope: str = "Optics") -> Path:
        """This figure's contact sheet ``out/<figure>.png`` titled ``"<figure>: title"``, its
        footer the size and pitch of ``render``, then ``detail``, then what is modelled
        (``scope``, "only, not neural processing")."""
        from vrr.figures.sheet import contact_sheet

        return contact_sheet(
            panels, self.out / f"{self.figure}.png", title=f"{self.figure}: {title}",
            columns=columns, footer=f"{self.size.name} size, {render.pitch_arcmin:g}′ pixels"
                                    f"{detail}. {scope} only, not neural processing.")

    def viewing(self, render: Render) -> str:
        """How far to view the panels of ``render`` from: "view the panels from N picture
        widths" (:meth:`vrr.figures.sizes.FigureSize.picture_widths`)."""
        widths = self.size.picture_widths(render.rgb.shape[1])
        return f"view the panels from {widths:.1f} picture widths"

    def scene_sheet(self, scene: str, **params: Any) -> tuple[Render, Path, list[Panel]]:
        """A scene figure's start: its pinhole render (:meth:`render`), its panel folder, and
        its panels so far, the pinhole render's (:func:`vrr.figures.sheet.pinhole_panel`)."""
        from vrr.figures.sheet import pinhole_panel

        render = self.render(scene, **params)
        folder = self.folder()
        return render, folder, [pinhole_panel(folder, render.rgb)]

    # ------------------------------------------------------------------ renders
    def render(self, scene: str, *, layers: int = 2, coarser: int = 1, **params: Any) -> Render:
        """A pinhole render of a bundled scene at this size (colour, depth, peeled layers).

        ``coarser`` pixels ``coarser`` times the size's pitch over the same field (the night
        figure: glare spans degrees, not arcminutes).
        """
        return self._render(scene, layers=layers, spp=self.size.spp, coarser=coarser, **params)

    def ray_traced(
        self, scene: str, *, eye: str, focus_distance_m: float, **options: Any
    ) -> Render:
        """A render through the ray-traced eye (``vrr_eye`` sensor) at ``truth_spp``."""
        return self._render(scene, layers=1, spp=self.size.truth_spp, eye=eye,
                            focus_distance_m=focus_distance_m, **options)

    def _render(self, scene: str, **arguments: Any) -> Render:
        import vrr
        from vrr.io.exr import read_exr_attributes, read_exr_targets, read_exr_window

        path = scene_path(scene)
        coarser = int(arguments.pop("coarser", 1))
        width, height = (max(8, n // coarser) for n in self.size.frame(NATIVE_FRAMES[scene]))
        pitch = self.size.pitch_arcmin * coarser
        arguments = dict(arguments, width=width, height=height, pitch_arcmin=pitch,
                         seed=self.seed)
        kept = self.cache.render_path(path, arguments)
        what = f"{scene} {width}x{height} at {pitch:g}′, {arguments['spp']} spp"
        if "eye" in arguments:
            what += f", ray-traced eye {arguments['eye']}"
        if kept is not None and kept.is_file():
            self.say(f"render {what}: from the cache")
            attributes = read_exr_attributes(kept)
            return Render(vrr.read_layers(kept), overscan_px=read_exr_window(kept).overscan_px,
                          pitch_arcmin=pitch,
                          targets=read_exr_targets(kept), attributes=attributes, path=kept,
                          variant=attributes.get("vrr.variant", ""))
        started = time.perf_counter()
        result = vrr.render_scene(path, kept, progress=self.progress, **arguments)
        seconds = time.perf_counter() - started
        self.timings.render_s += seconds
        self.say(f"render {what}: {seconds:.1f} s")
        return result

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
        scatter: bool = False,
    ) -> npt.NDArray[np.float32]:
        """What ``eye`` sees of ``render`` focusing at ``focus`` (metres, ``inf`` or a target).

        ``scatter`` adds the eye's intraocular scatter (the night figure); the day figures keep
        the optical image alone, as before scatter existed.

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
            scatter=scatter if eye.glare_spread is not None else False,
        )
        seconds = time.perf_counter() - started
        self.timings.blur_s += sum(blur)
        self.timings.psf_s += seconds - sum(blur)
        shown = distance_text(focus_m)
        if focus in render.targets:
            shown = f"{focus} ({shown})"
        self.say(f"{eye.name}, {eye.pupil_diameter_mm:g} mm, focus {shown}, "
                 f"{compositing}: {seconds:.1f} s (blur {sum(blur):.1f} s)")
        return seen
