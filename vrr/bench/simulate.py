"""``vrr bench simulate``: error against ground truth and wall time of the layered simulation.

On the bundled ``cubes`` and ``road`` scenes at a reduced size (the whole scene, at a coarser
pitch), with an aberration-free, non-chromatic eye (3 mm pupil by default):

* ground truth: the ``vrr_eye`` ray-traced render at ``--truth-spp`` (true partial occlusion,
  geometric optics); a second one with another seed gives the truth's own noise floor;
* vrr with geometric PSFs (the same physics) at steps 1, 0.5, 0.25, 0.125 D × compositing
  ``sum`` / ``occlusion`` / ``occlusion`` + the depth-peeled layer behind (``behind``), from a
  pinhole render of colour, depth and the layer behind;
* the ray-traced eye itself at 16 … 1024 spp (what a user would run instead);
* wave mode: vrr with wave PSFs at the same steps against a converged fine-step (0.0625 D)
  layered wave result (occlusion + behind).

The pinhole input is rendered at ``--input-spp`` (2048) so that its own Monte Carlo noise stays
below the method's error; its render time is on its own row (vrr's times exclude it: the point
of the layered method is to re-focus and change eyes without re-rendering).

Errors are measured on the displayed image (sRGB-encoded, exposure 0, clipped to white): PSNR
(dB) and SSIM (scikit-image). vrr's time is the simulation with a warm PSF cache; the PSFs'
cold cost is reported on its own row. The ray-traced eye's time is its render.

``--full-size`` also times the full 1024 × 768 road (occlusion + behind, ``auto`` PSFs of the
chromatic ``emmetrope`` eye at the same pupil, focus 20/160) with a cold and a warm PSF cache,
next to the cost of the FFTs alone for the same planes (the floor of this method).
"""

from __future__ import annotations

import argparse
import csv
import math
import platform
import time
import warnings
from pathlib import Path

import numpy as np

from vrr.layered.planes import blur_angle_rad
from vrr.quality import display_scores
from vrr.resources import scenes_dir
from vrr.units import ARCMIN_RAD

DESCRIPTION = "layered simulation: PSNR/SSIM vs seconds against the ray-traced eye"

SCENES = {"cubes": ("cubes.xml", "red", (640, 480)), "road": ("road.xml", "20/160", (1024, 768))}
STEPS_DPT = (1.0, 0.5, 0.25, 0.125)
WAVE_REFERENCE_STEP_DPT = 0.0625
EYE_SPP = (16, 32, 64, 128, 256, 512, 1024)
MODES = (("sum", "sum", False), ("occlusion", "occlusion", False), ("behind", "occlusion", True))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true",
                        help="1/8 size, truth at 1024 spp, eye sweep to 256 spp, no full-size timing")
    parser.add_argument("--scenes", default="cubes,road", help="comma list (default cubes,road)")
    parser.add_argument("--scale", type=float, default=None,
                        help="fraction of the full frame size (default 1/4; quick 1/8)")
    parser.add_argument("--pupil", type=float, default=3.0, metavar="MM", help="pupil, mm (default 3)")
    parser.add_argument("--truth-spp", type=int, default=None, help="truth spp (default 4096; quick 1024)")
    parser.add_argument("--input-spp", type=int, default=None,
                        help="spp of the pinhole input render (default 2048; quick 256)")
    parser.add_argument("--no-wave", action="store_true", help="skip the wave-mode section")
    parser.add_argument("--full-size", action=argparse.BooleanOptionalAction, default=None,
                        help="time the full-size road (default: on, off with --quick)")
    parser.add_argument("--variant", default="auto", help="Mitsuba variant (default auto)")


# ------------------------------------------------------------------------------ helpers
def _scene_path(file: str) -> Path:
    return scenes_dir() / file


def _mono(psf_function, eye, method: str, pitch_arcmin: float):
    def kernels(defocus_dpt: float) -> np.ndarray:
        # a non-chromatic eye: one wavelength serves all three channels
        kernel = psf_function(eye, defocus_dpt=defocus_dpt, method=method, pitch_arcmin=pitch_arcmin)
        return np.stack([kernel] * 3)

    return kernels


