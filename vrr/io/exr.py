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
Colour from ``R, G, B`` (or a single ``Y``, repeated). Depth from the first channel present of
:data:`DEPTH_CHANNELS` (``Z``, ``depth``, ``depth.V``, ``depth.Z``, Mitsuba's ``dd.y.T``) or the
one named by ``depth_channel``. Renderers write 0 for "no hit" in such channels; a depth of
exactly 0 is read as ``+inf`` (nothing is at zero distance from the eye). Negative or NaN depth
and NaN colour are errors, never passed on.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from vrr.io.atomic import atomic_path

__all__ = [
    "read_exr", "read_layers", "write_exr", "read_exr_window", "read_exr_targets",
    "read_exr_attributes", "ExrWindow", "DEPTH_CHANNELS", "format_targets", "parse_targets",
]

#: Depth channel names tried in order when ``depth_channel`` is not given.
DEPTH_CHANNELS = ("Z", "depth", "depth.V", "depth.Z", "dd.y.T", "distance.Y")

Layer = tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]


@dataclass(frozen=True)
class ExrWindow:
    """Where the display window (the frame) sits inside the data-window arrays.

    Rows ``y : y + height`` and columns ``x : x + width`` of an array returned by
    :func:`read_exr` are the frame; ``x``/``y`` are the left/top margins (the overscan, in
    pixels; 0 without overscan). ``data_width``/``data_height`` are the arrays' full size.
    """

    x: int
    y: int
    width: int
    height: int
    data_width: int
    data_height: int

    @property
    def overscan_px(self) -> int:
        """The smallest margin on any side (0 without overscan)."""
        return min(self.x, self.y, self.data_width - self.x - self.width,
                   self.data_height - self.y - self.height)

    def crop(self, array: npt.NDArray) -> npt.NDArray:
        """The frame part of a data-window array (``(H, W)`` or ``(H, W, C)``)."""
        if array.shape[:2] != (self.data_height, self.data_width):
            raise ValueError(
                f"array of shape {array.shape} does not match the data window "
                f"{self.data_height}x{self.data_width}"
            )
        return array[self.y : self.y + self.height, self.x : self.x + self.width]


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


# --------------------------------------------------------------------------- reading
def _open(path: str | os.PathLike[str]):
    import OpenEXR

    file = Path(path)
    if not file.is_file():
        raise FileNotFoundError(f"EXR file {str(file)!r} does not exist")
    if not OpenEXR.isOpenExrFile(str(file)):
        raise ValueError(f"{str(file)!r} is not an OpenEXR file")
    return OpenEXR.File(str(file), separate_channels=True)


def _window(header: Mapping) -> ExrWindow:
    (dx0, dy0), (dx1, dy1) = (tuple(int(v) for v in corner) for corner in header["dataWindow"])
    (wx0, wy0), (wx1, wy1) = (
        tuple(int(v) for v in corner) for corner in header["displayWindow"]
    )
    return ExrWindow(
        x=wx0 - dx0, y=wy0 - dy0, width=wx1 - wx0 + 1, height=wy1 - wy0 + 1,
        data_width=dx1 - dx0 + 1, data_height=dy1 - dy0 + 1,
    )


def read_exr_window(path: str | os.PathLike[str]) -> ExrWindow:
    """The frame's position in the data-window arrays of ``path`` (see :class:`ExrWindow`)."""
    with _open(path) as exr:
        return _window(exr.header())


def read_exr_attributes(path: str | os.PathLike[str]) -> dict[str, str]:
    """The ``vrr.*`` string attributes of an EXR header (empty for other renderers' files)."""
    with _open(path) as exr:
        return {
            k: v for k, v in exr.header().items() if k.startswith("vrr.") and isinstance(v, str)
        }


def read_exr_targets(path: str | os.PathLike[str]) -> dict[str, float]:
    """Named focus targets stored by ``vrr render`` (``{"20/160": 0.4512, ...}``, metres)."""
    text = read_exr_attributes(path).get("vrr.targets", "")
    return parse_targets(text)


