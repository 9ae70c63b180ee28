"""OpenEXR colour + depth files: vrr's scene input, and what ``vrr render`` writes.

Layout written by :func:`write_exr` (and ``vrr render``)
------------------------------------------------------
* ``R, G, B``: linear HDR colour, float32. ``Z``: z-depth along the optical axis, metres,
  float32, ``+inf`` where the ray escapes (sky).
* Depth-peeled layers ``k = 1, 2, ...``: ``layer1.R, layer1.G, layer1.B, layer1.Z`` and so on
  (the surface behind the first ``k`` objects along each pixel's ray).
* Overscan: the data window may be larger than the display window. The display window is the
  frame; the margin around it holds what lies just outside, for blur near the border. The
  readers return the *whole data window*; :func:`read_exr_window` (or ``with_window=True``)
  says where the frame sits in those arrays (:class:`ExrWindow`, with a ``crop`` method).
* String attributes ``vrr.*``: ``vrr.targets`` (``"20/160=0.4512;20/80=0.9025"``: named
  focus targets, metres, see :func:`read_exr_targets`), ``vrr.pitch_arcmin``, ``vrr.scene``,
  ``vrr.variant``, ``vrr.spp``, ``vrr.sensor``.

Reading other renderers' files
------------------------------
Colour and depth are found by name (:mod:`vrr.io.exr_channels`): plain ``R, G, B`` (or ``Y``)
with ``Z``, ``depth``, ...; Blender/Cycles multilayer ``<ViewLayer>.Combined.R/G/B`` with
``<ViewLayer>.Depth.Z`` (a file with several view layers asks for ``layer=``); multipart files
(all parts); half, float, or (for depth, with ``depth_scale=``) integer channels. Depth is
turned into z-depth in metres by :mod:`vrr.io.exr_depth` (0 and Blender's ~1e10 sky read as
``+inf``; radial distance converted with the pitch). Negative or NaN depth and non-finite
colour are errors, never passed on.

Windows: where the data window does not cover the display window (a render region, a shifted
window), the uncovered frame pixels have no data: the readers refuse the file, or with
``uncovered="fill"`` read those pixels as black at infinite depth. OpenEXR's own failures
become ``'<file>': truncated or not a readable OpenEXR file`` (:mod:`vrr.io.exr_file`), and
the size is checked against the memory budget from the header, before any pixel is read.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TypedDict, Unpack

import numpy as np
import numpy.typing as npt

from vrr.io.exr_channels import DEPTH_CHANNELS, ExrLayer, choose_layer, find_layers
from vrr.io.exr_depth import depth_kind_of, depth_metres
from vrr.io.exr_file import Box, ExrHeader, ExrWindow, read_header, read_pixels
from vrr.io.exr_write import write_exr
from vrr.memory import require

__all__ = [
    "read_exr", "read_layers", "write_exr", "read_exr_window", "read_exr_targets",
    "read_exr_attributes", "read_exr_plan", "ExrPlan", "ExrWindow", "DEPTH_CHANNELS",
    "UNCOVERED_MODES", "format_targets", "parse_targets", "file_pitch_arcmin",
    "VIEW_SHIFT_ATTRIBUTE", "format_view_shift", "parse_view_shift", "file_view_shift_arcmin",
]

#: What to do with frame pixels outside the data window: refuse the file, or fill them.
UNCOVERED_MODES = ("refuse", "fill")

Layer = tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]



# --------------------------------------------------------------------------- targets
def format_targets(targets: Mapping[str, float]) -> str:
    """``{"20/160": 0.45}`` -> ``"20/160=0.45"`` (``;``-separated, in the given order)."""
    parts = []
    for name, distance in targets.items():
        if not name or any(ch in name for ch in "=;"):
            raise ValueError(f"target name must be non-empty without '=' or ';', got {name!r}")
        parts.append(f"{name}={float(distance)!r}")
    return ";".join(parts)


def parse_targets(text: str) -> dict[str, float]:
    """Inverse of :func:`format_targets`."""
    out: dict[str, float] = {}
    for part in filter(None, (p.strip() for p in text.split(";"))):
        name, sep, value = part.rpartition("=")
        try:
            distance = float(value)
        except ValueError:
            distance = math.nan
        if not sep or not name or not distance > 0.0:
            raise ValueError(f"malformed vrr.targets entry {part!r}; expected NAME=METRES")
        out[name] = distance
    return out


# --------------------------------------------------------------------------- view shift
#: The attribute of a render whose view was shifted by an eye's line of sight
#: (:mod:`vrr.optics.line_of_sight`): ``"RIGHT,DOWN"`` arcmin.
VIEW_SHIFT_ATTRIBUTE = "vrr.view_shift_arcmin"


def format_view_shift(shift: tuple[float, float]) -> str:
    """``(0.0, 0.223)`` -> ``"0.0,0.223"`` (arcmin to the right, down)."""
    return ",".join(repr(float(value)) for value in shift)


def parse_view_shift(text: str) -> tuple[float, float] | None:
    """Inverse of :func:`format_view_shift`; ``None`` for an empty attribute (not shifted)."""
    if not text.strip():
        return None
    parts = text.split(",")
    try:
        values = tuple(float(part) for part in parts)
    except ValueError:
        values = ()
    if len(values) != 2 or not all(math.isfinite(v) for v in values):
        raise ValueError(f"malformed {VIEW_SHIFT_ATTRIBUTE} {text!r}; expected RIGHT,DOWN arcmin")
    return values[0], values[1]


def file_view_shift_arcmin(attributes: Mapping[str, str]) -> tuple[float, float] | None:
    """The view shift a file's attributes record (``vrr render --line-of-sight``), or None."""
    return parse_view_shift(attributes.get(VIEW_SHIFT_ATTRIBUTE, ""))


