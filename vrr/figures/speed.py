"""``speed``: ``vrr bench``'s speed-against-error plots on one sheet.

The plots are the benchmarks' own (:mod:`vrr.bench.psf`, :mod:`vrr.bench.simulate`), read from
the bench folder (``bench/`` in the figure cache, or ``$VRR_BENCH_DIR``, e.g. ``out/bench``
after ``vrr bench ... --out out/bench``). A benchmark whose plot is missing is run there with
``--quick``: the PSF benchmark at every size (about half a minute), the simulation benchmark
(minutes: it ray-traces its ground truth) only at the full size. At the other sizes the sheet
holds only the plots it has (no placeholder panel) and its footer says the command that adds
the simulation's; a panel names its source by the command that made it, not by a path.
"""

from __future__ import annotations

import argparse
import os
import shutil
from pathlib import Path

from vrr.figures.context import FigureContext
from vrr.figures.sheet import Panel, contact_sheet

__all__ = ["TITLE", "BENCH_DIR_ENV", "BENCHES", "make"]

TITLE = "speed against error: the PSF engine per method, the layered simulation against the eye"
#: Environment variable naming a folder of existing ``vrr bench`` results.
BENCH_DIR_ENV = "VRR_BENCH_DIR"
#: benchmark -> (its plot, panel title naming eye, pupil, focus and mode, sizes that run it).
BENCHES = {
    "psf": ("psf.png",
            "vrr bench psf: wavefront with 0.1 µm c(4,0), 3 and 7 mm pupils, 555 nm\n"
            "defocus 0-10 D (focus), 0.5′ pixels; mode: each PSF method vs converged wave",
            ("tiny", "small", "full")),
    "simulate": ("simulate.png",
                 "vrr bench simulate: aberration-free non-chromatic eye, 3 mm pupil\n"
                 "cubes focus red, road focus 20/160; modes sum/occlusion/behind vs ray-traced eye",
                 ("full",)),
}


def _bench_folder(context: FigureContext) -> Path:
    given = os.environ.get(BENCH_DIR_ENV, "").strip()
    if given:
        return Path(given)
    base = context.cache.folder if context.cache.folder is not None else context.folder()
    return base / "bench"


def make(context: FigureContext) -> list[Path]:
    import importlib

    bench = _bench_folder(context)
    folder = context.folder()
    panels, missing = [], []
    given = bool(os.environ.get(BENCH_DIR_ENV, "").strip())
    for name, (plot, title, sizes) in BENCHES.items():
        source = bench / plot
        if not source.is_file() and context.size.name in sizes:
            bench.mkdir(parents=True, exist_ok=True)
            context.say(f"running 'vrr bench {name} --quick --out {bench}'")
            module = importlib.import_module(f"vrr.bench.{name}")
            parser = argparse.ArgumentParser()
            parser.add_argument("--out")
            module.add_arguments(parser)
            module.run(parser.parse_args(["--out", str(bench), "--quick"]))
        target = folder / plot
        target.unlink(missing_ok=True)  # a plot of an earlier run is not this run's
        if source.is_file():
            shutil.copyfile(source, target)
            origin = f"${BENCH_DIR_ENV}/{plot}" if given else f"'vrr bench {name} --quick'"
            panels.append(Panel(title, target, note=f"from {origin}"))
        else:
            missing.append(name)
    footer = "Times from the machine that ran the benchmark; see its CSV."
    if missing:
        footer += "".join(f" 'vrr bench {name} --out out/bench' adds its plot here with "
                          f"{BENCH_DIR_ENV}=out/bench (minutes; run at --size full)."
                          for name in missing)
    sheet = contact_sheet(panels, context.out / "speed.png", title=f"speed: {TITLE}",
                          columns=max(1, min(2, len(panels))), panel_inches=7.0, footer=footer)
    return [sheet, *(p.path for p in panels)]
