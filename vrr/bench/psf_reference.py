"""``vrr bench psf``'s reference table: every method against the quadrature reference.

The cases of issue 21 (clear, defocused and aberrated 2-6 mm pupils at 555 nm and 0.5′), each
method's PSF scored by the L1 distance to :func:`vrr.pointspread.reference_psf` on the method's
own field, both normalised there. The wave method is also run as vrr sampled it before issue
21 (``before``: a rim cell's phase at the full cell's centre, the DFT period 1.25 × the field,
the coarse defocus mode from a 40 px blur), in the same process and interleaved with the
current sampling, so that the time ratio is same-run.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Iterator

import numpy as np

from vrr.bench.table import print_table
from vrr.optics.wavefront import Wavefront
from vrr.pointspread import PSFRequest, psf, pupil_samples, reference_psf, wave

__all__ = ["CASES", "reference_rows", "print_reference", "before_sampling"]

WAVELENGTH_NM = 555.0
PITCH_ARCMIN = 0.5
#: (label, Zernike coefficients µm, pupil mm, defocus D)
CASES = (
    ("clear 2 mm", {}, 2.0, 0.0),
    ("clear 3 mm", {}, 3.0, 0.0),
    ("clear 6 mm", {}, 6.0, 0.0),
    ("defocus 0.25 D, 3 mm", {}, 3.0, 0.25),
    ("defocus 1 D, 3 mm", {}, 3.0, 1.0),
    ("defocus 2 D, 3 mm", {}, 3.0, 2.0),
    ("defocus 0.25 D, 6 mm", {}, 6.0, 0.25),
    ("defocus 1 D, 6 mm", {}, 6.0, 1.0),
    ("defocus 2 D, 6 mm", {}, 6.0, 2.0),
    ("astigmatism j5 0.4 + j4 0.2", {5: 0.4, 4: 0.2}, 6.0, 0.0),
    ("coma j8 0.3", {8: 0.3}, 6.0, 0.0),
    ("trefoil j9 0.3", {9: 0.3}, 6.0, 0.0),
    ("spherical j12 0.2", {12: 0.2}, 6.0, 0.0),
    ("keratoconus-like", {7: -0.5, 6: 0.25, 12: 0.15}, 6.0, 0.0),
)
#: --quick: clear 3 mm, 1 D at 3 mm, coma (a few seconds)
QUICK_CASES = (1, 4, 10)
#: (label, psf() keyword arguments, sampling before issue 21)
VARIANTS = (
    ("auto before", {"method": "auto"}, True),
    ("auto", {"method": "auto"}, False),
    ("wave-tol1e-3", {"method": "wave", "tolerance": 1e-3}, False),
    ("hybrid", {"method": "hybrid"}, False),
    ("geometric", {"method": "geometric"}, False),
)


@contextlib.contextmanager
def before_sampling() -> Iterator[None]:
    """The wave sampling as it was before issue 21 (module constants, restored on exit)."""
    saved = (pupil_samples.RIM_PHASE, wave.PERIOD_FACTOR, wave.COARSE_MIN_BLUR_PX)
    pupil_samples.RIM_PHASE, wave.PERIOD_FACTOR, wave.COARSE_MIN_BLUR_PX = "centre", 1.25, 40.0
    try:
        yield
    finally:
        pupil_samples.RIM_PHASE, wave.PERIOD_FACTOR, wave.COARSE_MIN_BLUR_PX = saved


def _timed(wf: Wavefront, defocus: float, kwargs: dict, before: bool) -> tuple[np.ndarray, float]:
    with before_sampling() if before else contextlib.nullcontext():
        start = time.perf_counter()
        image = psf(wf, defocus_dpt=defocus, pitch_arcmin=PITCH_ARCMIN, cache=False, **kwargs)
        return image, time.perf_counter() - start


def reference_rows(*, quick: bool = False, repeat: int = 2) -> list[dict]:
    """One row per (case, variant): L1 against the reference, best time of ``repeat``."""
    from tqdm import tqdm

    chosen = [CASES[i] for i in QUICK_CASES] if quick else list(CASES)
    rows = []
    for label, coefficients, pupil, defocus in tqdm(chosen, desc="psf reference", disable=None):
        wf = Wavefront(coefficients, pupil, WAVELENGTH_NM)
        total = PSFRequest.from_optics(wf, defocus_dpt=defocus).wavefront
        best = {name: math.inf for name, _, _ in VARIANTS}
        images = {}
        for _ in range(max(1, repeat)):  # interleaved: the variants see the same machine load
            for name, kwargs, before in VARIANTS:
                images[name], seconds = _timed(wf, defocus, kwargs, before)
                best[name] = min(best[name], seconds)
        references: dict[int, np.ndarray] = {}
        for name, _, _ in VARIANTS:
            n = images[name].shape[0]
            if n not in references:
                references[n] = reference_psf(total, pitch_arcmin=PITCH_ARCMIN, size_px=n)
            rows.append({
                "case": label, "pupil_mm": pupil, "defocus_dpt": defocus, "variant": name,
                "size_px": n, "seconds": best[name],
                "l1_error": float(np.abs(images[name] - references[n]).sum()),
            })
    return rows


def print_reference(rows: list[dict]) -> None:
    """The L1 table (one column per variant, ms in brackets) and the time ratio after/before."""
    names = [name for name, _, _ in VARIANTS]
    cases = list(dict.fromkeys(r["case"] for r in rows))
    cell = {(r["case"], r["variant"]): r for r in rows}
    lines = []
    for case in cases:
        parts = [f"{cell[case, n]['l1_error']:8.2e} ({1e3 * cell[case, n]['seconds']:6.1f})"
                 for n in names]
        ratio = cell[case, "auto"]["seconds"] / cell[case, "auto before"]["seconds"]
        lines.append(f"{case:<28} " + " ".join(parts) + f" {ratio:6.2f}")
    after = sum(cell[c, "auto"]["seconds"] for c in cases)
    before = sum(cell[c, "auto before"]["seconds"] for c in cases)
    lines.append(f"{'total time auto/before':<28} {after / before:.2f}x "
                 f"({1e3 * after:.0f} ms / {1e3 * before:.0f} ms)")
    print_table(
        f"{'case':<28} " + " ".join(f"{n:>17}" for n in names) + f" {'t/t0':>6}",
        lines,
        title="Reference: L1 vs the quadrature reference on each method's field (ms per PSF)",
    )