def _timed(function, *args, **kwargs):
    start = time.perf_counter()
    value = function(*args, **kwargs)
    return value, time.perf_counter() - start


# ------------------------------------------------------------------------------ one scene
def _bench_scene(name: str, args, rows: list[dict]) -> None:
    from vrr.optics.eye import Eye
    from vrr.pointspread import psf
    from vrr.optics.wavefront import Wavefront
    from vrr.render import render_scene
    from vrr.render.scene import targets
    from vrr.layered import planes_for, simulate

    file, target, (full_w, full_h) = SCENES[name]
    path = _scene_path(file)
    width, height = max(16, round(full_w * args.scale)), max(12, round(full_h * args.scale))
    pitch = 0.5 * full_w / width
    focus = targets(path, variant=args.variant)[target]
    eye = Eye(Wavefront({}, args.pupil), chromatic=False)
    sharp = 1.0 / focus
    max_defocus = max(sharp, 10.0 - sharp)
    margin = int(math.ceil(0.5 * blur_angle_rad(args.pupil, max_defocus) / (pitch * ARCMIN_RAD))) + 2
    common = dict(width=width, height=height, pitch_arcmin=pitch, variant=args.variant, progress=False)
    print(f"[{name}] {width}x{height} at {pitch:g}'/px, focus {target} = {focus:.4g} m, "
          f"pupil {args.pupil:g} mm, overscan {margin} px", flush=True)

    layered, t_input = _timed(render_scene, path, spp=args.input_spp, layers=2, overscan_px=margin, **common)
    (front, depth), (behind_rgb, behind_depth) = layered.layers
    crop = (slice(margin, margin + height), slice(margin, margin + width))
    eye_view = dict(pupil_diameter_mm=args.pupil, focus_distance_m=focus)
    truth, t_truth = _timed(render_scene, path, spp=args.truth_spp, seed=1, **eye_view, **common)
    truth = truth.rgb
    truth2 = render_scene(path, spp=args.truth_spp, seed=2, **eye_view, **common).rgb
    base = dict(scene=name, width=width, height=height, pitch_arcmin=pitch, pupil_mm=args.pupil)

    def add(method, seconds, image, reference=truth, **extra):
        psnr, ssim = display_scores(image, reference)
        rows.append({**base, "method": method, "step_dpt": extra.get("step", ""),
                     "spp": extra.get("spp", ""), "planes": extra.get("planes", ""),
                     "seconds": round(seconds, 4), "psnr_db": round(psnr, 2), "ssim": round(ssim, 4),
                     "truth": extra.get("truth", f"vrr_eye {args.truth_spp} spp")})
        print(f"  {method:28s} step {str(extra.get('step', '')):6s} spp {str(extra.get('spp', '')):5s} "
              f"{seconds:8.3f} s  {psnr:6.2f} dB  SSIM {ssim:.4f}", flush=True)

    add("truth, other seed (floor)", t_truth, truth2, spp=args.truth_spp)
    add("pinhole input (no blur)", t_input, front[crop], spp=args.input_spp)
    for spp in args.eye_spp:
        image, seconds = _timed(render_scene, path, spp=spp, seed=3, **eye_view, **common)
        add("ray-traced eye", seconds, image.rgb, spp=spp)

    geometric = _mono(psf, eye, "geometric", pitch)
    fine = planes_for(eye, focus, step_dpt=min(STEPS_DPT))
    start = time.perf_counter()
    for v in fine:  # the coarser lattices are subsets of the finest (powers of two)
        geometric(round(float(v - sharp), 9))
    rows.append({**base, "method": "vrr geometric PSFs, cold", "step_dpt": min(STEPS_DPT), "spp": "",
                 "planes": fine.size, "seconds": round(time.perf_counter() - start, 3),
                 "psnr_db": "", "ssim": "", "truth": ""})
    print(f"  geometric PSFs for {fine.size} planes (cold): {rows[-1]['seconds']} s", flush=True)
    for step in STEPS_DPT:
        for label, compositing, use_behind in MODES:
            behind = [(behind_rgb, behind_depth)] if use_behind else None
            record: list = []
            image, seconds = _timed(simulate, front, depth, eye, focus_distance_m=focus,
                                    pitch_arcmin=pitch, step_dpt=step, compositing=compositing,
                                    behind=behind, kernels=geometric, progress=False,
                                    on_plane=record.append)
            add(f"vrr geometric {label}", seconds, image[crop], step=step, planes=len(record))

    if args.no_wave:
        return
    wave = _mono(psf, eye, "wave", pitch)
    reference = simulate(front, depth, eye, focus_distance_m=focus, pitch_arcmin=pitch,
                         step_dpt=WAVE_REFERENCE_STEP_DPT, behind=[(behind_rgb, behind_depth)],
                         kernels=wave, progress=False)[crop]
    for step in STEPS_DPT:
        record = []
        image, seconds = _timed(simulate, front, depth, eye, focus_distance_m=focus,
                                pitch_arcmin=pitch, step_dpt=step,
                                behind=[(behind_rgb, behind_depth)], kernels=wave,
                                progress=False, on_plane=record.append)
        add("vrr wave behind", seconds, image[crop], reference=reference, step=step,
            planes=len(record), truth=f"vrr wave {WAVE_REFERENCE_STEP_DPT} D behind")


