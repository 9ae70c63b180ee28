"""``vrr bench psf_colour``: colour PSF sets against the 5-nm weighted sums of monochromatic PSFs.

The clear chromatic eye (Thibos et al. 1992, reference 555 nm) at 3 and 7 mm and 0-3 D. For
each case the reference is, per channel, the sum every 5 nm from 380 to 780 nm of the wave
PSFs weighted by the channel's weight (the CIE table's ``V(λ)`` for luminance, the clipped sRGB
functions of :func:`vrr.pointspread.spectral.srgb_weights` for R, G, B), on the field of the
set it is scored against: each monochromatic PSF is computed once on the largest field of the
case, cut to the set's field and normalised there, as the set's own PSFs are (so the score is
the spectral quadrature's, not a difference of field truncation). Methods:

``luminance-old``
    The luminance mode before issue 21: :func:`~vrr.pointspread.spectral.luminance_node_count`
    ``(9, Δ)`` equal-weight ``V(λ)`` nodes from 496 nm, on one shared field as ``psf_rgb``
    computed them (the baseline of the cost ratio).
``luminance``
    :func:`vrr.psf_rgb` now (nodes placed by chromatic defocus,
    :mod:`vrr.pointspread.focus_nodes`).
``retinal-old`` / ``retinal``
    The retinal mode: 3 equal-weight nodes per channel before, ``psf_rgb`` now.

L1 (the worst channel) and the peak's relative error (the largest in size) are against the
reference; the time is per set (best of ``--repeat``, methods interleaved, cache off), and
``cost`` is its ratio to ``luminance-old`` in the same run.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from vrr.bench.repeat import add_repeat, repeat_count
from vrr.bench.table import Column, print_rows
from vrr.optics.eye import Eye
from vrr.optics.wavefront import Wavefront
from vrr.pointspread import PSFRequest, psf, psf_rgb, spectral
from vrr.pointspread.engine import planned_field_px
from vrr.pointspread.node_fields import fit

__all__ = ["DESCRIPTION", "add_arguments", "run", "colour_rows", "print_colour",
           "monochromatic_psfs", "weighted_sum"]

DESCRIPTION = "colour PSF sets (luminance, retinal) vs the 5-nm weighted sums, with cost"

PUPILS_MM = (3.0, 7.0)
DEFOCUS_DPT = (0.0, 0.5, 1.0, 2.0, 3.0)
#: --quick: the 3 mm pupil only, at these defocus values
QUICK_DEFOCUS_DPT = (0.0, 1.0)
REFERENCE_STEP_NM = 5.0
#: L1 and peak targets of issue 21 (marked in the table).
L1_TARGET = 5e-3
PEAK_TARGET = 0.03


def _old_sets(eye: Eye, defocus: float) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The wavelengths and weights, ``(channels, k)``, of the modes before issue 21."""
    nodes, weights = spectral.luminance_wavelengths(spectral.luminance_node_count(9, defocus))
    return {"luminance-old": (nodes[None, :], weights[None, :]),
            "retinal-old": spectral.channel_wavelengths(3)}


def _shared_field(eye: Eye, defocus: float, wavelengths: np.ndarray) -> np.ndarray:
    """``psf_rgb``'s set before issue 21: every wavelength on the largest planned field."""
    requests = [PSFRequest.from_optics(eye, defocus_dpt=defocus, wavelength_nm=float(lam),
                                       method="wave") for lam in wavelengths.ravel()]
    field = max(planned_field_px(request) for request in requests)
    return np.array([psf(eye, defocus_dpt=defocus, wavelength_nm=float(lam), method="wave",
                         size_px=field, cache=False) for lam in wavelengths.ravel()])


def _old_set(eye: Eye, defocus: float, wavelengths: np.ndarray, weights: np.ndarray) -> np.ndarray:
    images = _shared_field(eye, defocus, wavelengths)
    k = weights.shape[1]  # channel-major, as psf_rgb orders them
    out = np.stack([np.tensordot(weights[c], images[c * k : (c + 1) * k], 1)
                    for c in range(weights.shape[0])])
    return out / out.sum(axis=(1, 2), keepdims=True)


def _timed(compute, repeat: int) -> tuple[np.ndarray, float]:
    best, image = math.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        image = compute()
        best = min(best, time.perf_counter() - start)
    return image, best


def monochromatic_psfs(eye: Eye, defocus: float, field: int) -> tuple[np.ndarray, np.ndarray]:
    """The 5-nm grid (nm) and its monochromatic wave PSFs on a ``field``-pixel field."""
    grid = np.arange(380.0, 780.0 + 1e-9, REFERENCE_STEP_NM)
    return grid, np.array([psf(eye, defocus_dpt=defocus, wavelength_nm=float(lam),
                               method="wave", size_px=field, cache=False) for lam in grid])


def weighted_sum(images: np.ndarray, weight: np.ndarray, n: int) -> np.ndarray:
    """``Σ weight_k PSF_k`` with each PSF cut to ``n`` pixels and normalised there."""
    cut = fit(images, n)
    cut = cut / cut.sum(axis=(1, 2), keepdims=True)
    total = np.tensordot(weight, cut, 1)
    return total / total.sum()


def _score(image: np.ndarray, channel_weights: np.ndarray, images: np.ndarray):
    """Worst-channel L1 and the largest peak error against the references."""
    l1s, peaks = [], []
    for c, weight in enumerate(channel_weights):
        reference = weighted_sum(images, weight, image.shape[-1])
        l1s.append(float(np.abs(image[c] - reference).sum()))
        peaks.append(float(image[c].max() / reference.max() - 1.0))
    return max(l1s), max(peaks, key=abs), l1s, peaks


