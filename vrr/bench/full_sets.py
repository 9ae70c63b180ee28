"""Whole PSF sets, as one eye's simulation asks for them: the ``Full sets`` table of ``vrr bench
psf``.

A set is :data:`PLANES_DPT` (41 planes, 0-10 D in 0.25 D) × :func:`vrr.psf_rgb` at 0.5′ per
pixel, ``auto`` method, for each preset in :data:`FULL_SET_EYES` in a chromatic mode. Four
timings per eye and mode:

* **cold**: computed in this process with the cache off, one ``psf_rgb`` after another (the
  PSF engine's own cost);
* **cold, threads**: the same with :func:`vrr.pointspread.psf_rgb_planes` (the sets over
  :func:`~vrr.threads.thread_count` worker threads), as ``vrr.simulate`` asks;
* **cold, cached**: a fresh process writing a fresh on-disk cache through ``psf_rgb_planes``
  (what a first run pays, interpreter start and imports included);
* **warm**: a second fresh process reading that cache (what a second run of anything pays).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

from vrr.bench.table import print_table
from vrr.optics.eyefile import load_eye
from vrr.pointspread import psf_rgb, psf_rgb_planes
from vrr.threads import thread_count

__all__ = ["FULL_SET_EYES", "PLANES_DPT", "full_set_seconds", "full_set_rows", "print_full_sets"]

#: Presets timed (small to large pupils and aberrations).
FULL_SET_EYES = ("emmetrope", "typical-6mm", "lasik-night", "keratoconus")
#: ``--quick``: the smallest eye only, in the default mode only.
QUICK_FULL_SET_EYES = ("emmetrope",)
#: Chromatic modes timed: ``luminance`` (vrr's default) in all three ways, ``retinal`` cold.
MODES = ("luminance", "retinal")
QUICK_MODES = ("luminance",)
#: The planes of a set, D.
PLANES_DPT = tuple(0.25 * k for k in range(41))
PITCH_ARCMIN = 0.5


def full_set_seconds(
    name: str, mode: str, *, cache: bool = False, planes: tuple[float, ...] | None = None,
    threads: int = 1,
) -> float:
    """Seconds for the set (``planes``, default :data:`PLANES_DPT`) of preset ``name`` in
    chromatic ``mode``, in this process: one ``psf_rgb`` after another (``threads=1``) or
    :func:`~vrr.pointspread.psf_rgb_planes` over ``threads``."""
    eye = load_eye(name, chromatic=mode)
    planes = PLANES_DPT if planes is None else planes
    start = time.perf_counter()
    if threads == 1:
        for defocus in planes:
            psf_rgb(eye, defocus_dpt=defocus, pitch_arcmin=PITCH_ARCMIN, cache=cache)
    else:
        psf_rgb_planes(eye, planes, threads=threads, pitch_arcmin=PITCH_ARCMIN, cache=cache)
    return time.perf_counter() - start


def _process_seconds(name: str, mode: str, folder: str) -> float:
    """Wall seconds of a fresh interpreter computing (or reading) the set with ``folder`` as
    cache."""
    env = {**os.environ, "VRR_PSF_CACHE": folder}
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "vrr.bench.full_sets", name, mode, *map(repr, PLANES_DPT)],
        check=True, env=env, stdout=subprocess.DEVNULL,
    )
    return time.perf_counter() - start


def full_set_rows(*, quick: bool = False) -> list[dict]:
    """One row per eye and mode: cold (in process), and for luminance cold-cached and warm."""
    from tqdm import tqdm

    rows = []
    eyes = QUICK_FULL_SET_EYES if quick else FULL_SET_EYES
    for name in tqdm(eyes, desc="full psf sets", disable=None):
        for mode in QUICK_MODES if quick else MODES:
            row = {"eye": name, "mode": mode, "planes": len(PLANES_DPT),
                   "cold_s": full_set_seconds(name, mode),
                   "cold_threads_s": full_set_seconds(name, mode, threads=thread_count()),
                   "threads": thread_count(), "cold_cached_s": float("nan"),
                   "warm_s": float("nan")}
            if mode == "luminance":
                with tempfile.TemporaryDirectory(prefix="vrr-bench-cache-") as folder:
                    row["cold_cached_s"] = _process_seconds(name, mode, folder)
                    row["warm_s"] = _process_seconds(name, mode, folder)
            rows.append(row)
    return rows


def print_full_sets(rows: list[dict]) -> None:
    print_table(
        f"{'eye':<12} {'mode':<10} {'cold s':>8} {'cold, threads s':>16} {'cold, cached s':>15} "
        f"{'warm s':>8}",
        (f"{r['eye']:<12} {r['mode']:<10} {r['cold_s']:8.2f} {r['cold_threads_s']:16.2f} "
         f"{r['cold_cached_s']:15.2f} {r['warm_s']:8.2f}" for r in rows),
        title=f"Full sets: {len(PLANES_DPT)} planes (0-10 D) x psf_rgb, auto, {PITCH_ARCMIN}' "
              f"pitch (threads: {thread_count()}; warm and cold-cached: fresh processes, "
              "imports included)",
    )


def _main(argv: list[str]) -> None:
    """The child process of :func:`_process_seconds`: the set, cached as VRR_PSF_CACHE says."""
    name, mode, *planes = argv
    seconds = full_set_seconds(name, mode, cache=True, planes=tuple(map(float, planes)),
                               threads=thread_count())
    print(f"{seconds:.3f}")


if __name__ == "__main__":
    _main(sys.argv[1:])