# ------------------------------------------------------------------------------ full size
def _full_size(args, rows: list[dict]) -> None:
    import vrr
    from vrr.layered.convolve import fft_convolve_cost_s
    from vrr.pointspread import clear_cache
    from vrr.render import render_scene

    path = _scene_path("road.xml")
    eye = vrr.load_eye("emmetrope", pupil_diameter_mm=args.pupil)
    print(f"[road full size] 1024x768 at 0.5'/px, occlusion + behind, auto PSFs, eye emmetrope "
          f"{args.pupil:g} mm (chromatic)", flush=True)
    margin = 8
    layered, t_render = _timed(render_scene, path, spp=16, layers=2, overscan_px=margin,
                               variant=args.variant, progress=False)
    (front, depth), behind = layered.layers[0], layered.layers[1:]
    focus = layered.targets["20/160"]
    base = dict(scene="road", width=1024, height=768, pitch_arcmin=0.5, pupil_mm=args.pupil,
                step_dpt=0.25, spp="", psnr_db="", ssim="", truth="")
    clear_cache()
    timings = {}
    for label in ("cold PSF cache", "warm PSF cache"):
        record: list = []
        _, seconds = _timed(vrr.simulate, front, depth, eye, focus_distance_m=focus,
                            behind=behind, progress=None, on_plane=record.append)
        timings[label] = (seconds, record)
        rows.append({**base, "method": f"vrr auto occlusion+behind, {label}", "planes": len(record),
                     "seconds": round(seconds, 3)})
        print(f"  {label}: {seconds:.2f} s over {len(record)} planes", flush=True)
    record = timings["warm PSF cache"][1]
    convolving = sum(item.seconds for item in record)
    floor = sum(fft_convolve_cost_s(item.window, item.psf_px, shared=item.shared,
                                    colour=item.colour) for item in record)
    rows.append({**base, "method": "per-plane work (fill + convolve + composite), warm",
                 "planes": len(record), "seconds": round(convolving, 3)})
    rows.append({**base, "method": "FFTs alone for the same planes (floor)", "planes": len(record),
                 "seconds": round(floor, 3)})
    rows.append({**base, "method": "pinhole render, 2 layers, 16 spp (input)", "planes": "",
                 "seconds": round(t_render, 3)})
    print(f"  per-plane work {convolving:.2f} s, FFT floor {floor:.2f} s, input render "
          f"{t_render:.1f} s", flush=True)


