"""A render's own noise, estimated from two independent half renders, and the spp a target needs.

Every colour render is made of two halves with independent sampler seeds, ``A`` of ``n_a`` and
``B`` of ``n_b`` samples per pixel, and written as their sample-weighted mean
``x = (n_a A + n_b B) / n`` (``n = n_a + n_b``). Each half is an unbiased (randomised
quasi-Monte Carlo) estimate of the converged image, so with the per-sample variance ``σ²``
(``Var A = σ²/n_a``, as averaging independent passes gives)

    ``E |A − B|² = σ² (1/n_a + 1/n_b)``  and  ``Var x = σ²/n = E |A − B|² · n_a n_b / n²``,

``|A − B|²/4`` for equal halves: an unbiased estimate of the written image's mean squared error
against the converged render, with no reference needed. It is reported as a PSNR on the image as
displayed (both halves clipped to white and sRGB-encoded, as :func:`vrr.quality.display_scores`
scores images: the difference of the encoded halves carries the encoding's slope), so
``noise_psnr_db`` is directly comparable with a PSNR against a converged render; two renders
with different seeds agree to about ``noise_psnr_db − 3 dB``.

The estimate's own spread: over ``P`` pixels x 3 channels the mean of ``|A − B|²`` has relative
standard deviation about ``sqrt(2 / 3P)`` (0.2 % at 512 x 384), far below what a dB shows.
Stratified samplers converge faster than ``1/n`` within one pass, so combining two halves
costs about ``10 log10(√2) = 1.5 dB`` against one pass of ``n``; an honest estimate is worth it.

:func:`spp_for_noise` inverts ``Var ∝ 1/n`` (exact for independent passes; conservative for
stratified ones, whose larger passes do better) to plan the samples a noise target needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

__all__ = ["NoiseEstimate", "HalfSums", "estimate_noise", "spp_for_noise", "split_halves"]


@dataclass(frozen=True)
class NoiseEstimate:
    """A render's estimated noise (from its two half renders).

    Attributes
    ----------
    psnr_db : float
        Estimated PSNR of the image as displayed (sRGB, clipped to white, peak 1) against the
        converged render, dB; ``inf`` where the halves agree exactly (a noise-free scene).
    rms : float
        Estimated root-mean-square error of the linear values against the converged render.
    spp : int
        Samples per pixel of the image the estimate is for (both halves).
    """

    psnr_db: float
    rms: float
    spp: int

    @property
    def seeds_psnr_db(self) -> float:
        """The PSNR two renders of this noise with different seeds agree to, dB (3 dB less)."""
        return self.psnr_db - 10.0 * math.log10(2.0)

    def describe(self) -> str:
        return (f"noise {self.psnr_db:.1f} dB PSNR against converged as displayed (estimated "
                f"from two half renders; {self.spp} spp)")


@dataclass
class HalfSums:
    """Sample-weighted sums of a render's two halves, added to pass by pass.

    ``sums[h]`` is the sum over half ``h``'s passes of ``pass image x pass spp`` (float64),
    ``counts[h]`` its samples per pixel, ``passes`` the passes so far (each has its own seed).
    """

    sums: list = field(default_factory=lambda: [None, None])
    counts: list = field(default_factory=lambda: [0, 0])
    passes: int = 0

    def add(self, half: int, image: np.ndarray, spp: int) -> None:
        part = np.asarray(image, dtype=np.float64) * spp
        self.sums[half] = part if self.sums[half] is None else self.sums[half] + part
        self.counts[half] += spp
        self.passes += 1

    @property
    def spp(self) -> int:
        return self.counts[0] + self.counts[1]

    def pass_seed(self, seed: int) -> int:
        """The next pass's seed: ``seed * 65537 + passes`` (mod 2³²), its own for every pass."""
        return (seed * 65537 + self.passes) % (1 << 32)

    def mean(self) -> npt.NDArray[np.float32]:
        """The render: all samples' mean, float32."""
        total = self.sums[0] if self.sums[1] is None else self.sums[0] + self.sums[1]
        return (total / self.spp).astype(np.float32)

    def estimate(self, window: tuple[slice, slice] = (slice(None), slice(None))
                 ) -> NoiseEstimate | None:
        """The noise of :meth:`mean` over ``window`` (rows, columns); ``None`` with one half."""
        if min(self.counts) == 0:
            return None
        a = self.sums[0][window] / self.counts[0]
        b = self.sums[1][window] / self.counts[1]
        return estimate_noise(a, b, *self.counts)


def split_halves(spp: int) -> tuple[int, int]:
    """Samples per pixel of the two halves of ``spp`` (the first gets the odd one)."""
    return (spp + 1) // 2, spp // 2


def estimate_noise(half_a: npt.ArrayLike, half_b: npt.ArrayLike, n_a: int, n_b: int
                   ) -> NoiseEstimate:
    """Noise of ``(n_a A + n_b B) / (n_a + n_b)`` from its halves ``A`` and ``B`` (module notes).

    Parameters
    ----------
    half_a, half_b : array_like, (H, W, 3)
        Linear colour of the two halves, rendered with independent seeds.
    n_a, n_b : int
        Their samples per pixel, both >= 1.

    Returns
    -------
    NoiseEstimate

    Raises
    ------
    ValueError
        For halves of different shapes, non-finite values, or a half with no samples.
    """
    from vrr.io.png import srgb_encode

    a = np.asarray(half_a, dtype=np.float64)
    b = np.asarray(half_b, dtype=np.float64)
    if a.shape != b.shape:
        raise ValueError(f"half_b must have half_a's shape {a.shape}, got {b.shape}")
    if n_a < 1 or n_b < 1:
        raise ValueError(f"both halves need samples: n_a={n_a!r}, n_b={n_b!r}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("the half renders hold NaN or inf; no noise can be estimated")
    total = n_a + n_b
    factor = n_a * n_b / total**2
    mse_linear = float(np.mean((a - b) ** 2)) * factor
    shown = srgb_encode(np.clip(a, 0.0, 1.0)) - srgb_encode(np.clip(b, 0.0, 1.0))
    mse_display = float(np.mean(shown**2)) * factor
    psnr = math.inf if mse_display == 0.0 else -10.0 * math.log10(mse_display)
    return NoiseEstimate(psnr_db=psnr, rms=math.sqrt(mse_linear), spp=total)


def spp_for_noise(estimate: NoiseEstimate, target_psnr_db: float) -> int:
    """Samples per pixel that bring ``estimate`` to ``target_psnr_db`` (``Var ∝ 1/spp``).

    Never fewer than the estimate's own spp.
    """
    if not math.isfinite(estimate.psnr_db) or estimate.psnr_db >= target_psnr_db:
        return estimate.spp
    return max(estimate.spp,
               math.ceil(estimate.spp * 10.0 ** ((target_psnr_db - estimate.psnr_db) / 10.0)))