def _rgb(channels: Mapping, prefix: str, path: str) -> npt.NDArray[np.float32]:
    names = [prefix + c for c in "RGB"]
    if all(name in channels for name in names):
        rgb = np.stack([channels[name].pixels for name in names], axis=-1)
    elif prefix + "Y" in channels:
        rgb = np.repeat(channels[prefix + "Y"].pixels[..., None], 3, axis=-1)
    else:
        raise ValueError(
            f"{path!r} has no colour channels {', '.join(names)} (or {prefix}Y); "
            f"channels are {sorted(channels)}"
        )
    rgb = np.ascontiguousarray(rgb, dtype=np.float32)
    if np.isnan(rgb).any():
        raise ValueError(f"{path!r}: colour channels {prefix}R/G/B contain NaN")
    return rgb


def _depth(
    channels: Mapping, prefix: str, depth_channel: str | None, path: str
) -> npt.NDArray[np.float32]:
    if depth_channel is not None:
        name = depth_channel if prefix == "" else prefix + depth_channel
        if name not in channels:
            raise ValueError(
                f"{path!r} has no depth channel {name!r}; channels are {sorted(channels)}"
            )
    else:
        candidates = [prefix + c for c in DEPTH_CHANNELS]
        name = next((c for c in candidates if c in channels), None)
        if name is None:
            raise ValueError(
                f"{path!r} has no depth channel (tried {', '.join(candidates)}; pass "
                f"depth_channel=...); channels are {sorted(channels)}"
            )
    depth = np.array(channels[name].pixels, dtype=np.float32)
    if np.isnan(depth).any() or (depth < 0).any():
        raise ValueError(f"{path!r}: depth channel {name!r} holds NaN or negative values")
    depth[depth == 0.0] = np.inf
    return depth


def _layer_prefixes(channels: Mapping) -> list[str]:
    prefixes = [""]
    k = 1
    while any(name.startswith(f"layer{k}.") for name in channels):
        prefixes.append(f"layer{k}.")
        k += 1
    return prefixes


def read_exr(
    path: str | os.PathLike[str],
    depth_channel: str | None = None,
    *,
    with_window: bool = False,
):
    """Colour and depth of an EXR (the front layer).

    Parameters
    ----------
    path : path-like
        The EXR file.
    depth_channel : str, optional
        Depth channel name; default the first of :data:`DEPTH_CHANNELS` present.
    with_window : bool, default False
        Also return the :class:`ExrWindow` (where the frame lies in the arrays).

    Returns
    -------
    rgb : ndarray, float32, (H, W, 3)
        Linear colour over the whole data window (frame plus any overscan margin).
    depth_m : ndarray, float32, (H, W)
        Depth, metres, ``+inf`` where nothing was hit.
    window : ExrWindow
        Only with ``with_window=True``.

    Raises
    ------
    FileNotFoundError, ValueError
        Missing file, not an EXR, missing colour or depth channel, NaN or negative values.
    """
    with _open(path) as exr:
        channels = exr.channels()
        rgb = _rgb(channels, "", str(path))
        depth = _depth(channels, "", depth_channel, str(path))
        window = _window(exr.header())
    return (rgb, depth, window) if with_window else (rgb, depth)


def read_layers(
    path: str | os.PathLike[str],
    depth_channel: str | None = None,
    *,
    with_window: bool = False,
):
    """All depth-peeled layers of an EXR, front to back: ``[(rgb, depth_m), ...]``.

    Layer 0 is ``R, G, B, Z`` (as :func:`read_exr`); layer ``k`` is ``layerK.R/G/B/Z``. A file
    without layer channels gives a list of one. With ``with_window=True`` returns
    ``(layers, window)``.
    """
    with _open(path) as exr:
        channels = exr.channels()
        layers: list[Layer] = [
            (_rgb(channels, prefix, str(path)), _depth(channels, prefix, depth_channel, str(path)))
            for prefix in _layer_prefixes(channels)
        ]
        window = _window(exr.header())
    return (layers, window) if with_window else layers


