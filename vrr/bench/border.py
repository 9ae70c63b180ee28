"""``vrr bench border``: the frame's border with and without a margin, against the ray-traced eye.

The road at 512 × 384 (0.5′/px, the centre of the full frame), ``keratoconus`` focused on 20/80,
chromatic aberration off, geometric PSFs (occlusion compositing, 0.25 D planes), from one
pinhole render with a wide margin that every case is cropped from (the crops are the same
pixels a render with that margin would give: the pitch is exact at the centre), with one layer
as ``vrr render`` gives by default or (``--layers 2``) the surface behind as well:

* no margin, the frame extended by each of :data:`vrr.layered.border.EDGE_MODES` (``clamp`` is
  what vrr 0.2 did);
* ``--overscan 192`` (the issue's hand-chosen margin) and ``--overscan auto``
  (:func:`vrr.render.margin.auto_margin`), with the default edge mode.

Each is scored against the ``vrr_eye`` render at ``--truth-spp`` (16384) on the displayed image
(sRGB, clipped to white; :mod:`vrr.quality`): PSNR over the whole frame and over the band of
``--band`` (64) px along its four edges, with the width of the border ``vrr.simulate`` warned
was approximate. The truth and the pinhole input are cached under ``--cache`` (minutes of CPU
each), and so are the simulations (keyed by their input and a hash of the code they run).

Measured on the shared 2-core machine (16384-spp truth, 256-spp input; display PSNR of the
frame / of its 64-px band): with one layer, no margin 30.70 / 30.42 dB (clamp; mirror 30.08 /
29.27, fill 30.29 / 29.38, extrapolate 30.71 / 30.43), ``--overscan 192`` 30.67 / 31.20, auto
(277 px) 30.06 / 30.85: the margin mends the bottom and right bands but shows the layered
engine the whole of the near 20/640 sign beyond the left edge, whose one-layer fill costs more
than the border gains. With ``--layers 2``: no margin 33.20 / 32.19 dB, 192 px and auto 36.09 /
38.49.

``--timing`` adds render time and peak memory (resident set of a fresh process per render)
of the bundled scenes at their default sizes with the automatic margin and without one, in the
same run, with the probe's own time and the simulation's planned memory at that margin.
"""

from __future__ import annotations

import argparse
import math
import time
import warnings
from pathlib import Path

import numpy as np

DESCRIPTION = "frame borders: PSNR of the whole frame and its edge band, with and without a margin"

FIXED_MARGIN_PX = 192
TIMING_SCENES = ("road", "cubes", "chart")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--width", type=int, default=512, help="frame width, px (default 512)")
    parser.add_argument("--height", type=int, default=384, help="frame height, px (default 384)")
    parser.add_argument("--eye", default="keratoconus", help="eye preset (default keratoconus)")
    parser.add_argument("--focus", default="20/80", help="road target to focus on (default 20/80)")
    parser.add_argument("--truth-spp", type=int, default=16384, help="truth spp (default 16384)")
    parser.add_argument("--input-spp", type=int, default=256,
                        help="pinhole input spp (default 256)")
    parser.add_argument("--band", type=int, default=64, help="edge band scored on its own, px")
    parser.add_argument("--layers", type=int, choices=(1, 2), default=1,
                        help="pinhole layers: 2 adds the surface behind (default 1, as vrr render)")
    parser.add_argument("--max-pupil", type=float, default=8.0, metavar="MM",
                        help="pupil the automatic margin is sized for, mm (default 8)")
    parser.add_argument("--cache", default="out/bench/border-cache",
                        help="folder for the cached truth and input renders")
    parser.add_argument("--timing", action="store_true",
                        help="also time the bundled scenes' renders with the automatic margin")
    parser.add_argument("--variant", default="auto", help="Mitsuba variant (default auto)")


def _cached(path: Path, make) -> dict:
    """``np.load`` of ``path``, made (and saved atomically) by ``make() -> dict`` when missing."""
    from vrr.io.atomic import atomic_path

    if path.is_file():
        with np.load(path) as data:
            return {k: data[k] for k in data.files}
    arrays = make()
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as temp, open(temp, "wb") as handle:
        np.savez(handle, **arrays)
    return arrays


