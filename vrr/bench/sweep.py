"""``vrr bench sweep``: frames per second against the number of Dask workers, and Dask's overhead.

A synthetic 128 × 96 input (a texture in four depth bands, 0.4 to 3.2 m, with a named target)
is swept over four eyes × four focus distances at one pupil (16 frames; ``--quick``: 2 × 4 at
64 × 48). The PSFs come from an on-disk cache in a temporary folder, filled once first
(its cold time is on its own row), so every timed path does the same work: simulate, score,
encode, write.

* ``loop``: the plain loop, no Dask (plan, then ``render_frame`` and ``store_frame`` one task
  after the other), in a fresh process with its imports done, as each Dask worker starts: the
  baseline. ``loop, this process (warm)`` is the same loop where everything ran before (its
  module-level caches warm), for scale.
* ``dask N``: :func:`vrr.sweep` on an embedded local cluster of ``N`` single-thread worker
  processes (started before timing; its start time is a column), from the same plan.

Each timed path runs ``--repeat`` times (the loop in one fresh process, each cluster size on
one cluster) and the fastest is kept. Columns: wall ``seconds`` and ``frames_per_s``;
``speedup_vs_loop`` (against the loop of the same run); ``frame_s_mean``, the mean of the frames'
own times (``seconds`` in metrics.csv,
measured inside the worker); ``cpu_s_per_frame``, CPU seconds per frame of every process
involved (this one, with the embedded scheduler and the client's writes, plus every worker:
Dask's own work included), the comparison that contention from other jobs distorts least;
``outside_frames_ms``, wall time per frame not spent inside
frames (``(wall − Σ frame / workers) / frames``: planning, scheduling, sending the input and
the frames back, the client's writes); and on the one-worker row ``overhead_ms_per_task``,
``(t_dask1 − t_loop) / frames``, which also holds any slowdown of the work itself in a worker
process and the noise of other jobs, and ``cpu_overhead_ms_per_task``, the same from CPU
seconds. vrr's FFTs already use every core (``scipy.fft`` ``workers=-1``), so the loop is not
single-core, and each worker's FFT threads compete with the other workers'. On a shared
machine other processes take cores too: the CPU count is printed, and more workers than free
cores only add contention.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import platform
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from vrr.bench.repeat import add_repeat, repeat_count
from vrr.cli.options import add_pupil

DESCRIPTION = "sweeps on Dask: frames per second against workers, and overhead per task"

EYES = ("emmetrope", "myope-2d", "typical-6mm", "astigmatic")
FOCUS = (0.5, 1.0, "inf", "far")
DEPTHS_M = (0.4, 0.8, 1.6, 3.2)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true",
                        help="2 eyes x 4 focus at 64x48 (default 4 x 4 at 128x96)")
    parser.add_argument("--workers", default=None, metavar="N,N,...",
                        help="worker counts to time (default 1 to the CPU count)")
    add_pupil(parser, default=3.0, help="viewing pupil, mm (default 3)")
    add_repeat(parser)


def _input(folder: Path, width: int, height: int) -> Path:
    import vrr
    from vrr.io.exr import format_targets

    rng = np.random.default_rng(1)
    coarse = rng.random((height // 4 + 1, width // 4 + 1, 3))
    rgb = 0.8 * np.kron(coarse, np.ones((4, 4, 1)))[:height, :width]
    band = np.minimum(np.arange(width) * len(DEPTHS_M) // width, len(DEPTHS_M) - 1)
    depth = np.broadcast_to(np.asarray(DEPTHS_M)[band], (height, width))
    return vrr.write_exr(folder / "bench.exr", rgb.astype(np.float32), depth.astype(np.float32),
                         attributes={"vrr.targets": format_targets({"far": DEPTHS_M[-1]})})


def _spec(folder: Path, eyes: tuple[str, ...], pupil_mm: float):
    from vrr.sweeps import SweepSpec

    return SweepSpec.from_dict({"inputs": ["bench.exr"], "eyes": list(eyes),
                                "focus": list(FOCUS), "pupils_mm": [pupil_mm],
                                "format": "png"}, folder)


def _loop(spec, out: Path) -> tuple[float, list[dict], float]:
    """Wall seconds, rows and this process's CPU seconds of the plain loop."""
    from vrr.sweeps import plan_sweep
    from vrr.sweeps.frame import render_frame
    from vrr.sweeps.records import store_frame, write_metrics

    cpu = time.process_time()
    start = time.perf_counter()
    plan = plan_sweep(spec, out)
    out.mkdir(parents=True, exist_ok=True)
    rows = [store_frame(out, task, render_frame(plan.scenes[task.input_index], task))
            for task in plan.pending]
    write_metrics(out, rows)
    return time.perf_counter() - start, rows, time.process_time() - cpu


