"""What the viewer shows: a colour + depth EXR, or a bundled scene rendered first (cached).

:class:`Source` holds the frame (linear colour, z-depth, the depth-peeled layers behind it), its
pixel pitch and named targets, and a quarter-resolution copy for previews
(:func:`downsampled`). A bundled scene name (``road``, ``cubes``, ``chart``) is rendered once at
the viewer's size and kept in vrr's cache folder (``$XDG_CACHE_HOME/vrr/renders``, the renders'
half of :class:`vrr.figures.cache.FigureCache`), so a second ``vrr view road`` starts at once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from vrr.checks import integer, positive

__all__ = ["Source", "PREVIEW_FACTOR", "load_source", "downsampled", "render_cache_dir"]

#: Side ratio of the preview frame to the full one (512x384 -> 128x96): a refocus preview is
#: one sixteenth of the pixels and its PSFs a quarter as wide, fast enough to show in ~0.1 s.
PREVIEW_FACTOR = 4

#: Render settings of a bundled scene shown by the viewer (a frame, not a figure: 16 spp).
SCENE_SPP = 16
SCENE_LAYERS = 2


@dataclass(frozen=True)
class Source:
    """A frame to view: colour, depth and layers behind, with pitch and targets."""

    label: str  #: what it is, for the page ("road (bundled scene, 512x384)")
    rgb: np.ndarray  #: (H, W, 3) float32 linear colour
    depth_m: np.ndarray  #: (H, W) float32 z-depth, m (inf: sky)
    pitch_arcmin: float
    behind: list = field(default_factory=list)  #: [(rgb, depth_m), ...] behind the first
    targets: dict = field(default_factory=dict)  #: named focus targets, m
    note: str = ""  #: how it was obtained (rendered, from the cache, read)
    #: the EXR's view shift (``vrr.view_shift_arcmin``, ``vrr render --line-of-sight``)
    view_shift_arcmin: tuple[float, float] | None = None
    _preview: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        rgb = np.ascontiguousarray(self.rgb, dtype=np.float32)
        depth = np.ascontiguousarray(self.depth_m, dtype=np.float32)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or depth.shape != rgb.shape[:2]:
            raise ValueError(f"a source needs (H, W, 3) colour and (H, W) depth, got "
                             f"{rgb.shape} and {depth.shape}")
        object.__setattr__(self, "rgb", rgb)
        object.__setattr__(self, "depth_m", depth)
        object.__setattr__(self, "pitch_arcmin", positive(self.pitch_arcmin, "pitch_arcmin"))
        factor = PREVIEW_FACTOR if min(rgb.shape[:2]) >= 8 * PREVIEW_FACTOR else 1
        object.__setattr__(self, "_preview", (factor, *downsampled(rgb, depth, factor)))

    @property
    def width(self) -> int:
        return int(self.rgb.shape[1])

    @property
    def height(self) -> int:
        return int(self.rgb.shape[0])

    def preview(self) -> tuple[int, np.ndarray, np.ndarray]:
        """``(factor, rgb, depth_m)`` of the preview frame (``factor`` times coarser)."""
        return self._preview

    def depth_at(self, x: int, y: int) -> float:
        """Depth of pixel column ``x``, row ``y``, m (``inf`` for sky).

        Raises
        ------
        ValueError
            If the pixel is outside the frame.
        """
        x = integer(x, "x", minimum=0)
        y = integer(y, "y", minimum=0)
        if x >= self.width or y >= self.height:
            raise ValueError(f"pixel ({x}, {y}) is outside the {self.width}x{self.height} frame")
        return float(self.depth_m[y, x])


def downsampled(rgb: npt.ArrayLike, depth_m: npt.ArrayLike, factor: int
                ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
    """Colour averaged over ``factor x factor`` blocks; depth from the blocks' mean vergence.

    Vergence (1/depth, 0 for sky) is what the planes are cut in, so its mean is the block's
    representative; the frame is cropped to whole blocks.
    """
    factor = integer(factor, "factor", minimum=1)
    rgb = np.asarray(rgb, dtype=np.float32)
    depth = np.asarray(depth_m, dtype=np.float32)
    if factor == 1:
        return rgb, depth
    h, w = rgb.shape[0] // factor * factor, rgb.shape[1] // factor * factor
    colour = rgb[:h, :w].reshape(h // factor, factor, w // factor, factor, 3).mean(axis=(1, 3))
    with np.errstate(divide="ignore"):
        vergence = np.where(np.isfinite(depth[:h, :w]), 1.0 / depth[:h, :w], 0.0)
    mean = vergence.reshape(h // factor, factor, w // factor, factor).mean(axis=(1, 3))
    with np.errstate(divide="ignore"):
        coarse = np.where(mean > 0.0, 1.0 / mean, np.inf)
    return colour.astype(np.float32), coarse.astype(np.float32)


def render_cache_dir() -> Path:
    """vrr's cache folder for renders: ``$XDG_CACHE_HOME/vrr`` (``~/.cache/vrr``)."""
    from vrr.pointspread.cache import user_cache_root

    return user_cache_root()