# --------------------------------------------------------------------------- reading
@dataclass(frozen=True)
class ExrPlan:
    """What reading a file will do, known from its header alone (:func:`read_exr_plan`).

    ``layer`` names the channels used; ``window`` is where the frame lies in the arrays the
    readers return, which cover ``arrays`` (EXR pixel coordinates); ``depth_kind`` is what
    the depth channel measures (``"z"`` or ``"radial"``); ``bytes_needed`` is the estimated
    peak memory of the read.
    """

    header: ExrHeader
    layer: ExrLayer
    window: ExrWindow
    arrays: Box
    depth_kind: str
    fill: bool
    bytes_needed: int

    @property
    def file(self) -> str:
        return self.header.file

    @property
    def attributes(self) -> dict[str, str]:
        return dict(self.header.attributes)

    def describe(self) -> str:
        """One line for the command line: what is read from where."""
        name = f"layer {self.layer.name!r}: " if self.layer.name else ""
        colour = "/".join(self.layer.colour)
        kind = "radial distance" if self.depth_kind == "radial" else "z-depth"
        depth = f"{self.layer.depth} ({kind})"
        return f"{name}colour {colour}, depth {depth}, {1 + len(self.layer.peeled)} layer(s)"


def _channels_of(layer: ExrLayer, peeled: bool) -> list[str]:
    names = list(layer.colour) + ([layer.depth] if layer.depth else [])
    for colour, depth in layer.peeled if peeled else ():
        names += list(colour) + ([depth] if depth else [])
    return names


def read_exr_plan(
    path: str | os.PathLike[str],
    depth_channel: str | None = None,
    *,
    layer: str | None = None,
    depth_kind: str | None = None,
    uncovered: str = "refuse",
    peeled: bool = True,
) -> ExrPlan:
    """Plan a read from the header alone: the channels, the windows, the memory it needs.

    Parameters as for :func:`read_layers`; ``peeled=False`` plans the front layer only.

    Raises
    ------
    FileNotFoundError, ValueError
        Missing file; not an EXR; no colour or depth channel; an ambiguous or unknown
        ``layer``; a subsampled channel; uncovered frame pixels with ``uncovered="refuse"``.
    """
    if uncovered not in UNCOVERED_MODES:
        raise ValueError(f"uncovered must be one of {', '.join(map(repr, UNCOVERED_MODES))}, "
                         f"got {uncovered!r}")
    header = read_header(path)
    file = header.file
    chosen = choose_layer(find_layers(header.channels, depth_channel), layer, file,
                          header.channels)
    if chosen.depth is None:
        tried = depth_channel if depth_channel is not None else ", ".join(DEPTH_CHANNELS)
        raise ValueError(
            f"{file!r} has no depth channel {tried!r} for {chosen.label}"
            + ("" if depth_channel else "; name one with depth_channel=")
            + f"; channels are {sorted(header.channels)}"
        )
    kind = depth_kind_of(chosen.depth, depth_kind)
    names = _channels_of(chosen, peeled)
    covered = None
    for name in names:
        _, _, box, xs, ys = header.channels[name]
        if (xs, ys) != (1, 1):
            raise ValueError(f"{file!r}: channel {name!r} is subsampled ({xs}x{ys}); "
                             f"vrr reads full-resolution channels only")
        covered = box if covered is None else covered.intersection(box)
    display = header.display
    fill = False
    if covered.pixels == 0 or not covered.contains(display):
        if uncovered == "refuse":
            raise ValueError(
                f"{file!r}: its data window {covered} does not cover its display window "
                f"(the frame) {display}: those frame pixels have no data; pass "
                f"uncovered='fill' to read them as black at infinite depth"
            )
        fill = True
    arrays = covered
    if fill:
        arrays = display
        for name in names:
            arrays = arrays.union(header.channels[name][2])
    # OpenEXR reads every channel of every part; then each used channel becomes float32
    # (twice while converting), plus the colour stack
    needed = header.stored_bytes + arrays.pixels * 4 * (2 * len(names) + 3)
    require(needed, f"reading {file!r} ({arrays.width}x{arrays.height} px, {len(names)} of "
                    f"{len(header.channels)} channels)",
            "use a smaller image, or set VRR_MEMORY_GB if more memory is free")
    return ExrPlan(header=header, layer=chosen, window=ExrWindow.of(display, arrays),
                   arrays=arrays, depth_kind=kind, fill=fill, bytes_needed=int(needed))


