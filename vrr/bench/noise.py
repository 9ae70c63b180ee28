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
default, today's default, converged) as PNG.
"""

from __future__ import annotations

import argparse
import csv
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
    parser.add_argument("--truth-new-spp", default="128,256", metavar="N,N",
                        help="spp of today's truths (default 128,256)")
    parser.add_argument("--truth-eye", default="keratoconus", help="eye preset (keratoconus)")
    parser.add_argument("--truth-focus", default="20/80", help="road target focused on (20/80)")


def _luminance(rgb: np.ndarray) -> np.ndarray:
    from vrr.io.png import srgb_encode

    shown = srgb_encode(np.clip(rgb.astype(np.float64), 0.0, 1.0))
    return shown @ np.array([0.2126, 0.7152, 0.0722])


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


def _truth(args) -> list[dict]:
    """The road through the eye (chromatic off): 0.x's truth, and today's at fewer samples.

    Each render is timed once (after a warm-up). The spp today's sampler needs for the 0.x
    truth's noise is interpolated between today's two nearest renders on a log-log line
    (its estimated noise against log spp), and its time is that spp at today's measured cost
    per sample.
    """
    from vrr.quality import display_scores
    from vrr.render import render_scene, targets

    focus = targets("road")[args.truth_focus]
    view = dict(width=args.width, height=args.height, eye=args.truth_eye, chromatic="none",
                focus_distance_m=focus, progress=False)
    render_scene("road", spp=4, **dict(view, width=64, height=48))  # warm-up
    rows, renders = [], []
    nan = float("nan")
    runs = [("truth 0.x (independent, ambient 1)", int(args.truth_spp),
             dict(sampler="independent", ambient_weight=1))]
    runs += [("truth default sampler + lights", int(n), {}) for n in args.truth_new_spp.split(",")]
    for k, (name, spp, options) in enumerate(runs):
        start = time.perf_counter()
        result = render_scene("road", spp=spp, seed=11 + k, **options, **view)
        seconds = time.perf_counter() - start
        renders.append((spp, seconds, result))
        row = dict(scene="road+eye", size=f"{args.width}x{args.height}", config=name,
                   seconds=seconds, relative_time=seconds / renders[0][1], spp=result.noise.spp,
                   psnr_db=nan, ssim=nan, seeds_psnr_db=nan,
                   estimated_noise_db=result.noise.psnr_db, edge_energy_ratio=nan,
                   converged_noise_db=nan)
        rows.append(row)
        _print_row(row)
    old_spp, old_s, old = renders[0]
    new = sorted(renders[1:], key=lambda r: r[0])
    db = np.array([r[2].noise.psnr_db for r in new])
    log_spp = np.log10([r[0] for r in new])
    slope = float(np.polyfit(log_spp, db, 1)[0]) if len(new) > 1 else 10.0
    nearest = int(np.argmin(np.abs(db - old.noise.psnr_db)))
    equal_spp = 10 ** (log_spp[nearest] + (old.noise.psnr_db - db[nearest]) / slope)
    per_sample = new[nearest][1] / new[nearest][0]
    agree, _ = display_scores(old.rgb, new[-1][2].rgb)
    print(f"truth: road {args.width}x{args.height} through {args.truth_eye} at "
          f"{args.truth_focus}: 0.x {old_spp} spp {old.noise.psnr_db:.2f} dB in {old_s:.1f} s; "
          f"today's sampler gains {slope:.1f} dB per decade of spp and reaches that noise at "
          f"~{equal_spp:.0f} spp, ~{equal_spp * per_sample:.1f} s "
          f"({equal_spp * per_sample / old_s:.2f} of the time); 0.x and today's largest agree "
          f"to {agree:.2f} dB", flush=True)
    rows.append(dict(rows[-1], config="truth default, equal noise (interpolated)",
                     seconds=equal_spp * per_sample, relative_time=equal_spp * per_sample / old_s,
                     spp=int(round(equal_spp)), estimated_noise_db=old.noise.psnr_db))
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
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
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