# ------------------------------------------------------------------------------ run
def run(args: argparse.Namespace) -> int:
    from vrr.io.atomic import atomic_path

    quick = args.quick
    args.scale = args.scale or (0.125 if quick else 0.25)
    args.truth_spp = args.truth_spp or (1024 if quick else 4096)
    args.input_spp = args.input_spp or (256 if quick else 2048)
    args.eye_spp = [s for s in EYE_SPP if not quick or s <= 256]
    full = (not quick) if args.full_size is None else args.full_size
    names = [s.strip() for s in args.scenes.split(",") if s.strip()]
    unknown = sorted(set(names) - set(SCENES))
    if unknown:
        raise ValueError(f"--scenes must name {sorted(SCENES)}, got {unknown}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"machine: {platform.machine()} {platform.processor() or ''}, "
          f"{__import__('os').cpu_count()} CPUs, Python {platform.python_version()}")
    rows: list[dict] = []
    started = time.perf_counter()
    with warnings.catch_warnings():
        # the road's ground runs nearer than 0.1 m at the frame's bottom edge (and the cubes'
        # nearest face sits at 0.1 m): clamped to 10 D as documented; said once here
        print("note: pixels nearer than 0.1 m are simulated at 0.1 m (max_dpt = 10 D)")
        warnings.filterwarnings("ignore", message=".*nearer than 1/max_dpt.*")
        for name in names:
            _bench_scene(name, args, rows)
        if full:
            _full_size(args, rows)
    table = out / "simulate.csv"
    with atomic_path(table) as temp, open(temp, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    _plot(rows, out / "simulate.png", names)
    print(f"wrote {table} and {out / 'simulate.png'} in {time.perf_counter() - started:.0f} s")
    return 0


def _plot(rows: list[dict], path: Path, names: list[str]) -> None:
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vrr.io.atomic import atomic_path

    styles = {"vrr geometric sum": ("tab:red", "s"), "vrr geometric occlusion": ("tab:orange", "^"),
              "vrr geometric behind": ("tab:green", "o"), "ray-traced eye": ("tab:blue", "x"),
              "vrr wave behind": ("tab:purple", "D")}
    labels = {"vrr wave behind": "vrr wave behind (vs 0.0625 D wave, not vs the eye)"}
    fig, axes = plt.subplots(2, len(names), figsize=(6 * len(names), 8), squeeze=False)
    for col, name in enumerate(names):
        for method, (colour, marker) in styles.items():
            sel = [r for r in rows if r["scene"] == name and r["method"] == method and r["psnr_db"] != ""]
            if not sel:
                continue
            x = [max(r["seconds"], 1e-3) for r in sel]
            for row_index, key in ((0, "psnr_db"), (1, "ssim")):
                ax = axes[row_index, col]
                ax.plot(x, [r[key] for r in sel], marker=marker, color=colour,
                        label=labels.get(method, method))
                for r, xi in zip(sel, x):
                    tag = r["step_dpt"] if r["step_dpt"] != "" else r["spp"]
                    ax.annotate(str(tag), (xi, r[key]), fontsize=7, xytext=(3, 3),
                                textcoords="offset points")
        floor = [r for r in rows if r["scene"] == name and r["method"].startswith("truth")]
        if floor:
            axes[0, col].axhline(floor[0]["psnr_db"], color="grey", ls="--", lw=0.8,
                                 label="truth vs truth (noise floor)")
        axes[0, col].set_title(f"{name}: PSNR vs time (labels: step D / spp)")
        axes[1, col].set_title(f"{name}: SSIM vs time")
        for ax in axes[:, col]:
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
            ax.set_xlabel("seconds")
            ax.grid(True, alpha=0.3)
        axes[0, col].set_ylabel("PSNR, dB (sRGB display)")
        axes[1, col].set_ylabel("SSIM")
        axes[0, col].legend(fontsize=7)
    fig.tight_layout()
    with atomic_path(path) as temp:
        fig.savefig(temp, dpi=110)
    plt.close(fig)