def _placed(plan: ExrPlan, name: str, pixels: np.ndarray, fill_value: float) -> np.ndarray:
    box = plan.header.channels[name][2]
    arrays = plan.arrays
    if box == arrays:
        return pixels
    out = np.full((arrays.height, arrays.width), fill_value, dtype=pixels.dtype)
    part = box.intersection(arrays)
    inside = (slice(part.y0 - arrays.y0, part.y1 - arrays.y0 + 1),
              slice(part.x0 - arrays.x0, part.x1 - arrays.x0 + 1))
    source = (slice(part.y0 - box.y0, part.y1 - box.y0 + 1),
              slice(part.x0 - box.x0, part.x1 - box.x0 + 1))
    out[inside] = pixels[source]
    return out


def _colour(plan: ExrPlan, names: tuple[str, ...], pixels: Mapping) -> npt.NDArray[np.float32]:
    planes = []
    for name in names:
        values = pixels[name]
        if np.issubdtype(values.dtype, np.integer):
            raise ValueError(f"{plan.file!r}: colour channel {name!r} holds integers; vrr reads "
                             f"linear colour from half or float channels")
        planes.append(_placed(plan, name, values, 0.0))
    rgb = np.stack(planes * (3 if len(planes) == 1 else 1), axis=-1).astype(np.float32)
    if not np.isfinite(rgb).all():
        raise ValueError(f"{plan.file!r}: colour channels {'/'.join(names)} hold NaN or "
                         f"infinite values")
    return rgb


def _depth(plan: ExrPlan, name: str, pixels: Mapping, depth_scale, pitch_arcmin):
    values = _placed(plan, name, pixels[name], 0)
    window = plan.window
    return depth_metres(
        values, channel=name, file=plan.file, kind=plan.depth_kind, depth_scale=depth_scale,
        pitch_arcmin=(pitch_arcmin if pitch_arcmin is not None
                      else file_pitch_arcmin(plan.header.attributes, plan.file)),
        centre_px=(window.x + 0.5 * window.width, window.y + 0.5 * window.height),
    )


def file_pitch_arcmin(attributes: Mapping[str, str], file: str = "") -> float | None:
    """The pitch a file's ``vrr.pitch_arcmin`` attribute states, or ``None`` without one.

    Raises
    ------
    ValueError
        If the attribute is there but is not a number > 0.
    """
    text = attributes.get("vrr.pitch_arcmin")
    if text is None:
        return None
    try:
        pitch = float(text)
    except ValueError:
        pitch = math.nan
    if not (math.isfinite(pitch) and pitch > 0.0):
        raise ValueError(f"{file!r}: attribute vrr.pitch_arcmin must be a number > 0, "
                         f"got {text[:40]!r}")
    return pitch


class ReadOptions(TypedDict, total=False):
    """The keyword options :func:`read_exr` and :func:`read_layers` share (see their docs)."""

    layer: str | None
    depth_kind: str | None
    depth_scale: float | None
    pitch_arcmin: float | None
    uncovered: str


