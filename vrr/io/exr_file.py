"""OpenEXR access for :mod:`vrr.io.exr`: headers without pixels, pixels with clear errors, windows.

The only module of :mod:`vrr.io` that calls OpenEXR to read. Every failure of the library (a
truncated file, a corrupt chunk, a file of zero parts) becomes one ``ValueError``:
``'<file>': truncated or not a readable OpenEXR file (<what OpenEXR said>)``; what the C++
library prints on stderr while it fails is captured into that message instead of leaking onto
the terminal. Headers are read alone (``header_only``), so the size of the pixel data is known
and checked against vrr's memory budget (:func:`vrr.memory.require`) before any pixel is read.

A multipart file's channels are gathered from all parts; where two parts use the same channel
name (one layer per part), every channel is named ``<part name>.<channel>``.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

__all__ = ["Box", "ExrWindow", "ExrHeader", "read_header", "read_pixels", "unreadable"]

#: Bytes per pixel and channel that vrr keeps (float32), and that OpenEXR reads at most.
_BYTES = 4


@dataclass(frozen=True)
class Box:
    """An inclusive pixel box ``[x0, x1] x [y0, y1]`` (EXR window coordinates)."""

    x0: int
    y0: int
    x1: int
    y1: int

    @property
    def width(self) -> int:
        return self.x1 - self.x0 + 1

    @property
    def height(self) -> int:
        return self.y1 - self.y0 + 1

    @property
    def pixels(self) -> int:
        return max(self.width, 0) * max(self.height, 0)

    def contains(self, other: Box) -> bool:
        return (self.x0 <= other.x0 and self.y0 <= other.y0
                and other.x1 <= self.x1 and other.y1 <= self.y1)

    def union(self, other: Box) -> Box:
        return Box(min(self.x0, other.x0), min(self.y0, other.y0),
                   max(self.x1, other.x1), max(self.y1, other.y1))

    def intersection(self, other: Box) -> Box:
        return Box(max(self.x0, other.x0), max(self.y0, other.y0),
                   min(self.x1, other.x1), min(self.y1, other.y1))

    def __str__(self) -> str:
        return f"({self.x0}, {self.y0})-({self.x1}, {self.y1})"


@dataclass(frozen=True)
class ExrWindow:
    """Where the display window (the frame) sits inside the arrays a reader returns.

    Rows ``y : y + height`` and columns ``x : x + width`` of an array returned by
    :func:`vrr.io.exr.read_exr` are the frame; ``x``/``y`` are the left/top margins (the
    overscan, in pixels; 0 without overscan). ``data_width``/``data_height`` are the arrays'
    full size.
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

    @classmethod
    def of(cls, display: Box, arrays: Box) -> ExrWindow:
        """The window of ``display`` inside arrays that cover ``arrays`` (which contains it)."""
        return cls(x=display.x0 - arrays.x0, y=display.y0 - arrays.y0, width=display.width,
                   height=display.height, data_width=arrays.width, data_height=arrays.height)


@dataclass(frozen=True)
class ExrHeader:
    """What the headers of a file say, before any pixel is read.

    ``channels`` maps each (qualified) channel name to ``(part index, name in the part, data
    window, x sampling, y sampling)``; ``display`` is the first part's display window;
    ``attributes`` its string attributes; ``stored_bytes`` what reading every part would take.
    """

    file: str
    parts: int
    display: Box
    channels: Mapping[str, tuple[int, str, Box, int, int]]
    attributes: Mapping[str, str] = field(default_factory=dict)
    stored_bytes: int = 0


def unreadable(file: str, detail: str = "") -> ValueError:
    """The one error for a file OpenEXR cannot read."""
    detail = " ".join(detail.split())
    return ValueError(
        f"{file!r}: truncated or not a readable OpenEXR file"
        + (f" ({detail[:300]})" if detail else "")
    )


