"""``vrr bench simulate``: speed against error of the layered simulation, at the real 0.5′ pitch.

Cases (:mod:`vrr.bench.simulate_cases`, 512 × 384 at 0.5′ per pixel, chromatic aberration off):
``cubes`` (astigmatic eye, 5 mm, focused at 0.2 m), ``card`` (a card over a textured wall,
the same eye focused on the wall) and ``road`` (emmetrope, 4 mm, focused on the 20/160 sign).
For each:

* ground truth: the ray-traced ``vrr_eye`` at ``--truth-spp`` (16384); optionally a second
  render with another seed at ``--floor-spp`` gives the truth's own noise floor;
* vrr with geometric PSFs (the truth's physics) from the pinhole input (colour, depth and the
  surface behind): compositing ``sum`` / ``occlusion`` / ``occlusion`` + the behind layer, and
  for the last the pyramid-level tolerance (:mod:`vrr.layered.pyramid`; 0 = every plane at full
  resolution), the plane step and the sub-apertures ``K = g × g`` (``subapertures=g``; their
  PSFs are computed inside the timed call) — the levers, each with its seconds and its error;
* the ray-traced eye at ``--eye-spp`` (what a user would run instead), and the speed-up of vrr
  over it at equal error (the fewest samples whose PSNR reaches vrr's).

Every render is cached on disk (``--cache``, :mod:`vrr.bench.render_cache`), so a rerun only
re-times vrr; a render's seconds are those measured when it was made. vrr's seconds are the
simulation with warm PSFs (their cold cost is on its own row). Errors are on the displayed image
(sRGB, clipped): PSNR (dB) and SSIM (:func:`vrr.quality.display_scores`).

``--full-size`` times the full 1024 × 768 road (an 8-px overscan margin, ``emmetrope`` 4 mm in
its default luminance mode, ``auto`` PSFs, occlusion + behind, focus 20/160) with a cold (a fresh,
empty PSF cache folder) and a warm PSF cache at the default level tolerance, warm at 0.05 and
without pyramid levels, next to
the floor measured in the same run: three full-frame ``rfft2`` + ``irfft2`` pairs per plane
used. Then the PSF request's two paths (``vrr.simulate``'s ``psf_pitch``: ``"frame"``, every
PSF at 0.5′ and resampled onto its level, the way before; ``"level"``, the level chosen first
and the PSFs computed at its pitch) for the emmetrope and ``keratoconus``, cold and warm, with
the PSNR of one path's frame against the other's and each time in *machine units*
(:func:`machine_unit_s`, measured in the same process before and after).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from vrr.layered.pyramid import DEFAULT_LEVEL_TOLERANCE
from vrr.pointspread.cache import cache_folder
from vrr.quality import display_scores

DESCRIPTION = "layered simulation at 0.5': PSNR/SSIM vs seconds against the ray-traced eye"

STEPS_DPT = (0.5, 0.25, 0.125)
TOLERANCES = (0.0, 0.02, 0.05, 0.1)
SUBAPERTURES = (2, 3)
EYE_SPP = (64, 256, 1024)
MODES = (("sum", "sum", False), ("occlusion", "occlusion", False), ("behind", "occlusion", True))
#: Margin of the full-size road's input, px (returned as overscan: the frame is 1024 x 768).
FULL_OVERSCAN_PX = 8
FIELDS = ("case", "method", "step_dpt", "level_tolerance", "spp", "planes", "seconds", "psnr_db",
          "ssim", "truth", "machine_units")
#: Eyes of the full road's PSF-pitch comparison (name, pupil mm or None for the eye's own).
PITCH_EYES = (("emmetrope", 4.0), ("keratoconus", None))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true",
                        help="card only, truth 1024 spp, eye sweep 64,256, no full-size timing")
    parser.add_argument("--cases", default="cubes,card,road", help="comma list (default all)")
    parser.add_argument("--cache", default=None,
                        help="folder of cached renders (default: <out>/cache)")
    parser.add_argument("--truth-spp", type=int, default=16384, help="truth spp (default 16384)")
    parser.add_argument("--floor-spp", type=int, default=0,
                        help="spp of a second-seed truth giving the noise floor (default 0: "
                             "skipped; the eye sweep's top point bounds it)")
    parser.add_argument("--eye-spp", default=",".join(map(str, EYE_SPP)),
                        help="ray-traced eye sweep, comma list (default 64,256,1024)")
    parser.add_argument("--full-size", action=argparse.BooleanOptionalAction, default=True,
                        help="time the full-size road against the FFT floor (default on)")
    parser.add_argument("--variant", default="auto", help="Mitsuba variant (default auto)")


def _timed(function, *args, **kwargs):
    start = time.perf_counter()
    value = function(*args, **kwargs)
    return value, time.perf_counter() - start


def _mono(eye, method: str):
    from vrr.pointspread import psf

    def kernels(defocus_dpt: float) -> np.ndarray:
        # chromatic aberration off: one wavelength serves all three channels
        return np.stack([psf(eye, defocus_dpt=defocus_dpt, method=method, pitch_arcmin=0.5)] * 3)

    return kernels


# ------------------------------------------------------------------------------ one case
def _bench_case(name: str, args, rows: list[dict]) -> None:
    import vrr
    from vrr.bench.simulate_cases import CASES, eye_render, focus_m, input_render
    from vrr.layered import planes_for

    case = CASES[name]
    cache = args.cache
    print(f"[{name}] 512x384 at 0.5'/px, eye {case.eye} {case.pupil_mm:g} mm, focus "
          f"{case.focus}, truth {args.truth_spp} spp (renders cached in {cache})", flush=True)
    source = input_render(case, cache, variant=args.variant)
    focus = focus_m(case, source.targets)
    (front, depth), (behind_rgb, behind_depth) = source.layers[:2]
    m = case.margin_px
    crop = (slice(m, m + 384), slice(m, m + 512))
    view = dict(focus_distance_m=focus, variant=args.variant)
    truth = eye_render(case, cache, spp=args.truth_spp, seed=1, **view)
    base = dict(case=name, truth=f"vrr_eye {args.truth_spp} spp")
    noises = [f"{r.noise_db:.1f} dB" if r.noise_db is not None else "not recorded"
              for r in (truth, source)]
    print(f"  noise (two-half estimates, against converged as displayed): truth {noises[0]}, "
          f"pinhole input {noises[1]}", flush=True)

    def add(method, seconds, image, **extra):
        psnr, ssim = display_scores(image, truth.rgb)
        rows.append({**base, "method": method, "step_dpt": extra.get("step", ""),
                     "level_tolerance": extra.get("tol", ""), "spp": extra.get("spp", ""),
                     "planes": extra.get("planes", ""), "seconds": round(seconds, 3),
                     "psnr_db": round(psnr, 2), "ssim": round(ssim, 4)})
        print(f"  {method:22s} step {str(extra.get('step', '')):6s} tol "
              f"{str(extra.get('tol', '')):5s} spp {str(extra.get('spp', '')):6s}"
              f"{seconds:9.2f} s {psnr:7.2f} dB  SSIM {ssim:.4f}", flush=True)
        return psnr

    if args.floor_spp > 0:
        floor = eye_render(case, cache, spp=args.floor_spp, seed=2, **view)
        add("truth, other seed", floor.seconds, floor.rgb, spp=args.floor_spp)
    add("pinhole input", source.seconds, front[crop], spp=case.input_spp)
    eye_points = []
    for spp in args.eye_spp:
        render = eye_render(case, cache, spp=spp, seed=3, **view)
        eye_points.append((spp, render.seconds, add("ray-traced eye", render.seconds, render.rgb,
                                                    spp=spp)))

    eye = dataclasses.replace(vrr.load_eye(case.eye, pupil_diameter_mm=case.pupil_mm),
                              chromatic=False)
    kernels = _mono(eye, "geometric")
    sharp = -eye.defocus_dpt(float("inf"), focus)
    _, cold = _timed(lambda: [kernels(round(float(v - sharp), 9))
                              for v in planes_for(eye, focus, step_dpt=min(STEPS_DPT))])
    rows.append({**base, "method": "geometric PSFs, cold", "step_dpt": min(STEPS_DPT),
                 "level_tolerance": "", "spp": "", "planes": "", "seconds": round(cold, 3),
                 "psnr_db": "", "ssim": "", "truth": ""})
    print(f"  geometric PSFs for every plane at {min(STEPS_DPT)} D (cold): {cold:.2f} s")

    def run(label, compositing, use_behind, step, tol, grid=1):
        record: list = []
        psfs = dict(kernels=kernels) if grid == 1 else dict(method="geometric", subapertures=grid)
        image, seconds = _timed(
            vrr.simulate, front, depth, eye, focus_distance_m=focus, step_dpt=step,
            compositing=compositing, behind=[(behind_rgb, behind_depth)] if use_behind else None,
            progress=False, on_plane=record.append, level_tolerance=tol, **psfs)
        method = f"vrr {label}" if grid == 1 else f"vrr {label}, K = {grid}x{grid}"
        return add(method, seconds, image[crop], step=step, tol=tol,
                   planes=len(record) // grid**2), seconds

    default_tol = DEFAULT_LEVEL_TOLERANCE
    for label, compositing, use_behind in MODES:
        result = run(label, compositing, use_behind, 0.25, default_tol)
        if label == "behind":
            best = result
    for tol in TOLERANCES:
        if tol != default_tol:
            run("behind", "occlusion", True, 0.25, tol)
    for step in STEPS_DPT:
        if step != 0.25:
            run("behind", "occlusion", True, step, default_tol)
    for grid in SUBAPERTURES:  # (the sub-aperture PSFs are computed inside, cold)
        run("behind", "occlusion", True, 0.25, default_tol, grid)
    psnr, seconds = best
    reached = [(spp, s) for spp, s, p in eye_points if p >= psnr]
    if reached:
        spp, s = reached[0]
        print(f"  at equal error the ray-traced eye needs {spp} spp, {s:.1f} s: vrr is "
              f"{s / seconds:.0f}x faster (input render not counted)")
    elif eye_points:
        # Monte Carlo: the eye's squared error falls as 1/spp (10 dB a decade) and its time
        # grows as spp, so extrapolate from its best point
        spp, s, p = eye_points[-1]
        factor = 10.0 ** ((psnr - p) / 10.0)
        print(f"  the ray-traced eye does not reach vrr's {psnr:.1f} dB at up to {spp} spp; "
              f"extrapolated (10 dB a decade) it needs ~{spp * factor:.0f} spp, ~{s * factor:.0f}"
              f" s: vrr is ~{s * factor / seconds:.0f}x faster (input render not counted)")


# ------------------------------------------------------------------------------ full size
def fft_floor_s(shape: tuple[int, int], planes: int, *, repeat: int = 3) -> float:
    """Three full-frame float32 ``rfft2`` + ``irfft2`` pairs per plane, best of ``repeat``, s."""
    import scipy.fft as sfft

    stack = np.random.default_rng(0).random((3, *shape), dtype=np.float32)
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(planes):
            sfft.irfft2(sfft.rfft2(stack, workers=-1), s=shape, workers=-1)
        best = min(best, time.perf_counter() - start)
    return best


def machine_unit_s() -> float:
    """The machine unit, s: ten full-frame (3 × 768 × 1024 float32) ``rfft2`` + ``irfft2``
    pairs, best of three (:func:`fft_floor_s`), timed in the calling process."""
    return fft_floor_s((768, 1024), 10)


def _full_size(args, rows: list[dict]) -> None:
    import vrr
    from vrr.bench.render_cache import cached_render
    from vrr.pointspread import clear_cache

    eye = vrr.load_eye("emmetrope", pupil_diameter_mm=4.0)
    print("[road full size] 1024x768 at 0.5'/px, occlusion + behind, auto PSFs, emmetrope 4 mm "
          "(luminance mode)", flush=True)
    source = cached_render(args.cache, "road-full-input-16spp", "road", spp=16, layers=2,
                           overscan_px=FULL_OVERSCAN_PX, variant=args.variant, pitch_arcmin=0.5)
    (front, depth), behind = source.layers[0], source.layers[1:]
    focus = source.targets["20/160"]
    base = dict(case="road 1024x768", step_dpt=0.25, spp="", psnr_db="", ssim="", truth="")
    clear_cache()
    # cold means cold on disk too: a fresh, empty PSF cache folder for these runs
    with tempfile.TemporaryDirectory(prefix="vrr-bench-psf-") as fresh, cache_folder(fresh):
        _time_full_road(rows, base, front, depth, behind, focus, eye)
    _compare_psf_pitch(rows, base, front, depth, behind, focus)


def _compare_psf_pitch(rows, base, front, depth, behind, focus) -> None:
    """The full road with ``psf_pitch="frame"`` (before) and ``"level"``, cold and warm, per
    eye of :data:`PITCH_EYES`, in seconds and machine units, and the PSNR between the two."""
    import vrr
    from vrr.layered.level_choice import plane_level
    from vrr.pointspread import clear_cache

    unit = machine_unit_s()
    print(f"  machine unit (10 full-frame rfft2+irfft2 pairs): {unit:.3f} s", flush=True)
    view = dict(focus_distance_m=focus, behind=behind, progress=False,
                overscan_px=FULL_OVERSCAN_PX)
    for name, pupil in PITCH_EYES:
        eye = vrr.load_eye(name) if pupil is None else vrr.load_eye(name, pupil_diameter_mm=pupil)
        frames = {}
        for mode in ("frame", "level"):
            clear_cache()
            plane_level.cache_clear()
            with tempfile.TemporaryDirectory(prefix="vrr-bench-psf-") as fresh, \
                    cache_folder(fresh):
                frames[mode], cold = _timed(vrr.simulate, front, depth, eye, psf_pitch=mode,
                                            **view)
                warm = min(_timed(vrr.simulate, front, depth, eye, psf_pitch=mode, **view)[1]
                           for _ in range(2))
            for label, seconds in (("cold", cold), ("warm", warm)):
                rows.append({**base, "method": f"vrr auto behind, {name}, psf_pitch={mode}, "
                             f"{label}", "level_tolerance": DEFAULT_LEVEL_TOLERANCE,
                             "seconds": round(seconds, 3),
                             "machine_units": round(seconds / unit, 2)})
            print(f"  {name} psf_pitch={mode}: cold {cold:.2f} s ({cold / unit:.2f} units), "
                  f"warm {warm:.2f} s ({warm / unit:.2f} units)", flush=True)
        psnr, _ = display_scores(frames["level"], frames["frame"])
        print(f"  {name}: the level path's frame against the frame path's: {psnr:.1f} dB",
              flush=True)
    after = machine_unit_s()
    rows.append({**base, "method": "machine unit: 10 full-frame rfft2+irfft2 pairs (before, "
                 "after)", "seconds": f"{unit:.3f} {after:.3f}", "machine_units": 1.0})
    print(f"  machine unit after: {after:.3f} s", flush=True)


def _time_full_road(rows, base, front, depth, behind, focus, eye) -> None:
    """The full road's rows: cold, warm, warm at tolerance 0.05, no levels, and the floor."""
    import vrr

    timings = {}
    default = DEFAULT_LEVEL_TOLERANCE
    for label, tol in (("cold PSF cache", default), ("warm PSF cache", default),
                       ("warm, level tolerance 0.05", 0.05), ("warm, no pyramid levels", 0.0)):
        record: list = []
        # the 8-px margin is overscan: the 1024 x 768 frame is returned
        view = dict(focus_distance_m=focus, behind=behind, progress=False, level_tolerance=tol,
                    overscan_px=FULL_OVERSCAN_PX)
        # cold once, warm the best of three, as the floor (the machine is shared); the planes
        # are counted on the first run (a record costs nothing: its level's bound is kept)
        seconds = np.inf
        for run in range(1 if label.startswith("cold") else 3):
            _, once = _timed(vrr.simulate, front, depth, eye,
                             on_plane=record.append if run == 0 else None, **view)
            seconds = min(seconds, once)
        timings[label] = (seconds, len(record))
        rows.append({**base, "method": f"vrr auto behind, {label}", "level_tolerance": tol,
                     "planes": len(record), "seconds": round(seconds, 3)})
        print(f"  {label}: {seconds:.2f} s over {len(record)} planes", flush=True)
    planes = timings["warm PSF cache"][1]
    floor = fft_floor_s((768, 1024), planes)
    rows.append({**base, "method": "floor: 3 full-frame rfft2+irfft2 pairs per plane",
                 "level_tolerance": "", "planes": planes, "seconds": round(floor, 3)})
    warm = timings["warm PSF cache"][0]
    print(f"  floor {floor:.2f} s: warm is {warm / floor:.2f}x the floor", flush=True)