# --------------------------------------------------------------------------- writing
def _check_layer(rgb: npt.ArrayLike, depth_m: npt.ArrayLike | None, k: int):
    rgb = np.asarray(rgb, dtype=np.float32)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"rgb of layer {k} must have shape (H, W, 3), got {rgb.shape}")
    if np.isnan(rgb).any():
        raise ValueError(f"rgb of layer {k} contains NaN")
    if depth_m is None:
        return rgb, None
    depth = np.asarray(depth_m, dtype=np.float32)
    if depth.shape != rgb.shape[:2]:
        raise ValueError(f"depth_m of layer {k} must have shape {rgb.shape[:2]}, got {depth.shape}")
    if np.isnan(depth).any() or (depth <= 0).any():
        raise ValueError(f"depth_m of layer {k} must be > 0 (+inf for sky), without NaN")
    return rgb, depth


def write_exr(
    path: str | os.PathLike[str],
    rgb: npt.ArrayLike,
    depth_m: npt.ArrayLike | None = None,
    *,
    layers: Sequence[tuple[npt.ArrayLike, npt.ArrayLike]] = (),
    overscan_px: int = 0,
    attributes: Mapping[str, str] | None = None,
) -> Path:
    """Write colour (+ depth, + peeled layers) to a float32 EXR, atomically.

    Parameters
    ----------
    path : path-like
        Output file (``.exr``).
    rgb : array (H, W, 3)
        Linear colour of the front layer (``R, G, B``).
    depth_m : array (H, W), optional
        Depth in metres (``Z``), > 0, ``+inf`` for sky.
    layers : sequence of (rgb, depth_m)
        Layers behind the front one, written as ``layer1.*``, ``layer2.*``, ...
    overscan_px : int, default 0
        Margin included in the arrays on every side: the display window is the inner
        ``(H - 2m) x (W - 2m)`` frame, the data window starts at ``(-m, -m)``.
    attributes : mapping str -> str, optional
        Extra string header attributes (vrr uses ``vrr.*`` names).

    Returns
    -------
    Path
        The written file.
    """
    import OpenEXR

    front, depth = _check_layer(rgb, depth_m, 0)
    height, width = front.shape[:2]
    margin = int(overscan_px)
    if margin != overscan_px or margin < 0 or 2 * margin >= min(height, width):
        raise ValueError(
            f"overscan_px must be an integer >= 0 leaving a frame inside {width}x{height}, "
            f"got {overscan_px!r}"
        )
    channels: dict[str, np.ndarray] = {}
    all_layers = [(front, depth)] + [
        _check_layer(r, d, k + 1) for k, (r, d) in enumerate(layers)
    ]
    for k, (layer_rgb, layer_depth) in enumerate(all_layers):
        if layer_rgb.shape != front.shape:
            raise ValueError(f"layer {k} has shape {layer_rgb.shape}, expected {front.shape}")
        prefix = f"layer{k}." if k else ""
        for c, name in enumerate("RGB"):
            channels[prefix + name] = np.ascontiguousarray(layer_rgb[..., c])
        if layer_depth is not None:
            channels[prefix + "Z"] = np.ascontiguousarray(layer_depth)
    header = {
        "compression": OpenEXR.ZIP_COMPRESSION,
        "type": OpenEXR.scanlineimage,
        "dataWindow": (
            np.array([-margin, -margin], dtype=np.int32),
            np.array([width - 1 - margin, height - 1 - margin], dtype=np.int32),
        ),
        "displayWindow": (
            np.array([0, 0], dtype=np.int32),
            np.array([width - 1 - 2 * margin, height - 1 - 2 * margin], dtype=np.int32),
        ),
    }
    for key, value in (attributes or {}).items():
        if not isinstance(value, str):
            raise ValueError(f"attribute {key!r} must be a string, got {type(value).__name__}")
        header[key] = value
    target = Path(path)
    with atomic_path(target) as temp:
        with OpenEXR.File(header, channels) as exr:
            exr.write(str(temp))
    return target