def _fresh_loop(spec, out: Path, repeat: int) -> tuple[float, list[dict], float]:
    """The fastest of ``repeat`` :func:`_loop` runs in a new process, its imports done first
    (as a Dask worker's are)."""
    _warm_imports()
    return min((_loop(spec, out / f"run{k}") for k in range(repeat)), key=lambda r: r[0])


def _warm_imports() -> None:
    """Import in a worker what a frame uses, so the first timed frame pays no imports."""
    import importlib

    for name in ("vrr.layered", "vrr.pointspread", "vrr.quality", "vrr.io.png", "vrr.io.exr",
                 "vrr.sweeps.frame", "scipy.fft", "skimage.metrics", "PIL.Image", "png"):
        importlib.import_module(name)


def run(args: argparse.Namespace) -> int:
    from vrr.io.atomic import write_csv_rows
    from vrr.pointspread.cache import cache_folder

    cores = os.cpu_count() or 1
    counts = (list(range(1, cores + 1)) if args.workers is None
              else [int(n) for n in str(args.workers).split(",") if n.strip()])
    if not counts or min(counts) < 1:
        raise ValueError(f"--workers must list counts >= 1, got {args.workers!r}")
    repeat = repeat_count(args)
    width, height = (64, 48) if args.quick else (128, 96)
    eyes = EYES[:2] if args.quick else EYES
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"machine: {platform.machine()}, {cores} CPUs, Python {platform.python_version()}; "
          f"{len(eyes)} eyes x {len(FOCUS)} focus at {width}x{height}, pupil {args.pupil:g} mm, "
          f"best of {repeat}")
    rows: list[dict] = []
    with tempfile.TemporaryDirectory(prefix="vrr-bench-sweep-") as scratch:
        folder = Path(scratch)
        _input(folder, width, height)
        spec = _spec(folder, eyes, args.pupil)
        with cache_folder(folder / "psf-cache"):  # the workers inherit it
            rows, loop = _time_loops(spec, folder, repeat)
            frames = rows[-1]["frames"]
            for count in counts:
                rows.append(_time_cluster(spec, folder, count, repeat, loop))
                print(_line(rows[-1]), flush=True)
    base = rows[-len(counts) - 1]  # the fresh-process loop
    for row in rows:
        if row["workers"] == 1:
            row["overhead_ms_per_task"] = round(1e3 * (row["seconds"] - loop) / frames, 1)
            row["cpu_overhead_ms_per_task"] = round(
                1e3 * (row["cpu_s_per_frame"] - base["cpu_s_per_frame"]), 1)
    print()
    for row in rows:
        print(_line(row))
    table = out / "sweep.csv"
    write_csv_rows(table, rows)
    _plot(rows, out / "sweep.png", cores)
    print(f"wrote {table} and {out / 'sweep.png'}")
    return 0


def _time_loops(spec, folder: Path, repeat: int) -> tuple[list[dict], float]:
    """The loop's rows (cold, warm in this process, fresh process) and the baseline's seconds."""
    from vrr.pointspread import clear_cache

    clear_cache()
    _warm_imports()
    cold, done, cpu = _loop(spec, folder / "cold")
    rows = [_row("loop, cold PSF cache (fills it)", 0, cold, done, None, None, cpu)]
    clear_cache()  # from here on every path reads its PSFs from the disk cache
    warm, done, cpu = _loop(spec, folder / "warm")
    rows.append(_row("loop, this process (warm)", 0, warm, done, None, None, cpu))
    # the baseline: a fresh process, like each Dask worker (no caches of this one)
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        loop, done, cpu = pool.submit(_fresh_loop, spec, folder / "loop", repeat).result()
    rows.append(_row("loop", 0, loop, done, loop, None, cpu))
    return rows, loop