def _source_hash() -> str:
    """Short hash of the code a simulation depends on, so a cached one is never stale."""
    import hashlib

    import vrr

    digest = hashlib.sha1()
    root = Path(vrr.__file__).parent
    for package in ("layered", "pointspread", "optics"):
        for path in sorted((root / package).glob("*.py")):
            digest.update(path.read_bytes())
    return digest.hexdigest()[:10]


def band_mask(height: int, width: int, band: int) -> np.ndarray:
    """True within ``band`` px of the frame's edges."""
    mask = np.zeros((height, width), dtype=bool)
    mask[:band] = mask[-band:] = True
    mask[:, :band] = mask[:, -band:] = True
    return mask


def _scores(image: np.ndarray, truth: np.ndarray, mask: np.ndarray) -> tuple[float, float]:
    """Display PSNR (dB) over the whole frame and over ``mask``."""
    from vrr.io.png import srgb_encode
    from vrr.quality import display_scores, psnr_db

    whole, _ = display_scores(image, truth)
    a = srgb_encode(np.clip(truth.astype(np.float64), 0.0, 1.0))
    b = srgb_encode(np.clip(image.astype(np.float64), 0.0, 1.0))
    return whole, psnr_db(a[mask], b[mask], peak=1.0)


def _road_case(args, rows: list[dict]) -> None:
    import dataclasses

    import vrr
    from vrr.layered.border import EDGE_MODE, EDGE_MODES, ApproximateBorderWarning
    from vrr.render import camera, load_scene, render_scene, use_variant
    from vrr.render.margin import auto_margin
    from vrr.render.scene import EYE_SAMPLER, targets

    use_variant(args.variant)
    width, height = args.width, args.height
    focus = targets("road")[args.focus]
    loaded = load_scene("road")
    pose, _, near_clip = camera.pose(loaded)
    started = time.perf_counter()
    plan = auto_margin(loaded, pose, width, height, 0.5, near_clip,
                       max_pupil_diameter_mm=args.max_pupil)
    print(f"[road {width}x{height}, {args.layers} layer(s)] focus {args.focus} = {focus:.4g} m, "
          f"eye {args.eye} (chromatic off); --overscan {plan.describe()} "
          f"(probe {time.perf_counter() - started:.2f} s)", flush=True)
    cache = Path(args.cache)
    tag = f"road_{width}x{height}"
    def render_truth() -> dict:
        result = render_scene("road", width=width, height=height, spp=args.truth_spp, seed=1,
                              eye=args.eye, focus_distance_m=focus, chromatic=False,
                              variant=args.variant)
        return {"rgb": result.rgb, "noise_db": result.noise.psnr_db}

    truth_data = _cached(cache / f"truth_{tag}_{args.eye}_{args.focus.replace('/', '-')}_"
                                 f"nochrom_{EYE_SAMPLER}_{args.truth_spp}spp.npz", render_truth)
    truth = truth_data["rgb"]
    wide = max(plan.overscan_px, FIXED_MARGIN_PX)
    layered = "" if args.layers == 1 else f"_layers{args.layers}"

    def render_input() -> dict:
        result = render_scene("road", width=width, height=height, spp=args.input_spp, seed=5,
                              overscan_px=wide, layers=args.layers, variant=args.variant)
        arrays = dict(zip(("rgb", "depth"), result.layers[0], strict=True))
        arrays["noise_db"] = result.noise.psnr_db
        if args.layers > 1:
            arrays.update(zip(("behind_rgb", "behind_depth"), result.layers[1], strict=True))
        return arrays

    pinhole = _cached(cache / f"pinhole_{tag}_m{wide}_{args.input_spp}spp{layered}.npz",
                      render_input)
    noises = {name: float(data.pop("noise_db", math.nan))
              for name, data in (("truth", truth_data), ("input", pinhole))}
    print(f"  noise (estimated from two halves, dB PSNR against converged as displayed; nan: a "
          f"cache from before vrr recorded it): truth vrr_eye {args.truth_spp} spp "
          f"{noises['truth']:.1f} dB, input pinhole {args.input_spp} spp {noises['input']:.1f} dB",
          flush=True)
    eye = dataclasses.replace(vrr.load_eye(args.eye), chromatic=False)
    mask = band_mask(height, width, args.band)
    source = _source_hash()
    cases = [(f"no margin, edge {mode}" + (" (vrr 0.2)" if mode == "clamp" else "")
              + (" [default]" if mode == EDGE_MODE else ""), 0, mode) for mode in EDGE_MODES]
    cases += [(f"--overscan {FIXED_MARGIN_PX}", FIXED_MARGIN_PX, EDGE_MODE),
              (f"--overscan auto ({plan.overscan_px} px)", plan.overscan_px, EDGE_MODE)]
    images = {}
    for label, margin, mode in cases:
        cut = wide - margin
        crop = {name: array[cut:array.shape[0] - cut, cut:array.shape[1] - cut]
                for name, array in pinhole.items()}
        rgb, depth = crop["rgb"], crop["depth"]
        behind = [(crop["behind_rgb"], crop["behind_depth"])] if args.layers > 1 else None
        def run_case(rgb=rgb, depth=depth, behind=behind, margin=margin, mode=mode) -> dict:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                start = time.perf_counter()
                image = vrr.simulate(rgb, depth, eye, focus_distance_m=focus, method="geometric",
                                     behind=behind, overscan_px=margin, edge=mode, progress=False)
                seconds = time.perf_counter() - start
            border = [int(str(w.message).split(" px of")[0].split()[-1]) for w in caught
                      if issubclass(w.category, ApproximateBorderWarning)]
            return {"image": image, "seconds": seconds, "border": border[0] if border else 0}

        # the simulation too is cached, keyed by its input and the code it runs
        done = _cached(cache / f"sim_{tag}_m{wide}_{args.input_spp}spp{layered}_{args.eye}_"
                               f"{args.focus.replace('/', '-')}_{margin}_{mode}_{source}.npz",
                       run_case)
        image, seconds, border = done["image"], float(done["seconds"]), [int(done["border"])]
        images[label] = image
        whole, edge_band = _scores(image, truth, mask)
        rows.append({"case": label, "margin_px": margin, "edge": mode,
                     "truth_noise_db": round(noises["truth"], 2),
                     "input_noise_db": round(noises["input"], 2),
                     "approximate_border_px": border[0],
                     "psnr_frame_db": round(whole, 2),
                     f"psnr_band{args.band}_db": round(edge_band, 2),
                     "simulate_s": round(seconds, 2)})
        print(f"  {label:34s} border {rows[-1]['approximate_border_px']:4d} px  "
              f"frame {whole:6.2f} dB  band {edge_band:6.2f} dB  ({seconds:.1f} s)", flush=True)
    # the border's own error, apart from the engine's: each case against the margined result
    reference = images[cases[-1][0]]
    for row, (label, _, _) in zip(rows[-len(cases):], cases, strict=True):
        row[f"psnr_band{args.band}_vs_auto_margin_db"] = round(
            _scores(images[label], reference, mask)[1], 2)
    print("  band PSNR against the auto-margin simulation (the border's own error): " + ", ".join(
        f"{row['case']} {row[f'psnr_band{args.band}_vs_auto_margin_db']}"
        for row in rows[-len(cases):-1]))