def _read(path, depth_channel, *, peeled: bool, layer: str | None = None,
          depth_kind: str | None = None, depth_scale: float | None = None,
          pitch_arcmin: float | None = None,
          uncovered: str = "refuse") -> tuple[list[Layer], ExrPlan]:
    plan = read_exr_plan(path, depth_channel, layer=layer, depth_kind=depth_kind,
                         uncovered=uncovered, peeled=peeled)
    pixels = read_pixels(plan.header, _channels_of(plan.layer, peeled))
    groups = [(plan.layer.colour, plan.layer.depth)] + list(plan.layer.peeled if peeled else ())
    layers: list[Layer] = []
    for colour, depth in groups:
        if depth is None:
            raise ValueError(f"{plan.file!r}: peeled layer with colour {'/'.join(colour)} has "
                             f"no depth channel")
        layers.append((_colour(plan, colour, pixels),
                       _depth(plan, depth, pixels, depth_scale, pitch_arcmin)))
    return layers, plan


_READ_PARAMETERS = """
    Parameters
    ----------
    path : path-like
        The EXR file.
    depth_channel : str, optional
        Depth channel name (full, or after the layer's prefix: ``Depth.Z``); default the
        first of :data:`DEPTH_CHANNELS` present.
    layer : str, optional
        The layer to read (a Blender view layer: ``"ViewLayer"``); needed only when several
        layers have colour and depth.
    depth_kind : {"z", "radial"}, optional
        What the depth measures; default by channel name (:mod:`vrr.io.exr_depth`).
    depth_scale : float, optional
        Metres per stored depth unit (default 1; required for integer channels).
    pitch_arcmin : float, optional
        Pixel pitch, for radial depth when the file has no ``vrr.pitch_arcmin``.
    uncovered : {"refuse", "fill"}, default "refuse"
        Frame pixels outside the data window: refuse the file, or read them as black at
        infinite depth.
    with_window : bool, default False
        Also return the :class:`ExrWindow` (where the frame lies in the arrays).
"""


def read_exr(
    path: str | os.PathLike[str],
    depth_channel: str | None = None,
    *,
    with_window: bool = False,
    **options: Unpack[ReadOptions],
):
    """Colour and depth of an EXR (the front layer).
    {parameters}
    Returns
    -------
    rgb : ndarray, float32, (H, W, 3)
        Linear colour over the whole data window (frame plus any overscan margin).
    depth_m : ndarray, float32, (H, W)
        z-depth, metres, ``+inf`` where nothing was hit.
    window : ExrWindow
        Only with ``with_window=True``.

    Raises
    ------
    FileNotFoundError, ValueError
        Missing file; not a readable EXR; missing or ambiguous colour or depth channels; NaN
        or negative depth, non-finite colour; uncovered pixels; too big for the memory budget
        (:class:`vrr.memory.MemoryBudgetError`, a ``ValueError``).
    """
    layers, plan = _read(path, depth_channel, peeled=False, **options)
    rgb, depth = layers[0]
    return (rgb, depth, plan.window) if with_window else (rgb, depth)


def read_layers(
    path: str | os.PathLike[str],
    depth_channel: str | None = None,
    *,
    with_window: bool = False,
    **options: Unpack[ReadOptions],
):
    """All depth-peeled layers of an EXR, front to back: ``[(rgb, depth_m), ...]``.

    Layer 0 is ``R, G, B, Z`` (as :func:`read_exr`); layer ``k`` is ``layerK.R/G/B/Z``. A file
    without layer channels gives a list of one. With ``with_window=True`` returns
    ``(layers, window)``.
    {parameters}"""
    layers, plan = _read(path, depth_channel, peeled=True, **options)
    return (layers, plan.window) if with_window else layers


read_exr.__doc__ = read_exr.__doc__.replace("{parameters}", _READ_PARAMETERS)
read_layers.__doc__ = read_layers.__doc__.replace("{parameters}", _READ_PARAMETERS)


def read_exr_window(path: str | os.PathLike[str], **options) -> ExrWindow:
    """The frame's position in the arrays the readers return (options as :func:`read_exr`)."""
    return read_exr_plan(path, **options).window


def read_exr_attributes(path: str | os.PathLike[str]) -> dict[str, str]:
    """The ``vrr.*`` string attributes of an EXR header (empty for other renderers' files)."""
    return {k: v for k, v in read_header(path).attributes.items() if k.startswith("vrr.")}


def read_exr_targets(path: str | os.PathLike[str]) -> dict[str, float]:
    """Named focus targets stored by ``vrr render`` (``{"20/160": 0.4512, ...}``, metres)."""
    text = read_exr_attributes(path).get("vrr.targets", "")
    return parse_targets(text)
