"""Writing vrr's EXR layout (colour, z-depth, peeled layers, overscan, ``vrr.*`` attributes).

The layout is described in :mod:`vrr.io.exr`, which re-exports :func:`write_exr`. The suffix
must be ``.exr`` (a file's format follows its name), and the write is atomic
(:mod:`vrr.io.atomic`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from vrr.io.atomic import atomic_path, check_output

__all__ = ["write_exr"]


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

    check_output(path, (".exr",))  # before any work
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
    with atomic_path(target, (".exr",)) as temp:
        with OpenEXR.File(header, channels) as exr:
            exr.write(str(temp))
    return target
