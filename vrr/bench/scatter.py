"""``vrr bench scatter``: what the eye's intraocular scatter adds to a warm frame, and its error.

For each case a seeded RGB-D frame (a textured ground receding from 0.1 m to 60 m under a sky,
as the road; the night case in cd/m²: a 0.003 cd/m² sky, a ground of 0.01-1 cd/m², street
lamps of 1e4 and a pair of headlamps of 1e5 cd/m²) is simulated with warm PSFs,
``scatter=False`` and ``scatter=True`` interleaved (off-on, then on-off), ``--repeats`` times
each in the same process; the medians and their ratio are the cost, next to
:func:`vrr.layered.scatter.scatter_light` alone (its kernels cached, as in a warm frame). A
machine unit, the median seconds of a fixed float64 FFT convolution (512 × 512) timed between
the runs, gives the seconds in units of the same run's machine (``off_units``, ``on_units``).
The error row is the validation of the tests, printed: a point source's veil at 2°, 4°, 8°,
12° through the coarse level against the CIE 146 General equation, at 2′ pixels.

Saves ``scatter.csv`` (timings) and ``scatter_veil.csv`` (veil errors) under ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import platform
import time
from pathlib import Path

import numpy as np

DESCRIPTION = "intraocular scatter: seconds it adds to a warm frame, veil error against CIE 146"

#: (name, width, height, pitch_arcmin, overscan_px, eye, night).
CASES = (
    ("road 0.5'", 1024, 768, 0.5, 8, "presbyope-60", False),
    ("night 2'", 640, 360, 2.0, 8, "cataract-advanced", True),
)
ANGLES_DEG = (2.0, 4.0, 8.0, 12.0)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--repeats", type=int, default=5, help="timed runs of each (default 5)")
    parser.add_argument("--quick", action="store_true", help="the night case only, 3 repeats")


def _frame(width: int, height: int, pitch_arcmin: float, margin: int, night: bool = False):
    """Seeded texture on a ground plane 1.2 m below the eye under an infinitely far sky; with
    ``night``, in cd/m² with lamps and headlamps (module notes)."""
    rng = np.random.default_rng(25)
    h, w = height + 2 * margin, width + 2 * margin
    rgb = rng.random((h, w, 3)).astype(np.float32)
    below = (np.arange(h) - (h - 1) / 2.0) * math.radians(pitch_arcmin / 60.0)
    depth = np.where(below > 0, 1.2 / np.tan(np.maximum(below, 1e-9)), np.inf)
    depth = np.clip(depth, 0.1, np.inf)
    depth = np.where(depth > 60.0, np.inf, depth)
    depth = np.repeat(depth[:, None], w, axis=1).astype(np.float32)
    if night:
        rgb = np.where(np.isinf(depth)[..., None], np.float32(0.003), 0.01 + rgb)
        for x in np.linspace(0.1, 0.9, 5):  # lamps above the horizon, 3 x 3 px
            y, c = int(0.4 * h), int(x * w)
            rgb[y - 1:y + 2, c - 1:c + 2] = 1e4
        for c in (int(0.47 * w), int(0.53 * w)):  # headlamps on the horizon, 2 x 2 px
            rgb[h // 2:h // 2 + 2, c:c + 2] = 1e5
    return rgb.astype(np.float32), depth


def machine_unit_s(repeats: int = 5) -> float:
    """Median seconds of a fixed float64 FFT convolution (512 × 512): the same run's machine."""
    import scipy.fft as sfft

    data = np.random.default_rng(0).random((512, 512))
    kernel = sfft.rfft2(np.random.default_rng(1).random((512, 512)))
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        sfft.irfft2(sfft.rfft2(data) * kernel, s=data.shape)
        times.append(time.perf_counter() - started)
    return float(np.median(times))