def _render_in_child(
    scene: str, overscan: int | str, variant: str
) -> tuple[float, float, int, int]:
    """(probe s, render s, margin px, peak RSS bytes) of one default-size render, in this
    process."""
    import resource

    from vrr.render import camera, load_scene, render_scene, use_variant
    from vrr.render.margin import auto_margin

    use_variant(variant)
    probe = 0.0
    margin = overscan
    if overscan == "auto":
        loaded = load_scene(scene)
        pose, (width, height), near_clip = camera.pose(loaded)
        start = time.perf_counter()
        margin = auto_margin(loaded, pose, width, height, 0.5, near_clip).overscan_px
        probe = time.perf_counter() - start
    start = time.perf_counter()
    render_scene(scene, overscan_px=margin, variant=variant, progress=False)
    seconds = time.perf_counter() - start
    return probe, seconds, int(margin), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _timing(args, rows: list[dict]) -> None:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from vrr.layered import estimate_memory_bytes
    from vrr.render.margin import MAX_DPT
    from vrr.render.scene import scene_defaults
    from vrr.resources import scene_path

    print("[bundled scenes at their default sizes, 64 spp; a fresh process per render]", flush=True)
    context = multiprocessing.get_context("spawn")
    for name in TIMING_SCENES:
        defaults = scene_defaults(scene_path(name))
        width, height = int(defaults.get("width", 640)), int(defaults.get("height", 480))
        measured = {}
        for overscan in (0, "auto"):
            with ProcessPoolExecutor(max_workers=1, mp_context=context) as pool:
                measured[overscan] = pool.submit(
                    _render_in_child, name, overscan, args.variant).result()
        probe, seconds, margin, rss = measured["auto"]
        _, base_s, _, base_rss = measured[0]
        planned = estimate_memory_bytes((height + 2 * margin, width + 2 * margin),
                                        2 * margin + 1, "occlusion")
        rows.append({"case": f"timing {name} {width}x{height}", "margin_px": margin, "edge": "",
                     "probe_s": round(probe, 2), "render_s": round(seconds, 1),
                     "render_no_margin_s": round(base_s, 1),
                     "time_ratio": round((probe + seconds) / base_s, 2),
                     "peak_rss_gib": round(rss / 2**30, 2),
                     "peak_rss_no_margin_gib": round(base_rss / 2**30, 2),
                     "simulate_planned_gib": round(planned / 2**30, 2)})
        print(f"  {name:6s} {width}x{height}: margin {margin} px (max {MAX_DPT:g} D); "
              f"probe {probe:.2f} s, render {seconds:.1f} s vs {base_s:.1f} s without "
              f"({(probe + seconds) / base_s:.2f}x); "
              f"peak RSS {rss / 2**30:.2f} vs {base_rss / 2**30:.2f} GiB; simulating it at the "
              f"margin's blur plans {planned / 2**30:.2f} GiB", flush=True)


