"""The figures by name, and making one or all of them into a folder.

Each figure is the module ``vrr.figures.<module>`` with ``TITLE`` (one line for ``--list``) and
``make(context) -> list[Path]`` (its contact sheet first, then its panels and tables), using
only vrr's public API. :func:`make_figures` runs them in order with one cache, prints a progress
line per step and a summary of where the time went (rendering, PSFs, blur), and collects the
warnings a figure raises into one ``note:`` line each (the road's ground nearer than 0.1 m is
simulated at 0.1 m, for instance), so a figure run never fails on a warning and says every one.
"""

from __future__ import annotations

import importlib
import os
import re
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

from vrr.checks import one_of
from vrr.figures.cache import FigureCache
from vrr.figures.context import FigureContext, Timings
from vrr.figures.sizes import FigureSize, figure_size

__all__ = ["FIGURES", "figure_title", "make_figures", "FigureRun", "DEFAULT_CACHE_NAME",
           "figure_notes"]

#: Figure name -> module of :mod:`vrr.figures`, in the order ``vrr figure all`` makes them.
FIGURES = {
    "cubes": "cubes",
    "road": "road",
    "chart": "chart",
    "psf": "psf_sheet",
    "occlusion": "occlusion",
    "before-after": "before_after",
    "speed": "speed",
    "night": "night",
}
#: The cache folder's name inside the output folder, unless one is given.
DEFAULT_CACHE_NAME = ".cache"


def _module(name: str):
    return importlib.import_module(f"vrr.figures.{FIGURES[one_of(name, 'figure', tuple(FIGURES))]}")


def figure_title(name: str) -> str:
    """One line saying what figure ``name`` shows."""
    return _module(name).TITLE


@dataclass
class FigureRun:
    """What :func:`make_figures` made: files per figure, and the time each kind of work took."""

    files: dict[str, list[Path]] = field(default_factory=dict)
    timings: dict[str, Timings] = field(default_factory=dict)
    total: Timings = field(default_factory=Timings)


def make_figures(
    names: list[str] | str,
    out: str | os.PathLike[str],
    *,
    size: str | FigureSize = "small",
    cache_dir: str | os.PathLike[str] | None = None,
    use_cache: bool = True,
    seed: int = 0,
    stream: TextIO | None | str = "stderr",
    progress: bool | None = None,
) -> FigureRun:
    """Make the figures ``names`` (or ``"all"``) into ``out/NAME/`` and ``out/NAME.png``.

    Parameters
    ----------
    names : list of str or "all"
        Figure names (:data:`FIGURES`).
    out : path
        Output folder (created).
    size : {"tiny", "small", "full"} or FigureSize, default "small"
        :mod:`vrr.figures.sizes`.
    cache_dir : path, optional
        Where renders and PSFs are kept; default ``out/.cache``.
    use_cache : bool, default True
        ``False`` renders and computes everything afresh and keeps nothing.
    seed : int, default 0
        Render sampler seed (same seed, same machine and variant: the same images).
    stream : text stream, None or "stderr"
        Progress lines (default: ``sys.stderr`` at the time of the call; ``None``: silent).
    progress : bool, optional
        Progress bars of renders and simulations (default: when stderr is a terminal).

    Raises
    ------
    ValueError
        For an unknown figure or size (naming the allowed values).
    """
    if stream == "stderr":
        stream = sys.stderr
    chosen = list(FIGURES) if names == "all" or names == ["all"] else list(names)
    modules = {name: _module(name) for name in chosen}  # unknown names fail before any work
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    where = None if not use_cache else Path(cache_dir) if cache_dir else folder / DEFAULT_CACHE_NAME
    cache = FigureCache(where)
    chosen_size = figure_size(size)
    run = FigureRun()
    with cache.psfs():
        for name, module in modules.items():
            context = FigureContext(chosen_size, folder, cache, seed=seed, stream=stream,
                                    progress=progress, figure=name)
            started = time.perf_counter()
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                run.files[name] = module.make(context)
            for message in figure_notes(caught):
                context.say(f"note: {message}")
            timings = context.timings
            measured = timings.render_s + timings.psf_s + timings.blur_s
            timings.other_s = max(0.0, time.perf_counter() - started - measured)
            run.timings[name] = timings
            run.total.add(timings)
            context.say(f"wrote {run.files[name][0]} in {timings.line()}")
    return run


def figure_notes(caught: list[warnings.WarningMessage]) -> list[str]:
    """A figure's warnings as notes for its reader: each once, and the border warnings of its
    panels as one line (the figures render no margin, so a figure user has nothing to apply;
    ``vrr simulate``'s advice to render one is for its own users)."""
    from vrr.layered.border import ApproximateBorderWarning

    widths = [int(m.group(1)) for w in caught if issubclass(w.category, ApproximateBorderWarning)
              and (m := re.search(r"outer (\d+) px", str(w.message)))]
    notes = list(dict.fromkeys(str(w.message) for w in caught
                               if not issubclass(w.category, ApproximateBorderWarning)))
    if widths:
        notes.append(f"{len(widths)} panel{'s' if len(widths) > 1 else ''}: the outer "
                     f"{max(widths)} px or less approximate (the figures render no margin "
                     f"beyond the frame, so the blur there extends the frame's edge)")
    return notes