def _time_case(name, width, height, pitch, margin, eye_name, night, repeats) -> dict:
    import warnings

    import vrr
    from vrr.layered.scatter import scatter_light

    rgb, depth = _frame(width, height, pitch, margin, night)
    eye = vrr.load_eye(eye_name)
    kwargs = dict(focus_distance_m=math.inf, pitch_arcmin=pitch, overscan_px=margin,
                  progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for scatter in (False, True):  # warm: PSFs and the scatter kernel
            vrr.simulate(rgb, depth, eye, scatter=scatter, **kwargs)
        times = {False: [], True: []}
        units = []
        for rep in range(repeats):
            # alternately off-on and on-off: a frame runs after each kind equally often (the
            # allocator's state after the scatter's FFTs changes the next composite's time)
            for scatter in (False, True) if rep % 2 == 0 else (True, False):
                started = time.perf_counter()
                vrr.simulate(rgb, depth, eye, scatter=scatter, **kwargs)
                times[scatter].append(time.perf_counter() - started)
            units.append(machine_unit_s(1))
    alone = []
    for _ in range(repeats):
        started = time.perf_counter()
        scatter_light(rgb, eye.glare_spread, pitch_arcmin=pitch, margin_px=margin)
        alone.append(time.perf_counter() - started)
    off, on = float(np.median(times[False])), float(np.median(times[True]))
    unit = float(np.median(units))
    return {"case": name, "frame": f"{width}x{height}+{margin}", "pitch_arcmin": pitch,
            "eye": eye_name, "off_s": off, "on_s": on, "ratio": on / off,
            "scatter_alone_s": float(np.median(alone)), "unit_s": unit,
            "off_units": off / unit, "on_units": on / unit,
            "load_average_1min": os.getloadavg()[0]}


def veil_errors() -> list[dict]:
    """The point-source veil at :data:`ANGLES_DEG` against CIE 146 (2′ pixels; as the tests)."""
    from vrr.layered.scatter import scatter_light
    from vrr.optics.scatter import GlareSpread, cie_general_deg_sr

    pitch, n = 2.0, 2 * 370 + 1
    image = np.zeros((n, n, 3), np.float32)
    image[n // 2, n // 2] = 1.0
    e_glare = math.radians(pitch / 60.0) ** 2
    rows = []
    for age in (25.0, 70.0):
        for p in (0.5, 1.0):
            glare = GlareSpread.from_age(age, p)
            out = scatter_light(image, glare, pitch_arcmin=pitch)[..., 0]
            c = n // 2
            row = {"age": age, "pigmentation": p}
            for theta in ANGLES_DEG:
                k = int(round(theta * 60.0 / pitch))
                veil = (out[c, c + k] + out[c, c - k] + out[c + k, c] + out[c - k, c]) / 4.0
                cie = float(cie_general_deg_sr(theta, glare.age_factor, p))
                row[f"err_{theta:g}deg"] = veil / e_glare / cie - 1.0
            rows.append(row)
    return rows


def _write(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as handle:
        handle.write(f"# vrr bench scatter, {platform.node()}, {os.cpu_count()} cpus\n")
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def run(args: argparse.Namespace) -> int:
    from vrr.bench.table import print_table

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cases = CASES[1:] if args.quick else CASES
    repeats = 3 if args.quick else max(1, int(args.repeats))
    rows = [_time_case(*case, repeats) for case in cases]
    print_table(f"{'case':10s} {'frame':>14s} {'eye':>18s} {'off s':>7s} {'on s':>7s} "
                f"{'ratio':>6s} {'scatter s':>9s} {'unit s':>7s} {'off u':>6s} {'on u':>6s}",
                (f"{r['case']:10s} {r['frame']:>14s} {r['eye']:>18s} {r['off_s']:7.3f} "
                 f"{r['on_s']:7.3f} {r['ratio']:6.3f} {r['scatter_alone_s']:9.3f} "
                 f"{r['unit_s']:7.4f} {r['off_units']:6.1f} {r['on_units']:6.1f}" for r in rows),
                title=f"warm frames, medians of {repeats} (same process, ABBA-interleaved; unit: a "
                      f"512x512 float64 FFT convolution; load {os.getloadavg()[0]:.1f})")
    _write(out / "scatter.csv", rows)
    veils = veil_errors()
    print_table(f"{'age':>4s} {'p':>4s} " + " ".join(f"{t:>7g}°" for t in ANGLES_DEG),
                (f"{r['age']:4g} {r['pigmentation']:4g} "
                 + " ".join(f"{100 * r[f'err_{t:g}deg']:+7.2f}%" for t in ANGLES_DEG)
                 for r in veils),
                title="point-source veil against the CIE 146 General equation (2' pixels)")
    _write(out / "scatter_veil.csv", veils)
    print(f"saved {out / 'scatter.csv'} and {out / 'scatter_veil.csv'}")
    return 0
