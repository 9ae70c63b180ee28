"""``vrr bench psf``'s colour table: luminance PSFs against the 5-nm ``V(λ)`` sum.

The clear chromatic eye (Thibos et al. 1992) at 3 and 7 mm and 0-3 D; the reference is the
``V(λ)``-weighted sum (CIE table, :func:`vrr.pointspread.spectral.cie_xyz`) of the wave PSFs
every 5 nm from 380 to 780 nm; ``before`` is the luminance mode before issue 21 (equal-weight
V(λ) nodes, :func:`~vrr.pointspread.spectral.luminance_wavelengths`), ``after`` is
:func:`vrr.psf_rgb`'s (nodes placed by chromatic defocus, :mod:`vrr.pointspread.focus_nodes`).
L1 and the peak's relative error, both on the larger of the two fields; times per set.
"""

from __future__ import annotations

import time

import numpy as np

from vrr.bench.table import print_table
from vrr.optics.eye import Eye
from vrr.optics.wavefront import Wavefront
from vrr.pointspread import psf, psf_rgb, spectral

__all__ = ["colour_rows", "print_colour"]

PUPILS_MM = (3.0, 7.0)
DEFOCUS_DPT = (0.0, 1.0, 2.0, 3.0)
#: --quick: the 3 mm pupil only, at these defocus values
QUICK_DEFOCUS_DPT = (0.0, 1.0)
REFERENCE_STEP_NM = 5.0


def _embed(image: np.ndarray, n: int) -> np.ndarray:
    out = np.zeros((n, n))
    lo = (n - image.shape[0]) // 2
    out[lo : lo + image.shape[0], lo : lo + image.shape[0]] = image
    return out


def _weighted(eye: Eye, defocus: float, wavelengths, weights) -> tuple[np.ndarray, float]:
    start = time.perf_counter()
    images = [psf(eye, defocus_dpt=defocus, wavelength_nm=float(lam), method="wave", cache=False)
              for lam in wavelengths]
    n = max(image.shape[0] for image in images)
    total = sum(w * _embed(image, n) for w, image in zip(weights, images, strict=True))
    return total / total.sum(), time.perf_counter() - start


def _score(image: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    n = max(image.shape[0], reference.shape[0])
    a, r = _embed(image, n), _embed(reference, n)
    return float(np.abs(a - r).sum()), float(a.max() / r.max() - 1.0)


def colour_rows(*, quick: bool = False) -> list[dict]:
    rows = []
    grid = np.arange(380.0, 780.0 + 1e-9, REFERENCE_STEP_NM)
    for pupil in PUPILS_MM[:1] if quick else PUPILS_MM:
        eye = Eye(Wavefront({}, pupil, 555.0), chromatic="luminance")
        for defocus in QUICK_DEFOCUS_DPT if quick else DEFOCUS_DPT:
            reference, _ = _weighted(eye, defocus, grid, spectral.cie_xyz(grid)[1])
            old_nodes, old_weights = spectral.luminance_wavelengths(
                spectral.luminance_node_count(9, defocus))
            before, t_before = _weighted(eye, defocus, old_nodes, old_weights)
            start = time.perf_counter()
            after, infos = psf_rgb(eye, defocus_dpt=defocus, method="wave", cache=False,
                                   return_info=True)
            t_after = time.perf_counter() - start
            for label, image, seconds, count in (("before", before, t_before, old_nodes.size),
                                                 ("after", after[0], t_after, len(infos[0]))):
                l1, peak = _score(image, reference)
                rows.append({"pupil_mm": pupil, "defocus_dpt": defocus, "variant": label,
                             "nodes": count, "l1_error": l1, "peak_rel_error": peak,
                             "seconds": seconds})
    return rows


def print_colour(rows: list[dict]) -> None:
    print_table(
        f"{'pupil':>5} {'D':>4} {'variant':<7} {'nodes':>5} {'L1':>8} {'peak':>7} {'s':>7}",
        (f"{r['pupil_mm']:5.1f} {r['defocus_dpt']:4.1f} {r['variant']:<7} {r['nodes']:5d} "
         f"{r['l1_error']:8.4f} {r['peak_rel_error']:+7.1%} {r['seconds']:7.2f}" for r in rows),
        title="Colour: luminance PSF vs the 5-nm V(λ) sum (clear chromatic eye)",
    )