def run(args: argparse.Namespace) -> int:
    from vrr.io.atomic import write_csv_rows

    for name in ("width", "height", "truth_spp", "input_spp", "band"):
        if getattr(args, name) < 1:
            raise ValueError(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    if 2 * args.band > min(args.width, args.height):
        raise ValueError(
            f"--band {args.band} does not fit a {args.width}x{args.height} frame twice")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []
    started = time.perf_counter()
    with warnings.catch_warnings():
        # the road's ground runs nearer than 0.1 m inside the automatic margin; simulated at
        # 0.1 m (max_dpt) as documented, said once here
        print("note: pixels nearer than 0.1 m are simulated at 0.1 m (max_dpt = 10 D)")
        warnings.filterwarnings("ignore", message=".*nearer than 1/max_dpt.*")
        _road_case(args, rows)
        if args.timing:
            _timing(args, rows)
    table = out / "border.csv"
    write_csv_rows(table, rows)
    _plot(rows, out / "border.png", args.band)
    print(f"wrote {table} and {out / 'border.png'} in {time.perf_counter() - started:.0f} s")
    return 0


def _plot(rows: list[dict], path: Path, band: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vrr.figures.sheet import save_figure

    cases = [r for r in rows if "psnr_frame_db" in r]
    fig, ax = plt.subplots(figsize=(8, 3.5))
    x = np.arange(len(cases))
    ax.bar(x - 0.2, [r["psnr_frame_db"] for r in cases], 0.4, label="whole frame")
    ax.bar(x + 0.2, [r[f"psnr_band{band}_db"] for r in cases], 0.4, label=f"{band}-px edge band")
    ax.set_xticks(x, [r["case"] for r in cases], rotation=20, ha="right", fontsize=7)
    ax.set_ylabel("PSNR vs ray-traced eye, dB")
    low = min(min(r["psnr_frame_db"], r[f"psnr_band{band}_db"]) for r in cases)
    ax.set_ylim(math.floor(low) - 2, None)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