def _time_cluster(spec, folder: Path, count: int, repeat: int, loop: float) -> dict:
    """The row of the fastest of ``repeat`` sweeps on one embedded cluster of ``count``."""
    from vrr.sweeps import local_cluster, sweep

    start = time.perf_counter()
    with local_cluster(count) as client:
        client.run(_warm_imports)
        started = time.perf_counter() - start
        runs = []
        for k in range(repeat):
            cpu = _cpu_seconds(client)
            begin = time.perf_counter()
            result = sweep(spec, folder / f"dask{count}-{k}", client, progress=False)
            seconds = time.perf_counter() - begin
            if not result.ok:
                raise RuntimeError(f"dask {count}: {result.computed} of {result.planned} made")
            runs.append((seconds, result, _cpu_seconds(client) - cpu))
    seconds, result, cpu = min(runs, key=lambda r: r[0])
    return _row(f"dask {count}", count, seconds, result.rows, loop, started, cpu)


def _cpu_seconds(client) -> float:
    """CPU seconds used so far by this process (client and scheduler) and every worker."""
    return time.process_time() + sum(client.run(time.process_time).values())


def _row(path: str, workers: int, seconds: float, frames: list[dict], loop: float | None,
         started: float | None, cpu: float) -> dict:
    count = len(frames)
    work = sum(float(r["seconds"]) for r in frames)
    return {"path": path, "workers": workers, "frames": count, "seconds": round(seconds, 3),
            "frames_per_s": round(count / seconds, 3),
            "frame_s_mean": round(work / count, 4),
            "cpu_s_per_frame": round(cpu / count, 4),
            # wall time not spent inside the frames' own work (per frame, over the workers)
            "outside_frames_ms": round(1e3 * (seconds - work / max(workers, 1)) / count, 1),
            "speedup_vs_loop": round(loop / seconds, 3) if loop else "",
            "cluster_start_s": round(started, 2) if started is not None else "",
            "overhead_ms_per_task": "", "cpu_overhead_ms_per_task": ""}


def _line(row: dict) -> str:
    extra = f"  x{row['speedup_vs_loop']} vs loop" if row["speedup_vs_loop"] != "" else ""
    if row["cluster_start_s"] != "":
        extra += f"  (cluster start {row['cluster_start_s']} s)"
    if row["overhead_ms_per_task"] != "":
        extra += (f"  overhead {row['overhead_ms_per_task']} ms/task wall, "
                  f"{row['cpu_overhead_ms_per_task']} ms/task CPU")
    return (f"  {row['path']:34s} {row['frames']:3d} frames {row['seconds']:8.2f} s "
            f"{row['frames_per_s']:7.2f} frames/s  frame {row['frame_s_mean']:.3f} s, "
            f"CPU {row['cpu_s_per_frame']:.3f} s/frame, outside "
            f"{row['outside_frames_ms']:6.1f} ms/frame{extra}")


def _plot(rows: list[dict], path: Path, cores: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vrr.figures.sheet import save_figure

    dask = [r for r in rows if r["workers"]]
    loop = next(r for r in rows if r["path"] == "loop")
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot([r["workers"] for r in dask], [r["frames_per_s"] for r in dask], "o-",
            label="vrr sweep on a local Dask cluster")
    ax.axhline(loop["frames_per_s"], color="grey", ls="--", label="plain loop, one process")
    ax.axvline(cores, color="tab:red", lw=0.8, ls=":", label=f"{cores} CPUs")
    ax.set(xlabel="worker processes", ylabel="frames per second",
           title=f"{loop['frames']} frames, warm on-disk PSF cache")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
