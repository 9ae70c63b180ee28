"""Panels and contact sheets: each panel a PNG of its own, the sheet a labelled grid of them.

A panel's PNG has one pixel per rendered pixel (sRGB-encoded from linear, highlights above white
clipped), so viewed from the distance :meth:`vrr.figures.sizes.FigureSize.picture_widths` gives,
each pixel subtends its pitch. The sheet is drawn by matplotlib, one titled axis per panel (the
title names eye, pupil, focus and mode), and written without a timestamp or version in its
metadata so a regeneration at the same seed gives the same bytes.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from vrr.io.atomic import atomic_path

__all__ = ["Panel", "write_panel", "contact_sheet", "save_figure", "pyplot", "PNG_METADATA"]

#: PNG metadata for matplotlib: no software version, so bytes depend only on the pixels.
PNG_METADATA = {"Software": None}


@dataclass(frozen=True)
class Panel:
    """One panel of a sheet: its title, its PNG and an optional note under it."""

    title: str
    path: Path
    note: str = ""


def write_panel(path: Path, rgb: npt.ArrayLike) -> Path:
    """Write linear ``(H, W, 3)`` colour as an sRGB PNG, one pixel per pixel; the path."""
    from vrr.io.png import write_png

    with warnings.catch_warnings():
        # the scenes' lit white surfaces sit a little above 1 in places; a figure shows them
        # white (vrr simulate warns about the same clipping, where a user chooses the tone)
        warnings.filterwarnings("ignore", message=".*brighter than white.*")
        write_png(path, np.asarray(rgb, dtype=np.float32))
    return path


def pyplot():
    """matplotlib's pyplot on the non-interactive Agg backend (figures never open windows)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(figure, path: Path, *, dpi: int = 100) -> Path:
    """Save a matplotlib figure atomically, without volatile metadata, and close it."""
    plt = pyplot()
    with atomic_path(path) as temp:
        figure.savefig(temp, dpi=dpi, metadata=PNG_METADATA)
    plt.close(figure)
    return path


def contact_sheet(
    panels: Sequence[Panel],
    path: Path,
    *,
    title: str,
    columns: int = 4,
    panel_inches: float = 3.6,
    footer: str = "",
) -> Path:
    """A grid of titled panels read from their PNGs, with a title and an optional footer."""
    from PIL import Image

    plt = pyplot()
    if not panels:
        raise ValueError("a contact sheet needs at least one panel")
    columns = max(1, min(columns, len(panels)))
    rows = math.ceil(len(panels) / columns)
    with Image.open(panels[0].path) as first:
        aspect = first.height / first.width
    figure, axes = plt.subplots(
        rows, columns,
        figsize=(panel_inches * columns, (panel_inches * aspect + 0.75) * rows + 0.6),
        squeeze=False,
    )
    for axis in axes.ravel():
        axis.axis("off")
    for axis, panel in zip(axes.ravel(), panels, strict=False):
        with Image.open(panel.path) as image:
            axis.imshow(np.asarray(image.convert("RGB")), interpolation="lanczos")
        axis.set_title(panel.title, fontsize=8)
        if panel.note:
            axis.text(0.5, -0.02, panel.note, transform=axis.transAxes, ha="center", va="top",
                      fontsize=7)
    figure.suptitle(title, fontsize=11)
    if footer:
        figure.text(0.5, 0.005, footer, ha="center", va="bottom", fontsize=7)
    figure.tight_layout(rect=(0, 0.03 if footer else 0, 1, 1))
    return save_figure(figure, path)