def load_source(scene_or_exr: str, *, width: int = 512, height: int = 384,
                say: Callable[[str], None] = print) -> Source:
    """The viewer's source: an EXR file, or a bundled scene rendered (or read from the cache).

    Raises
    ------
    FileNotFoundError
        If ``scene_or_exr`` is neither an existing file nor a bundled scene name.
    ValueError
        From the EXR reader, for a file without colour, depth or pixel pitch.
    """
    from vrr.resources import scene_names

    path = Path(scene_or_exr)
    if path.suffix.lower() == ".exr" or path.is_file():
        if not path.is_file():
            raise FileNotFoundError(f"EXR {scene_or_exr!r} does not exist")
        return _read_exr(path, say)
    name = path.stem
    if name not in scene_names():
        raise FileNotFoundError(f"{scene_or_exr!r} is neither an EXR file nor a bundled scene "
                                f"({', '.join(scene_names())})")
    return _bundled(name, integer(width, "width", minimum=16),
                    integer(height, "height", minimum=16), say)


def _read_exr(path: Path, say: Callable[[str], None]) -> Source:
    import vrr
    from vrr.io.exr import (
        file_pitch_arcmin,
        file_view_shift_arcmin,
        read_exr_attributes,
        read_exr_targets,
    )

    attributes = read_exr_attributes(path)
    pitch = file_pitch_arcmin(attributes, str(path))
    if pitch is None:
        raise ValueError(f"{str(path)!r} does not say its pixel pitch (no vrr.pitch_arcmin "
                         f"attribute); simulate it with vrr simulate --pitch, or re-render it "
                         f"with vrr render")
    layers, window = vrr.read_layers(path, with_window=True)
    # the frame only: a rendered overscan margin is left out (the page shows and clicks
    # on the frame; its border is then as approximate as without a margin)
    rows = slice(window.y, window.y + window.height)
    cols = slice(window.x, window.x + window.width)
    layers = [(rgb[rows, cols], depth[rows, cols]) for rgb, depth in layers]
    rgb, depth = layers[0]
    note = f"read {path}"
    if window.overscan_px:
        note += f" (its {window.overscan_px} px overscan margin not used)"
        say(f"vrr view: {note}")
    return Source(label=f"{path.name} ({rgb.shape[1]}x{rgb.shape[0]})", rgb=rgb, depth_m=depth,
                  pitch_arcmin=pitch, behind=list(layers[1:]), targets=read_exr_targets(path),
                  note=note, view_shift_arcmin=file_view_shift_arcmin(attributes))


def _bundled(name: str, width: int, height: int, say: Callable[[str], None]) -> Source:
    import time

    import vrr
    from vrr.figures.cache import FigureCache
    from vrr.figures.context import NATIVE_FRAMES
    from vrr.io.exr import read_exr_targets
    from vrr.resources import scene_path

    native_w = NATIVE_FRAMES.get(name, (width, height))[0]
    # the scene's whole field at the viewer's width (its films are 0.5' per pixel)
    pitch = 0.5 * native_w / width
    arguments = dict(width=width, height=height, pitch_arcmin=pitch, spp=SCENE_SPP,
                     layers=SCENE_LAYERS, seed=0)
    scene = scene_path(name)
    kept = FigureCache(render_cache_dir()).render_path(scene, arguments)
    what = f"bundled scene {name!r} {width}x{height} at {pitch:g}′, {SCENE_SPP} spp"
    if kept.is_file():
        note = f"rendered {what}: from the cache {kept}"
        say(f"vrr view: {note}")
        layers, targets = vrr.read_layers(kept), read_exr_targets(kept)
    else:
        say(f"vrr view: rendering {what} (once; kept in {kept.parent})")
        started = time.perf_counter()
        result = vrr.render_scene(scene, kept, progress=None, **arguments)
        note = f"rendered {what} in {time.perf_counter() - started:.1f} s, kept in {kept}"
        say(f"vrr view: {note}")
        layers, targets = list(result.layers), dict(result.targets)
    rgb, depth = layers[0]
    return Source(label=f"{name} (bundled scene, {width}x{height})", rgb=rgb, depth_m=depth,
                  pitch_arcmin=pitch, behind=list(layers[1:]), targets=targets, note=note)
