"""Which channels of an EXR hold the colour and the depth: layer and channel discovery.

Pure functions of the channel names (no file access), used by :mod:`vrr.io.exr`.

Naming schemes understood
-------------------------
* vrr's own files and most renderers: ``R, G, B`` (or a single ``Y``) and a depth channel
  (:data:`DEPTH_CHANNELS`); vrr's depth-peeled layers ``layer1.R/G/B/Z``, ... belong to it.
* Blender / Cycles multilayer: ``<ViewLayer>.Combined.R/G/B/A`` and ``<ViewLayer>.Depth.Z``
  (``ViewLayer``, ``RenderLayer`` in older versions, or any view layer name). ``A`` is not
  used: Blender's colour is premultiplied, which is the colour over black.
* Any other ``<prefix>.R/G/B`` group is a layer named ``<prefix>`` with depth
  ``<prefix>.Z`` (or ``<prefix>.depth`` ...).

A file with several layers that each have colour and depth (two Blender view layers) is
ambiguous: the reader asks for ``layer=`` (``--layer NAME``) and lists the names. A file with
one such layer uses it.

Depth kinds
-----------
``"z"`` is the distance along the camera's optical axis (what vrr, Blender's ``Depth.Z`` and
most ``Z`` channels store); ``"radial"`` is the distance from the eye along the pixel's ray
(``distance.Y``; Mitsuba's ``aov`` depth ``dd.y.T``, which Mitsuba measures from the near-clip
plane). :data:`RADIAL_CHANNELS` lists the names read as radial unless told otherwise.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

__all__ = [
    "DEPTH_CHANNELS", "RADIAL_CHANNELS", "DEPTH_KINDS", "ExrLayer", "find_layers",
    "choose_layer",
]

#: Depth channel names tried in order (after the layer's prefix) when none is named.
DEPTH_CHANNELS = ("Z", "Depth.Z", "depth", "depth.V", "depth.Z", "dd.y.T", "distance.Y")
#: Depth channels that hold the distance along the ray, not along the optical axis.
RADIAL_CHANNELS = ("dd.y.T", "distance.Y")
#: What a depth value measures: along the optical axis, or along the pixel's ray.
DEPTH_KINDS = ("z", "radial")


@dataclass(frozen=True)
class ExrLayer:
    """One image of a file: its name and the channels of its colour, depth and peeled layers.

    ``name`` is ``""`` for plain ``R, G, B`` files, the view layer for Blender files.
    ``colour`` is ``(R, G, B)`` or ``(Y,)``; ``depth`` is the depth channel or ``None``;
    ``peeled`` holds vrr's ``layerK.`` colour/depth channel names, front to back.
    """

    name: str
    colour: tuple[str, ...]
    depth: str | None
    peeled: tuple[tuple[tuple[str, ...], str | None], ...] = ()

    @property
    def label(self) -> str:
        """The name as the messages show it (``'(unnamed)'`` for a plain file)."""
        return repr(self.name) if self.name else "(unnamed: plain R, G, B)"


def _colour(names: set[str], prefix: str) -> tuple[str, ...] | None:
    rgb = tuple(prefix + c for c in "RGB")
    if all(c in names for c in rgb):
        return rgb
    grey = prefix + "Y"
    # a lone Y is grey; not the Y of a vector (X, Y, Z) nor a depth channel (distance.Y)
    if grey in names and prefix + "X" not in names and not grey.endswith(DEPTH_CHANNELS):
        return (grey,)
    return None


def _depth(names: set[str], prefixes: Iterable[str], depth_channel: str | None) -> str | None:
    for prefix in prefixes:
        candidates = (depth_channel,) if depth_channel is not None else DEPTH_CHANNELS
        for candidate in candidates:
            if prefix + candidate in names:
                return prefix + candidate
    return None


def _colour_groups(names: set[str]) -> dict[str, str]:
    """``{layer name: colour prefix}`` for every ``R, G, B`` (or ``Y``) group, by layer name.

    ``ViewLayer.Combined.R`` gives ``{"ViewLayer": "ViewLayer.Combined."}``, plain ``R``
    gives ``{"": ""}``, ``diffuse.R`` gives ``{"diffuse": "diffuse."}``.
    """
    groups = {}
    for name in names:
        head, dot, last = name.rpartition(".")
        if last not in ("R", "Y"):
            continue
        prefix = head + dot
        if _colour(names, prefix) is None:
            continue
        layer = head[: -len(".Combined")] if head.endswith(".Combined") else head
        groups.setdefault(layer, prefix)
    return dict(sorted(groups.items()))


def _layer_depth(names: set[str], layer: str, depth_channel: str | None) -> str | None:
    prefix = layer + "." if layer else ""
    if depth_channel is None:
        return _depth(names, (prefix,), None)
    if prefix + depth_channel in names:
        return prefix + depth_channel
    if depth_channel in names and (not layer or depth_channel.startswith(prefix)):
        return depth_channel
    return None


def find_layers(channel_names: Iterable[str], depth_channel: str | None = None) -> list[ExrLayer]:
    """The layers of a file, from its channel names.

    Parameters
    ----------
    channel_names : iterable of str
        Every channel of the file (all parts).
    depth_channel : str, optional
        A depth channel name to use instead of :data:`DEPTH_CHANNELS`: the full name
        (``ViewLayer.Depth.Z``), or a name after each layer's prefix (``Depth.Z``).

    Returns
    -------
    list of ExrLayer
        Sorted by name (the plain layer ``""`` first); vrr's ``layerK.`` groups are the
        peeled layers of the plain one, not layers of their own.
    """
    names = set(channel_names)
    peel_count = 0
    while _colour(names, f"layer{peel_count + 1}.") is not None:
        peel_count += 1
    layers = []
    for name, prefix in _colour_groups(names).items():
        if name in {f"layer{k}" for k in range(1, peel_count + 1)}:
            continue
        peeled = ()
        if name == "":
            peeled = tuple(
                (_colour(names, f"layer{k}."), _depth(names, (f"layer{k}.",), None))
                for k in range(1, peel_count + 1)
            )
        layers.append(ExrLayer(name=name, colour=_colour(names, prefix),
                               depth=_layer_depth(names, name, depth_channel), peeled=peeled))
    return layers


def choose_layer(layers: list[ExrLayer], layer: str | None, file: str,
                 channel_names: Iterable[str]) -> ExrLayer:
    """The layer to read: the one named ``layer``, else the only one with colour and depth.

    Raises
    ------
    ValueError
        No colour channels; no layer of that name; or several complete layers and no
        ``layer`` (the message lists them).
    """
    channels = sorted(channel_names)
    shown = ", ".join(channels[:24]) + (
        f", ... ({len(channels)} in all)" if len(channels) > 24 else "")
    if not layers:
        raise ValueError(
            f"{file!r} has no colour channels R, G, B (or Y, or <ViewLayer>.Combined.R/G/B); "
            f"channels are {shown}"
        )
    names = [item.name for item in layers]
    if layer is not None:
        for item in layers:
            if item.name == layer:
                return item
        raise ValueError(
            f"{file!r} has no layer {layer!r}; its layers are "
            f"{', '.join(repr(n) for n in names)}"
        )
    complete = [item for item in layers if item.depth is not None]
    if len(complete) == 1:
        return complete[0]
    if not complete:
        return layers[0]  # the reader says that the depth is missing
    raise ValueError(
        f"{file!r} holds {len(complete)} layers with colour and depth "
        f"({', '.join(repr(item.name) for item in complete)}); choose one with layer=NAME"
    )