# ------------------------------------------------------------------------------ run
def run(args: argparse.Namespace) -> int:
    from vrr.bench.simulate_cases import CASES
    from vrr.io.atomic import write_csv_rows

    if args.quick:
        args.cases, args.truth_spp, args.eye_spp, args.full_size = "card", 1024, "64,256", False
    names = [s.strip() for s in args.cases.split(",") if s.strip()]
    unknown = sorted(set(names) - set(CASES))
    if unknown:
        raise ValueError(f"--cases must name {sorted(CASES)}, got {unknown}")
    args.eye_spp = [int(s) for s in str(args.eye_spp).split(",") if s.strip()]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    args.cache = args.cache or str(out / "cache")
    print(f"machine: {platform.machine()} {platform.processor() or ''}, {os.cpu_count()} CPUs, "
          f"load {os.getloadavg()[0]:.1f}, Python {platform.python_version()}")
    rows: list[dict] = []
    started = time.perf_counter()
    for name in names:
        _bench_case(name, args, rows)
    if args.full_size:
        _full_size(args, rows)
    table = out / "simulate.csv"
    write_csv_rows(table, rows, fields=list(FIELDS))
    if names:  # (--cases "" times only the full-size road)
        _plot(rows, out / "simulate.png", names)
    print(f"wrote {table} and {out / 'simulate.png'} in {time.perf_counter() - started:.0f} s")
    return 0