@contextlib.contextmanager
def _captured_output(lines: list[str]) -> Iterator[None]:
    """Catch what C++ code prints on file descriptors 1 and 2 (appended to ``lines``).

    OpenEXR reports a bad chunk on stderr and then a "Warning: ..." on stdout, and goes on.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    python_side = io.StringIO()
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        try:
            with contextlib.redirect_stdout(python_side), contextlib.redirect_stderr(python_side):
                yield
        finally:
            # pybind11's print goes through sys.stdout, C++ streams through C stdio
            sys.stdout.flush()
            sys.stderr.flush()
            _flush_c_stdio()
            for fd, copy in zip((1, 2), saved, strict=True):
                os.dup2(copy, fd)
                os.close(copy)
            sink.seek(0)
            text = sink.read().decode("utf-8", "replace") + python_side.getvalue()
            lines.extend(line for line in text.splitlines() if line.strip())


def _flush_c_stdio() -> None:
    """Flush C stdio buffers (std::cout writes through them) while the sink is in place."""
    import ctypes

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None).fflush(None)


def _open(file: Path, header_only: bool):
    import OpenEXR

    noise: list[str] = []
    try:
        with _captured_output(noise):
            exr = OpenEXR.File(str(file), separate_channels=True, header_only=header_only)
    except (RuntimeError, ValueError, TypeError, IndexError, OverflowError) as exc:
        raise unreadable(str(file), "; ".join([str(exc), *noise[:2]])) from None
    return exr, noise


def _box(value, file: str, name: str) -> Box:
    try:
        (x0, y0), (x1, y1) = (tuple(int(v) for v in corner) for corner in value)
    except (TypeError, ValueError):
        raise unreadable(file, f"bad {name}") from None
    box = Box(x0, y0, x1, y1)
    if box.width < 1 or box.height < 1:
        raise unreadable(file, f"empty {name} {box}")
    return box


def read_header(path: str | os.PathLike[str]) -> ExrHeader:
    """The headers of all parts, without pixels.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        If it is not an OpenEXR file, is truncated, or is a deep image.
    """
    import OpenEXR

    file = Path(path)
    if not file.is_file():
        raise FileNotFoundError(f"EXR file {str(file)!r} does not exist")
    if not OpenEXR.isOpenExrFile(str(file)):
        raise ValueError(f"{str(file)!r} is not an OpenEXR file")
    exr, _ = _open(file, header_only=True)
    parts = list(exr.parts)
    if not parts:
        raise unreadable(str(file), "no parts")
    per_part = []
    for index, part in enumerate(parts):
        header = part.header
        storage = str(header.get("type", ""))
        if "deep" in storage.lower():
            raise ValueError(f"{str(file)!r}: part {index} is a deep image; vrr reads flat images")
        box = _box(header.get("dataWindow"), str(file), "data window")
        names = [(c.name, int(c.xSampling), int(c.ySampling)) for c in header.get("channels", [])]
        per_part.append((index, str(part.name() or f"part{index}"), box, names))
    display = _box(parts[0].header.get("displayWindow"), str(file), "display window")
    counts: dict[str, int] = {}
    for _, _, _, names in per_part:
        for name, _, _ in names:
            counts[name] = counts.get(name, 0) + 1
    qualify = any(n > 1 for n in counts.values())
    channels = {}
    stored = 0
    for index, part_name, box, names in per_part:
        stored += box.pixels * len(names) * _BYTES
        for name, xs, ys in names:
            prefixed = qualify and not name.startswith(part_name + ".")
            full = f"{part_name}.{name}" if prefixed else name
            channels[full] = (index, name, box, xs, ys)
    attributes = {k: v for k, v in parts[0].header.items() if isinstance(v, str)}
    return ExrHeader(file=str(file), parts=len(parts), display=display, channels=channels,
                     attributes=attributes, stored_bytes=stored)


def read_pixels(header: ExrHeader, names: list[str]) -> dict[str, npt.NDArray]:
    """The pixels of channels ``names`` (as stored: float16, float32 or uint32 arrays).

    Raises
    ------
    ValueError
        :func:`unreadable` when OpenEXR fails on the pixel data, or a part or channel that
        the header promised is missing.
    """
    exr, noise = _open(Path(header.file), header_only=False)
    parts = list(exr.parts)
    out = {}
    for name in names:
        index, stored_name, box, _, _ = header.channels[name]
        if index >= len(parts):
            raise unreadable(header.file, "; ".join(noise[:2]) or f"part {index} is missing")
        channel = parts[index].channels.get(stored_name)
        pixels = None if channel is None else channel.pixels
        if pixels is None or np.shape(pixels) != (box.height, box.width):
            raise unreadable(header.file, "; ".join(noise[:2]) or f"channel {name!r} is missing")
        out[name] = pixels
    return out