def _case_rows(pupil: float, defocus: float, repeat: int) -> list[dict]:
    eyes = {mode: Eye(Wavefront({}, pupil, 555.0), chromatic=mode)
            for mode in ("luminance", "retinal")}
    old = _old_sets(eyes["luminance"], defocus)
    computes = {
        "luminance-old": lambda: _old_set(eyes["luminance"], defocus, *old["luminance-old"]),
        "luminance": lambda: psf_rgb(eyes["luminance"], defocus_dpt=defocus, method="wave",
                                     cache=False, return_info=True),
        "retinal-old": lambda: _old_set(eyes["retinal"], defocus, *old["retinal-old"]),
        "retinal": lambda: psf_rgb(eyes["retinal"], defocus_dpt=defocus, method="wave",
                                   cache=False, return_info=True),
    }
    results: dict[str, tuple] = {}
    for _ in range(repeat):  # interleaved, best of repeat each
        for name, compute in computes.items():
            image, seconds = _timed(compute, 1)
            best = results.get(name, (None, math.inf))[1]
            results[name] = (image, min(best, seconds))
    sets, nodes = {}, {}
    for name, (image, _) in results.items():
        if isinstance(image, tuple):
            image, infos = image
            nodes[name] = len(infos[0])
        else:
            nodes[name] = old[name][0].shape[1]
        sets[name] = image[:1] if name.startswith("luminance") else image
    field = max(image.shape[-1] for image in sets.values())
    grid, images = monochromatic_psfs(eyes["luminance"], defocus, field)
    weights = {"luminance": spectral.cie_xyz(grid)[1:2], "retinal": spectral.srgb_weights(grid)}
    base = results["luminance-old"][1]
    rows = []
    for name, image in sets.items():
        l1, peak, l1s, peaks = _score(image, weights[name.split("-")[0]], images)
        seconds = results[name][1]
        rows.append({"pupil_mm": pupil, "defocus_dpt": defocus, "method": name,
                     "nodes": nodes[name], "field_px": image.shape[-1], "l1_error": l1,
                     "peak_rel_error": peak, "seconds": seconds, "cost_ratio": seconds / base,
                     "l1_channels": " ".join(f"{v:.4f}" for v in l1s),
                     "peak_channels": " ".join(f"{v:+.4f}" for v in peaks),
                     "meets": l1 <= L1_TARGET and abs(peak) <= PEAK_TARGET})
    return rows


def colour_rows(*, quick: bool = False, repeat: int = 1) -> list[dict]:
    """The table's rows: one per case and method (see the module notes)."""
    pupils = PUPILS_MM[:1] if quick else PUPILS_MM
    defocus_values = QUICK_DEFOCUS_DPT if quick else DEFOCUS_DPT
    return [row for pupil in pupils for defocus in defocus_values
            for row in _case_rows(pupil, defocus, max(1, int(repeat)))]


def print_colour(rows: list[dict]) -> None:
    """Print :func:`colour_rows`' table."""
    marked = [{**r, "ok": "yes" if r["meets"] else "no"} for r in rows]
    print_rows(
        marked,
        (Column("pupil_mm", "pupil", "5.1f"), Column("defocus_dpt", "D", "4.1f"),
         Column("method", "method", "<13"), Column("nodes", "nodes", "5d"),
         Column("l1_error", "L1", "7.4f"), Column("peak_rel_error", "peak", "+7.1%"),
         Column("seconds", "s/set", "6.2f"), Column("cost_ratio", "cost", "5.2f"),
         Column("ok", "ok", ">3")),
        title="Colour: psf_rgb sets vs the 5-nm weighted sums (clear chromatic eye, wave PSFs; "
              "cost = time / luminance-old's, same run)",
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``vrr bench psf_colour``'s options."""
    parser.add_argument("--quick", action="store_true", help="3 mm at 0 and 1 D only, one run")
    add_repeat(parser)


def run(args: argparse.Namespace) -> int:
    """Print the colour table and save it as ``psf_colour.csv`` under ``--out``."""
    from vrr.io.atomic import write_csv_rows

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = colour_rows(quick=args.quick, repeat=repeat_count(args))
    print_colour(rows)
    write_csv_rows(out / "psf_colour.csv", rows)
    _plot(rows, out / "psf_colour.png")
    print(f"wrote {out / 'psf_colour.csv'} and {out / 'psf_colour.png'}")
    return 0


def _plot(rows: list[dict], path: Path) -> None:
    """L1 against the cost ratio, one panel per pupil, the targets as lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vrr.figures.sheet import save_figure

    pupils = sorted({r["pupil_mm"] for r in rows})
    fig, axes = plt.subplots(1, len(pupils), figsize=(5.5 * len(pupils), 4.5), squeeze=False)
    for ax, pupil in zip(axes[0], pupils, strict=True):
        for method, marker in (("luminance-old", "o"), ("luminance", "*"),
                               ("retinal-old", "s"), ("retinal", "P")):
            sel = [r for r in rows if r["method"] == method and r["pupil_mm"] == pupil]
            ax.scatter([r["cost_ratio"] for r in sel], [r["l1_error"] for r in sel],
                       marker=marker, s=80, label=method, alpha=0.8)
        ax.axhline(L1_TARGET, color="k", lw=0.8, ls="--")
        ax.axvline(2.0, color="k", lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("time per set / luminance-old's (same run)")
        ax.set_title(f"{pupil:g} mm pupil, 0-3 D")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("L1 vs the 5-nm sum (worst channel)")
    axes[0][-1].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
