"""``vrr bench noise``: the default render's noise, time and bias, before and after issue 23.

For each bundled scene at ``--width`` x ``--height`` (512 x 384) every configuration is rendered
twice, with seeds 1 and 2, and scored on the image as displayed
(:func:`vrr.quality.display_scores`):

* PSNR and SSIM of the seed-1 render against a converged render (``--converged-spp`` 4096 of
  Mitsuba's ``independent`` sampler, seed 1000, cached under ``--cache``: a sampler unlike the
  default's, so a bias of the default's would show; its own estimated noise is printed);
* the two seeds' agreement (PSNR of one against the other; the issue's target is 45 dB);
* the noise vrr estimated from the seed-1 render's two halves (:mod:`vrr.render.noise`), which
  should be about the seeds' PSNR + 3 dB;
* on the chart, the letters' edge sharpness: the gradient energy of the displayed luminance
  over the converged render's edge pixels, as a ratio to the converged render's (noise
  raises it, blur lowers it; the target is within 2 %).

The configurations: vrr 0.x's default (``independent``, 64 spp, the constant light sampled as
often as the directional one: ``ambient_weight=1``), each lever alone, both, and today's
default (``ldsampler``, ``ambient_weight=0``, spp planned for the noise target
:data:`vrr.render.scene.DEFAULT_NOISE_DB`). Times are the mean of the two seeds' renders
after one warm-up render per scene (kernel compilation excluded), same process, same run.
``--full`` adds the scenes at their own sizes (two seeds each; no converged render).
``--crops DIR`` writes 4x nearest-neighbour crops of the chart's smallest letters (0.x
default, today's default, converged) as PNG. ``--truth`` adds the ray-traced eye's truths:
vrr 0.x's sampler against today's (``sobol``, :mod:`vrr.render.pixel_pupil`) on
``--truth-scenes`` (road, cubes, a corpus scene), each render's noise estimated from its halves,
and the CPU time today's takes at equal noise (:func:`_truth`).
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import numpy as np

DESCRIPTION = "render noise: default renders' time, noise and bias against a converged render"

SCENES = ("cubes", "chart", "road")
#: name -> render_scene options. The lighting parameter ``ambient_weight`` is each bundled
#: scene's ``<default>`` (0 today; 1 is Mitsuba's default, what vrr 0.x rendered with).
CONFIGS = {
    "0.x default (independent, 64 spp)": dict(sampler="independent", spp=64, ambient_weight=1),
    "multijitter, 64 spp": dict(sampler="multijitter", spp=64, ambient_weight=1),
    "ldsampler, 64 spp": dict(sampler="ldsampler", spp=64, ambient_weight=1),
    "light set-up, 64 spp": dict(sampler="independent", spp=64, ambient_weight=0),
    "ldsampler + light set-up, 64 spp": dict(sampler="ldsampler", spp=64),
    "ldsampler + light set-up, 128 spp": dict(sampler="ldsampler", spp=128),
    "default (noise target 49 dB)": {},
}
OLD, NEW = "0.x default (independent, 64 spp)", "default (noise target 49 dB)"
#: Pixels whose converged gradient magnitude exceeds this fraction of its maximum are edges.
EDGE_FRACTION = 0.2
#: The chart's crop (rows, columns of the 512 x 384 frame): the 20/20 and 20/25 rows' centres.
CHART_CROP = (slice(204, 248), slice(206, 306))
CROP_SCALE = 4


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--width", type=int, default=512, help="frame width, px (default 512)")
    parser.add_argument("--height", type=int, default=384, help="frame height, px (default 384)")
    parser.add_argument("--scenes", default=",".join(SCENES), help="comma-separated scenes")
    parser.add_argument("--converged-spp", type=int, default=4096,
                        help="spp of the converged render (default 4096)")
    parser.add_argument("--cache", default="out/bench/noise_cache",
                        help="folder for the cached converged renders")
    parser.add_argument("--configs", default=None,
                        help="comma-separated configuration numbers (0-based; default all)")
    parser.add_argument("--full", action="store_true",
                        help="also the 0.x and today's defaults at the scenes' own sizes")
    parser.add_argument("--crops", default=None, metavar="DIR",
                        help="write 4x crops of the chart (0.x default, default, converged)")
    parser.add_argument("--truth", action="store_true",
                        help="also the ray-traced eye's truth: time at equal noise, 0.x and now")
    parser.add_argument("--truth-spp", default="1024", metavar="N",
                        help="spp of the 0.x truth (default 1024)")
    parser.add_argument("--truth-new-spp", default="1024,4096", metavar="N,N",
                        help="spp of today's truths (default 1024,4096)")
    parser.add_argument("--truth-sampler", default="sobol",
                        help="today's sampler for the truths (default sobol, the eye's default)")
    parser.add_argument("--truth-equal-spp", default="16384", metavar="N",
                        help="also the time at the noise of a 0.x truth of N spp (default "
                             "16384, the benchmarks' truths)")
    parser.add_argument("--truth-scenes", default="road", metavar="NAMES",
                        help="truth scenes: road, cubes, corpus (default road)")
    parser.add_argument("--truth-eye", default="keratoconus", help="eye preset (keratoconus)")
    parser.add_argument("--truth-focus", default="20/80", help="road target focused on (20/80)")


def _luminance(rgb: np.ndarray) -> np.ndarray:
    from vrr.io.png import srgb_encode
    from vrr.optics.pupil_size import luminance_cd_m2

    # the display's luma: Rec. 709 weights on the sRGB-encoded values
    return luminance_cd_m2(srgb_encode(np.clip(rgb.astype(np.float64), 0.0, 1.0)))


def edge_energy_ratio(image: np.ndarray, converged: np.ndarray) -> float:
    """Gradient energy of ``image`` over ``converged``'s edges, relative to ``converged``'s."""
    gy, gx = np.gradient(_luminance(converged))
    magnitude = np.hypot(gx, gy)
    edges = magnitude > EDGE_FRACTION * magnitude.max()
    ty, tx = np.gradient(_luminance(image))
    return float(np.sum((tx**2 + ty**2)[edges]) / np.sum(magnitude[edges] ** 2))


def _converged(scene: str, args, cache: Path):
    from vrr.io.atomic import atomic_path
    from vrr.render import render_scene

    path = cache / f"{scene}_{args.width}x{args.height}_{args.converged_spp}spp.npz"
    if path.exists():
        data = np.load(path)
        return data["rgb"], float(data["noise_db"]), float(data["seconds"])
    start = time.perf_counter()
    result = render_scene(scene, width=args.width, height=args.height, sampler="independent",
                          spp=args.converged_spp, seed=1000, progress=False)
    seconds = time.perf_counter() - start
    cache.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as temp, open(temp, "wb") as handle:
        np.savez(handle, rgb=result.rgb, noise_db=result.noise.psnr_db, seconds=seconds)
    return result.rgb, result.noise.psnr_db, seconds


def _pair(scene: str, width: int, height: int, options: dict):
    from vrr.render import render_scene

    renders, seconds = [], []
    for seed in (1, 2):
        start = time.perf_counter()
        renders.append(render_scene(scene, width=width, height=height, seed=seed,
                                    progress=False, **options))
        seconds.append(time.perf_counter() - start)
    return renders, float(np.mean(seconds))


def _write_crops(folder: Path, crops: dict[str, np.ndarray]) -> None:
    from vrr.io.png import write_png

    folder.mkdir(parents=True, exist_ok=True)
    for name, rgb in crops.items():
        big = np.repeat(np.repeat(rgb[CHART_CROP], CROP_SCALE, axis=0), CROP_SCALE, axis=1)
        path = write_png(folder / f"render-noise-chart-{name}.png", np.clip(big, 0.0, 1.0))
        print(f"saved {path}")


def run(args: argparse.Namespace) -> int:
    from vrr.quality import display_scores

    out, cache = Path(args.out), Path(args.cache)
    out.mkdir(parents=True, exist_ok=True)
    names = list(CONFIGS)
    if args.configs:
        names = [names[int(k)] for k in args.configs.split(",")]
    rows = []
    header = (f"{'scene':14s} {'configuration':34s} {'seconds':>7s} {'x 0.x':>6s} "
              f"{'spp':>5s} {'PSNR':>6s} {'SSIM':>6s} {'seeds':>6s} {'est.':>6s} {'edges':>6s}")
    print(header)
    print("-" * len(header))
    for scene in [name for name in args.scenes.split(",") if name]:
        converged, converged_db, converged_s = _converged(scene, args, cache)
        print(f"{scene:14s} converged: {args.converged_spp} spp independent, estimated noise "
              f"{converged_db:.1f} dB, {converged_s:.0f} s", flush=True)
        _pair(scene, 64, 48, {"spp": 4})  # warm-up: kernels compiled once
        base_s = None
        for name in names:
            (first, second), seconds = _pair(scene, args.width, args.height, CONFIGS[name])
            base_s = seconds if name == OLD else base_s
            psnr, ssim = display_scores(first.rgb, converged)
            seeds, _ = display_scores(first.rgb, second.rgb)
            edges = edge_energy_ratio(first.rgb, converged) if scene == "chart" else float("nan")
            row = dict(scene=scene, size=f"{args.width}x{args.height}", config=name,
                       seconds=seconds, relative_time=seconds / base_s if base_s else float("nan"),
                       spp=first.noise.spp, psnr_db=psnr, ssim=ssim, seeds_psnr_db=seeds,
                       estimated_noise_db=first.noise.psnr_db, edge_energy_ratio=edges,
                       converged_noise_db=converged_db)
            rows.append(row)
            _print_row(row)
            crops = args.crops and (args.width, args.height) == (512, 384)
            if crops and scene == "chart" and name in (OLD, NEW):
                key = "before" if name == OLD else "after"
                _write_crops(Path(args.crops), {key: first.rgb})
        if args.crops and (args.width, args.height) == (512, 384) and scene == "chart":
            _write_crops(Path(args.crops), {"converged": converged})
    if args.full:
        rows += _full_size([name for name in args.scenes.split(",") if name])
    if args.truth:
        rows += _truth(args)
    _save(out, rows)
    return 0


def _truth_view(name: str, args) -> tuple[object, dict, dict]:
    """``(scene, render_scene options, old light set-up)`` of a truth scene of ``--truth-scenes``.

    ``road`` and ``cubes`` through ``--truth-eye`` (chromatic off) focused on ``--truth-focus``
    (the cubes: their nearest target); ``corpus``: the report set's first occlusion scene
    (:mod:`vrr.bench.corpus`), emissive, through its own eye at its own focus.
    """
    from vrr.render import targets

    frame = dict(width=args.width, height=args.height, progress=False)
    if name == "corpus":
        from vrr.bench.corpus import REPORT_SEED, corpus_scene

        scene = corpus_scene(REPORT_SEED, 0, width=args.width, height=args.height)
        path = scene.write(Path(args.cache) / "corpus")
        return path, dict(frame, eye=scene.eye_spec.eye(), pitch_arcmin=scene.pitch_arcmin,
                          focus_distance_m=scene.focus_distance_m), {}
    named = targets(name)
    focus = named[args.truth_focus] if args.truth_focus in named else min(named.values())
    return name, dict(frame, eye=args.truth_eye, chromatic="none", focus_distance_m=focus), dict(
        ambient_weight=1)


def _equal_noise(target_db: float, renders: list[tuple[int, float, float]]) -> tuple[float, float]:
    """Samples and CPU seconds at which ``renders`` ``(spp, noise_db, cpu_s)`` reach ``target_db``.

    Interpolated (extrapolated beyond them) on the line through the two renders nearest the
    target in noise, dB against log spp; the time at that spp's CPU cost per sample.
    """
    ranked = sorted(renders, key=lambda r: abs(r[1] - target_db))[:2]
    (n0, db0, s0), (n1, db1, s1) = sorted(ranked)
    slope = (db1 - db0) / math.log10(n1 / n0)
    spp = n0 * 10.0 ** ((target_db - db0) / slope)
    nearest = min(ranked, key=lambda r: abs(r[1] - target_db))
    return spp, spp * nearest[2] / nearest[0]


def _truth(args) -> list[dict]:
    """The ray-traced eye's truths: vrr 0.x's sampler against today's, time at equal noise.

    For each of ``--truth-scenes``: 0.x's truth (``independent``, Mitsuba's light set-up) at
    ``--truth-spp`` and today's (``--truth-sampler``, default the eye's default) at each of
    ``--truth-new-spp``, one after the other in this process after a warm-up, each with its
    noise estimated from its two halves. Times are CPU seconds of this process (the machine is
    shared; wall seconds are printed too). Equal noise: today's spp for 0.x's measured noise,
    and for the noise of 0.x's truth at ``--truth-equal-spp`` (the benchmarks' 16384), whose
    noise and time follow exactly from the measured one (independent samples: variance and
    time both scale as 1/spp and spp); today's from :func:`_equal_noise`.
    """
    from vrr.render import render_scene

    rows = []
    nan = float("nan")
    for name in [n for n in args.truth_scenes.split(",") if n]:
        scene, view, old_lights = _truth_view(name, args)
        for sampler in ("independent", args.truth_sampler):  # warm-up: kernels compiled once
            render_scene(scene, spp=4, sampler=sampler, **dict(view, width=64, height=48))
        lights = ", Mitsuba's lights" if old_lights else ""
        runs = [(f"truth 0.x (independent{lights})", int(args.truth_spp),
                 dict(sampler="independent", **old_lights))]
        runs += [(f"truth {args.truth_sampler}", int(n), dict(sampler=args.truth_sampler))
                 for n in args.truth_new_spp.split(",")]
        measured = []
        for k, (config, spp, options) in enumerate(runs):
            wall, cpu = time.perf_counter(), time.process_time()
            result = render_scene(scene, spp=spp, seed=11 + k, **options, **view)
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            measured.append((spp, result.noise.psnr_db, cpu))
            row = dict(scene=f"{name}+eye", size=f"{args.width}x{args.height}", config=config,
                       seconds=wall, cpu_seconds=cpu, relative_time=cpu / measured[0][2],
                       spp=result.noise.spp, psnr_db=nan, ssim=nan, seeds_psnr_db=nan,
                       estimated_noise_db=result.noise.psnr_db, edge_energy_ratio=nan,
                       converged_noise_db=nan)
            rows.append(row)
            _print_row(row)
        old_spp, old_db, old_cpu = measured[0]
        for equal_spp in (old_spp, int(args.truth_equal_spp)):
            target = old_db + 10.0 * math.log10(equal_spp / old_spp)
            old_s = old_cpu * equal_spp / old_spp
            spp, cpu = _equal_noise(target, measured[1:])
            how = "measured" if equal_spp == old_spp else "from the measured one, 1/spp"
            print(f"truth {name}: 0.x at {equal_spp} spp ({how}) {target:.2f} dB, "
                  f"{old_s:.1f} CPU s; "
                  f"{args.truth_sampler} reaches it at ~{spp:.0f} spp, {cpu:.1f} CPU s: "
                  f"{cpu / old_s:.2f} of the time", flush=True)
            rows.append(dict(rows[-1], config=f"{args.truth_sampler} at 0.x {equal_spp} spp's "
                             "noise (interpolated)", seconds=nan, cpu_seconds=cpu,
                             relative_time=cpu / old_s, spp=int(round(spp)),
                             estimated_noise_db=target))
    return rows


def _full_size(scenes: list[str]) -> list[dict]:
    from vrr.quality import display_scores
    from vrr.render.scene import scene_defaults
    from vrr.resources import scene_path

    rows = []
    for scene in scenes:
        declared = scene_defaults(scene_path(scene))
        width, height = int(declared["width"]), int(declared["height"])
        base_s = None
        for name in (OLD, NEW):
            (first, second), seconds = _pair(scene, width, height, CONFIGS[name])
            base_s = seconds if name == OLD else base_s
            seeds, _ = display_scores(first.rgb, second.rgb)
            nan = float("nan")
            row = dict(scene=scene, size=f"{width}x{height}", config=name, seconds=seconds,
                       relative_time=seconds / base_s, spp=first.noise.spp, psnr_db=nan,
                       ssim=nan, seeds_psnr_db=seeds, estimated_noise_db=first.noise.psnr_db,
                       edge_energy_ratio=nan, converged_noise_db=nan)
            rows.append(row)
            _print_row(row)
    return rows


def _print_row(row: dict) -> None:
    print(f"{row['scene'] + ' ' + row['size']:14s} {row['config']:34s} {row['seconds']:7.2f} "
          f"{row['relative_time']:6.2f} {row['spp']:5d} {row['psnr_db']:6.2f} {row['ssim']:6.3f} "
          f"{row['seeds_psnr_db']:6.2f} {row['estimated_noise_db']:6.2f} "
          f"{row['edge_energy_ratio']:6.3f}", flush=True)


def _save(out: Path, rows: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vrr.io.atomic import atomic_path

    table = out / "render_noise.csv"
    with atomic_path(table) as temp, open(temp, "w", newline="") as handle:
        fields = list(dict.fromkeys(key for row in rows for key in row))
        writer = csv.DictWriter(handle, fieldnames=fields, restval=float("nan"))
        writer.writeheader()
        writer.writerows(rows)
    figure, axis = plt.subplots(figsize=(8, 4))
    for scene in dict.fromkeys(row["scene"] + " " + row["size"] for row in rows):
        mine = [row for row in rows if row["scene"] + " " + row["size"] == scene]
        axis.plot([row["seconds"] for row in mine], [row["seeds_psnr_db"] for row in mine],
                  "o-", label=scene)
    axis.axhline(45.0, color="grey", linestyle="--", label="target: seeds agree to 45 dB")
    axis.set_xlabel("render time, s (shared 2-core machine)")
    axis.set_ylabel("two seeds' PSNR as displayed, dB")
    axis.legend(fontsize=8)
    figure.tight_layout()
    plot = out / "render_noise.png"
    with atomic_path(plot) as temp:
        figure.savefig(temp, format="png", dpi=100)
    plt.close(figure)
    print(f"saved {table} and {plot}")
