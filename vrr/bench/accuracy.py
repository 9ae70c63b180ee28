"""``vrr bench accuracy``: the layered simulation against the ray-traced eye on the random corpus.

For each scene of the seeded corpus (:mod:`vrr.bench.corpus`; ``--seed``: the report seed
:data:`~vrr.bench.corpus.REPORT_SEED` by default, the development seed
:data:`~vrr.bench.corpus.DEVELOPMENT_SEED` for tuning) it renders, once (cached on disk under
``--cache``, :mod:`vrr.bench.render_cache`):

* the truth: the ray-traced ``vrr_eye`` at ``--truth-spp`` samples, as two independent halves
  (seeds 1 and 2) whose mean is the truth and whose difference is its noise: with ``a``, ``b``
  the halves, the mean's squared error is ``mean((a − b)²) / 4`` (each half has variance σ², the
  mean σ²/2, the difference 2σ²), reported as the truth's own PSNR (target ≥ 50 dB);
* the input as a user makes it (``vrr render --layers 2``, or ``--layers``: the front surface
  and that many minus one peeled layers behind it, with the overscan this scene's largest blur
  needs, :func:`margin_px`) at ``--input-spp`` (≥ 4096: its noise is not the method's
  error); with ``--line-of-sight eye`` rendered along the eye's line of sight (``vrr render
  --line-of-sight``, :mod:`vrr.optics.line_of_sight`) and simulated with it;

then runs ``vrr.simulate`` with geometric PSFs (the truth's physics; chromatic aberration off,
the corpus eyes have none) and the behind layer, once to warm the PSFs and once timed (the warm
time), for each ``--subapertures`` setting, and scores the displayed images
(:func:`vrr.quality.display_scores`: sRGB, clipped; PSNR and SSIM). It prints and writes a
table per scene (``accuracy-seed<S>.csv``), the minimum and median per setting, and the
worst scene's truth, vrr image and ×4 difference as PNGs (``worst-<setting>-*.png``). Next to
each PSNR is the one against a noiseless truth (:func:`method_psnr_db`), for truths below 50 dB,
and next to each SSIM its estimate against a noiseless truth (:func:`method_ssim`): SSIM is
sensitive to noise in smooth regions, and against 4096-spp truths a perfect method scores
0.988–0.999 on the report corpus.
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

from vrr.bench.corpus import REPORT_SEED, CorpusScene, corpus
from vrr.quality import display_scores

DESCRIPTION = "occlusion accuracy on a seeded random-scene corpus against the ray-traced eye"

FIELDS = ("scene", "setting", "psnr_db", "method_psnr_db", "ssim", "method_ssim", "warm_s",
          "cold_s", "planes", "view_shift_arcmin",
          "truth_noise_db", "truth_spp", "input_spp", "layers", "margin_px", "description")
#: Depth-peeled layers of the input by default: the front surface and one behind it, as the
#: issue's user renders it (``vrr render --layers 2``).
INPUT_LAYERS = 2
#: The truth's own PSNR the issue asks for, dB.
TRUTH_TARGET_DB = 50.0
#: How the input is rendered: through the eye's line of sight, or a plain pinhole.
LINE_OF_SIGHT_MODES = ("eye", "none")
#: Amplification of the difference images.
DIFFERENCE_GAIN = 4.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenes", type=int, default=24, help="corpus scenes (default 24)")
    parser.add_argument("--seed", type=int, default=REPORT_SEED,
                        help=f"corpus seed (default {REPORT_SEED}, the report set; 22 is the "
                             "development set)")
    parser.add_argument("--first", type=int, default=0, help="index of the first scene (default 0)")
    parser.add_argument("--width", type=int, default=256, help="frame width, px (default 256)")
    parser.add_argument("--height", type=int, default=192, help="frame height, px (default 192)")
    parser.add_argument("--truth-spp", type=int, default=16384,
                        help="truth samples per pixel, rendered as two halves (default 16384)")
    parser.add_argument("--input-spp", type=int, default=4096,
                        help="samples per pixel of the pinhole input (default 4096)")
    parser.add_argument("--layers", type=int, default=INPUT_LAYERS,
                        help=f"depth-peeled layers of the input (default {INPUT_LAYERS}: the "
                             "front surface and the first one behind it; 3 adds the next, "
                             "which the blur reveals where near objects overlap)")
    parser.add_argument("--subapertures", default="1,auto",
                        help="comma list of vrr.simulate subapertures settings to compare "
                             "(integers, 'auto', or 'default' for simulate's default; default "
                             "1,auto: before and after)")
    parser.add_argument("--cache", default=None,
                        help="folder of cached renders (default: <out>/cache)")
    parser.add_argument("--variant", default="auto", help="Mitsuba variant (default auto)")
    parser.add_argument("--line-of-sight", choices=LINE_OF_SIGHT_MODES, default="none",
                        help="'none' (default): a plain pinhole input, the eye's whole image "
                             "shift left to its PSFs; 'eye': the input rendered with its view "
                             "shifted by the eye's line of sight and simulated with it "
                             "(vrr render --line-of-sight)")


def _settings(text: str) -> list[str]:
    settings = [s.strip() for s in str(text).split(",") if s.strip()]
    for s in settings:
        if s not in ("default", "auto") and not (s.isdigit() and int(s) >= 1):
            raise ValueError(f"--subapertures must list integers >= 1, 'auto' or 'default', "
                             f"got {s!r}")
    return settings


def _options(setting: str) -> dict:
    if setting == "default":
        return {}
    return {"subapertures": setting if setting == "auto" else int(setting)}


def truth_noise_db(half_a: np.ndarray, half_b: np.ndarray) -> float:
    """PSNR of the mean of two independent half-sample renders as displayed, dB (module notes)."""
    from vrr.io.png import srgb_encode

    a = srgb_encode(np.clip(np.asarray(half_a, dtype=np.float64), 0.0, 1.0))
    b = srgb_encode(np.clip(np.asarray(half_b, dtype=np.float64), 0.0, 1.0))
    mse = float(np.mean((a - b) ** 2)) / 4.0
    return math.inf if mse == 0.0 else 10.0 * math.log10(1.0 / mse)


def margin_px(scene: CorpusScene, eye) -> int:
    """Overscan the input needs for this scene's focus: the radius of its largest PSF, px.

    The largest blur is at the nearest or the farthest surface; its radius is that of the
    geometric PSF :func:`vrr.simulate` uses there (the PSF's half-size, plus one pixel: the ray
    deposit reaches 2 px beyond a ray, :data:`vrr.pointspread.geometric.DEPOSIT_REACH_PX`).
    ``overscan_px="auto"`` would size the margin for any focus in 0-10 D, several times the
    pixels to render at 4096 spp.
    """
    from vrr.layered.pipeline import sharp_vergence_dpt
    from vrr.pointspread import psf

    sharp = sharp_vergence_dpt(eye, scene.focus_distance_m)
    nearest = min(o.depth_m for o in scene.objects)
    sizes = [psf(eye, defocus_dpt=round(1.0 / d - sharp, 9), method="geometric",
                 pitch_arcmin=scene.pitch_arcmin).shape[-1]
             for d in (nearest, scene.backdrop.depth_m)]
    return max(sizes) // 2 + 1


def method_psnr_db(psnr: float, noise_db: float) -> float:
    """The PSNR against a noiseless truth: the truth's own noise taken out of the error, dB.

    The truth's noise is independent of vrr's error, so the squared errors add:
    ``MSE_measured = MSE_method + MSE_truth``. ``inf`` where the measured error is within the
    truth's noise (the method's error is not resolved by this truth).
    """
    excess = 10.0 ** (-psnr / 10.0) - 10.0 ** (-noise_db / 10.0)
    return math.inf if excess <= 0.0 else -10.0 * math.log10(excess)


def method_ssim(image: np.ndarray, half_a: np.ndarray, half_b: np.ndarray) -> float:
    """SSIM against a noiseless truth, estimated from the truth's two independent halves.

    Against the mean of the halves the truth's noise variance is ``σ²/2``, against one half
    ``σ²``: a score linear in that variance extrapolates to none as
    ``2 S(mean) − (S(a) + S(b)) / 2``. Exact in expectation for the mean squared error (the
    same argument as :func:`method_psnr_db`); for SSIM, whose deficit from the truth's noise is
    to first order proportional to its variance, an estimate (checked against a known
    noiseless image in tests/bench/test_accuracy.py). Capped at 1.
    """
    mean = display_scores(image, 0.5 * (half_a + half_b))[1]
    halves = 0.5 * (display_scores(image, half_a)[1] + display_scores(image, half_b)[1])
    return min(1.0, 2.0 * mean - halves)


def scene_renders(scene: CorpusScene, args) -> dict:
    """The scene's truth halves and input, rendered or from the cache."""
    from vrr.bench.render_cache import cached_render

    folder = Path(args.cache)
    path = scene.write(folder / "scenes")
    eye = scene.eye_spec.eye()
    frame = dict(width=scene.width, height=scene.height, pitch_arcmin=scene.pitch_arcmin,
                 variant=args.variant)
    half = max(1, args.truth_spp // 2)
    # the truth samples pixel x pupil jointly (vrr's sobol, not the XML's independent sampler)
    # and, like the simulation it is compared with, leaves out intraocular scatter
    halves = [cached_render(folder, f"{scene.name}-eye-{half}spp-seed{seed}", path, spp=half,
                            seed=seed, eye=eye, focus_distance_m=scene.focus_distance_m,
                            sampler="sobol", scatter=False, **frame)
              for seed in (1, 2)]
    shift = view_shift_of(eye, args.line_of_sight)
    source = cached_render(folder, f"{scene.name}-input-{args.input_spp}spp", path,
                           spp=args.input_spp, layers=args.layers,
                           overscan_px=margin_px(scene, eye),
                           **frame, **({} if shift is None else {"view_shift_arcmin": shift}))
    return dict(eye=eye, halves=halves, source=source, view_shift_arcmin=shift)


def view_shift_of(eye, mode: str) -> tuple[float, float] | None:
    """The input's view shift for ``--line-of-sight``: the eye's line of sight, or none."""
    from vrr.optics.line_of_sight import line_of_sight_arcmin

    return line_of_sight_arcmin(eye) if mode == "eye" else None


def _shift_text(shift: tuple[float, float] | None) -> str:
    return "none" if shift is None else f"{shift[0]:+.3f},{shift[1]:+.3f}'"


def _bench_scene(scene: CorpusScene, args, settings: list[str], rows: list[dict],
                 images: dict) -> None:
    import vrr

    print(f"[{scene.name}] {scene.describe()}", flush=True)
    renders = scene_renders(scene, args)
    a, b = (h.rgb for h in renders["halves"])
    truth = 0.5 * (a + b)
    noise = truth_noise_db(a, b)
    (front, depth), behind = renders["source"].layers[0], renders["source"].layers[1:]
    margin = (front.shape[0] - scene.height) // 2
    flag = "" if noise >= TRUTH_TARGET_DB else f" (below the {TRUTH_TARGET_DB:g} dB target)"
    shift = renders["view_shift_arcmin"]
    print(f"  truth {args.truth_spp} spp: its own noise {noise:.1f} dB{flag}; input "
          f"{args.input_spp} spp, {len(renders['source'].layers)} layers, margin {margin} px, "
          f"view shift {_shift_text(shift)}; renders "
          f"{sum(h.seconds for h in renders['halves']):.0f} s + "
          f"{renders['source'].seconds:.0f} s", flush=True)
    for setting in settings:
        # the ray-traced truth has no intraocular scatter: vrr.simulate adds it by default for
        # an eye that states its age (presbyope-60), which alone cost s2026-016 16 dB
        view = dict(focus_distance_m=scene.focus_distance_m, behind=behind, method="geometric",
                    overscan_px=margin, progress=False, scatter=False,
                    view_shift_arcmin=shift, **_options(setting))
        start = time.perf_counter()
        vrr.simulate(front, depth, renders["eye"], **view)
        cold = time.perf_counter() - start
        record: list = []
        start = time.perf_counter()
        image = vrr.simulate(front, depth, renders["eye"], on_plane=record.append, **view)
        warm = time.perf_counter() - start
        psnr, ssim = display_scores(image, truth)
        clean_ssim = method_ssim(image, a, b)
        rows.append(dict(scene=scene.name, setting=setting, psnr_db=round(psnr, 2),
                         method_psnr_db=round(method_psnr_db(psnr, noise), 2),
                         ssim=round(ssim, 4), method_ssim=round(clean_ssim, 4),
                         warm_s=round(warm, 3), cold_s=round(cold, 3),
                         planes=len(record), view_shift_arcmin=_shift_text(shift),
                         truth_noise_db=round(noise, 1),
                         truth_spp=args.truth_spp, input_spp=args.input_spp,
                         layers=len(renders["source"].layers), margin_px=margin,
                         description=scene.describe()))
        print(f"  subapertures {setting:8s} {psnr:6.2f} dB (noiseless truth: "
              f"{method_psnr_db(psnr, noise):6.2f} dB)  SSIM {ssim:.4f} (noiseless truth: "
              f"{clean_ssim:.4f})  warm {warm:6.2f} s"
              f"  (cold {cold:.2f} s, {len(record)} plane passes)", flush=True)
        worst = images.get(setting)
        if worst is None or psnr < worst[0]:
            images[setting] = (psnr, scene.name, truth, image)


def summary(rows: list[dict], settings: list[str]) -> list[str]:
    """Lines of the minimum and median PSNR and SSIM per setting."""
    lines = []
    for setting in settings:
        mine = [r for r in rows if r["setting"] == setting]
        if not mine:
            continue
        psnr = np.array([r["psnr_db"] for r in mine])
        ssim = np.array([r["ssim"] for r in mine])
        clean = np.array([r["method_ssim"] for r in mine])
        warm = np.array([r["warm_s"] for r in mine])
        worst = mine[int(np.argmin(psnr))]["scene"]
        lines.append(f"subapertures {setting}: {len(mine)} scenes, PSNR min {psnr.min():.2f} dB "
                     f"({worst}) median {np.median(psnr):.2f} dB; SSIM min {ssim.min():.4f} "
                     f"median {np.median(ssim):.4f}, below 0.99 {int(np.sum(ssim < 0.99))} "
                     f"(noiseless truth: min {clean.min():.4f}, below 0.99 "
                     f"{int(np.sum(clean < 0.99))}); warm median {np.median(warm):.2f} s")
    return lines


def _write_worst(out: Path, images: dict) -> None:
    from vrr.io.png import srgb_decode, srgb_encode, write_png

    for setting, (psnr, name, truth, image) in images.items():
        shown_truth = srgb_encode(np.clip(truth, 0.0, 1.0))
        shown = srgb_encode(np.clip(image, 0.0, 1.0))
        difference = np.clip(DIFFERENCE_GAIN * np.abs(shown - shown_truth), 0.0, 1.0)
        # the difference is of displayed values: decoded, so that the PNG shows it as it is
        for label, linear in (("truth", truth), ("vrr", image),
                              ("difference-x4", srgb_decode(difference))):
            write_png(out / f"worst-{setting}-{name}-{label}.png", linear)
        print(f"  worst for subapertures {setting}: {name} {psnr:.2f} dB -> "
              f"{out}/worst-{setting}-{name}-*.png")


def run(args: argparse.Namespace) -> int:
    from vrr.checks import MAX_LAYERS, integer
    from vrr.io.atomic import atomic_path

    settings = _settings(args.subapertures)
    integer(args.layers, "--layers", minimum=1, maximum=MAX_LAYERS)
    for flag, value, least in (("--scenes", args.scenes, 1), ("--first", args.first, 0),
                               ("--truth-spp", args.truth_spp, 2),
                               ("--input-spp", args.input_spp, 1),
                               ("--width", args.width, 256), ("--height", args.height, 192)):
        if value < least:
            raise ValueError(f"{flag} must be at least {least}, got {value}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    args.cache = args.cache or str(out / "cache")
    scenes = corpus(args.first + args.scenes, seed=args.seed, width=args.width,
                    height=args.height)[args.first:]
    print(f"machine: {platform.machine()}, {os.cpu_count()} CPUs, load "
          f"{os.getloadavg()[0]:.1f}; corpus seed {args.seed}, scenes {args.first}.."
          f"{args.first + args.scenes - 1}, {args.width}x{args.height} at 0.5'", flush=True)
    rows: list[dict] = []
    images: dict = {}
    started = time.perf_counter()
    for scene in scenes:
        _bench_scene(scene, args, settings, rows, images)
        table = out / f"accuracy-seed{args.seed}.csv"
        with atomic_path(table) as temp, open(temp, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(FIELDS))
            writer.writeheader()
            writer.writerows(rows)
    for line in summary(rows, settings):
        print(line)
    _write_worst(out, images)
    print(f"wrote {table} in {time.perf_counter() - started:.0f} s")
    return 0