def _plot(rows: list[dict], path: Path, names: list[str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vrr.figures.sheet import save_figure

    fig, axes = plt.subplots(1, len(names), figsize=(6 * len(names), 4.5), squeeze=False)
    for ax, name in zip(axes[0], names, strict=True):
        mine = [r for r in rows if r["case"] == name and r["psnr_db"] != ""]
        eye = [r for r in mine if r["method"] == "ray-traced eye"]
        ax.plot([r["seconds"] for r in eye], [r["psnr_db"] for r in eye], "x-", color="tab:blue",
                label="ray-traced eye (labels: spp)")
        for r in eye:
            ax.annotate(str(r["spp"]), (r["seconds"], r["psnr_db"]), fontsize=7)
        for method, colour in (("vrr sum", "tab:red"), ("vrr occlusion", "tab:orange"),
                               ("vrr behind", "tab:green"), ("vrr behind, K = 2x2", "tab:purple"),
                               ("vrr behind, K = 3x3", "tab:brown")):
            sel = [r for r in mine if r["method"] == method]
            ax.plot([max(r["seconds"], 1e-3) for r in sel], [r["psnr_db"] for r in sel], "o",
                    color=colour, label=f"{method} (labels: step D / level tolerance)")
            for r in sel:
                ax.annotate(f"{r['step_dpt']}/{r['level_tolerance']}", (r["seconds"], r["psnr_db"]),
                            fontsize=6, xytext=(3, 3), textcoords="offset points")
        floor = [r for r in mine if r["method"].startswith("truth")]
        if floor:
            ax.axhline(floor[0]["psnr_db"], color="grey", ls="--", lw=0.8,
                       label="truth vs truth (noise floor)")
        ax.axhline(40.0, color="black", ls=":", lw=0.8, label="40 dB target")
        ax.set(xscale="log", xlabel="seconds", title=f"{name}, 512x384 at 0.5'",
               ylabel="PSNR against the ray-traced eye, dB (sRGB)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
