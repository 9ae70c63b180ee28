"""Convolution of a plane's arrays with its three channel PSFs: FFT, or direct where tiny.

All functions compute the 'same'-size linear convolution ``out(y) = Σ_x K(y − x) a(x)`` with the
PSF centred on its middle pixel and zero outside the array (the caller pads the window so
nothing it needs falls off the edge). A PSF holds the light a point sends to each offset, so
this is a true convolution, not a correlation: an asymmetric PSF (coma) keeps its orientation.

Precision
---------
The FFT's round-off is about ``ε · log N`` times the array's RMS, spread over every pixel. For
an HDR plane with a few very bright pixels (RMS far above the mean) float32's ``ε ≈ 6e-8``
would show as a faint noise floor in the dark parts, so an array whose RMS exceeds
:data:`FLOAT32_MAX_RMS_OVER_MEAN` times its mean is transformed in float64; others in float32,
which is about twice as fast. Values that must be non-negative are clipped at 0 by the caller
(the round-off is the only source of negatives).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
import scipy.fft as sfft
from scipy import ndimage

__all__ = [
    "DIRECT_MAX_PX",
    "convolve_pairs",
    "convolve_pairs_sets",
    "padding_px",
    "FLOAT32_MAX_RMS_OVER_MEAN",
    "fft_shape",
]

#: PSFs up to this many pixels across are applied directly (``scipy.ndimage.convolve``), which
#: beats a padded FFT on this size (measured with ``vrr bench simulate``'s FFT floor).
DIRECT_MAX_PX = 5
#: Above this ratio of RMS to mean an array is transformed in float64 (see module notes).
FLOAT32_MAX_RMS_OVER_MEAN = 30.0
#: Threads of each plane's transforms (:func:`convolve_pairs`). One: the plane loop prepares the
#: next planes' arrays in worker threads meanwhile (:mod:`vrr.layered.compositing`), and the
#: windows are small enough that splitting them costs more than it gains. Full road, 12
#: alternating runs in one process on the 2-core machine: best 0.77 against 0.83 s with every
#: core, median 0.90 against 0.94 s.
FFT_WORKERS = 1


def fft_shape(shape: tuple[int, int], n: int) -> tuple[int, int]:
    """Fast real-FFT shape holding a full linear convolution of ``shape`` with an ``n × n`` PSF."""
    return tuple(sfft.next_fast_len(s + n - 1, real=True) for s in shape)  # type: ignore[return-value]


def _needs_float64(arrays: Sequence[np.ndarray]) -> bool:
    for a in arrays:
        mean = float(np.mean(np.abs(a)))
        if mean == 0.0:
            continue
        # float32 squares: the pairwise sum errs ~1e-7 relative, far inside the threshold
        rms = math.sqrt(float(np.mean(np.square(a))))
        if rms > FLOAT32_MAX_RMS_OVER_MEAN * mean:
            return True
    return False


def _direct(a: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """``out(y) = Σ K(y − x) a(x)``, zero outside ``a``: :func:`scipy.ndimage.convolve`."""
    return ndimage.convolve(np.asarray(a, dtype=np.float64), kernel, mode="constant", cval=0.0)


def padding_px(n_px: int, r: int, zeros: tuple[int, int], spare: tuple[int, int]) -> int:
    """Zeros to append to an axis of ``n_px`` so a cyclic convolution is the linear one.

    With the PSF (radius ``r``) centred on index 0 and period ``N = n_px + p``, output ``y``
    reads inputs ``y − r … y + r`` modulo ``N``; a read that wraps lands on appended zeros,
    on the input's own zero margins ``zeros = (z_lo, z_hi)``, or on an output in the margins
    ``spare = (a_lo, a_hi)`` that the caller does not use. That holds for every other output
    when ``p ≥ r − a_lo − z_hi`` and ``p ≥ r − a_hi − z_lo`` (``p = r`` knowing nothing, where
    the full linear convolution needs ``2 r``).
    """
    return max(0, r - spare[0] - zeros[1], r - spare[1] - zeros[0])


def _zero_margins(arrays: np.ndarray) -> tuple[tuple[int, int], tuple[int, int]]:
    """Leading and trailing all-zero rows, then columns, of ``(a, h, w)``."""
    nonzero = np.any(arrays != 0, axis=0)
    margins = []
    for axis in (1, 0):
        used = np.flatnonzero(np.any(nonzero, axis=axis))
        size = nonzero.shape[1 - axis]
        margins.append((size, size) if used.size == 0 else
                       (int(used[0]), int(size - 1 - used[-1])))
    return margins[0], margins[1]


def _centred(kernels: np.ndarray, shape: tuple[int, int], dtype) -> np.ndarray:
    """``(k, n, n)`` PSFs on a zero ``shape`` grid with their centre at index ``(0, 0)``."""
    r = kernels.shape[-1] // 2
    out = np.zeros((kernels.shape[0], *shape), dtype=dtype)
    rows = np.r_[np.arange(r + 1), shape[0] - r + np.arange(r)]
    cols = np.r_[np.arange(r + 1), shape[1] - r + np.arange(r)]
    # offset d goes to index d mod N: rows r … n−1 of the PSF (d ≥ 0) first, then 0 … r−1
    order = np.r_[np.arange(r, 2 * r + 1), np.arange(r)]
    out[:, rows[:, None], cols[None, :]] = kernels[:, order][:, :, order]
    return out


def convolve_pairs(
    arrays: npt.NDArray[np.float32],
    pairs: Sequence[tuple[int, int]],
    kernels: npt.NDArray[np.float64],
    *,
    spare: tuple[tuple[int, int], tuple[int, int]] = ((0, 0), (0, 0)),
) -> npt.NDArray[np.float32]:
    """``out[p] = kernels[c] * arrays[i]`` for each ``(i, c)`` of ``pairs``, 'same' size, float32.

    Each array is transformed once however many PSFs it meets, and each distinct PSF once.
    The transforms are cyclic, padded only as far as :func:`padding_px` needs.

    Parameters
    ----------
    arrays : (a, h, w) float32
    pairs : sequence of (array index, PSF index)
    kernels : (k, n, n) float64
        Odd ``n``, centred.
    spare : ((top, bottom), (left, right))
        Output margins, px, that the caller discards: they may hold wrapped light.
    """
    return convolve_pairs_sets(arrays, pairs, [kernels], spare=spare)[0]


def convolve_pairs_sets(
    arrays: npt.NDArray[np.float32],
    pairs: Sequence[tuple[int, int]],
    kernel_sets: Sequence[npt.NDArray[np.float64]],
    *,
    spare: tuple[tuple[int, int], tuple[int, int]] = ((0, 0), (0, 0)),
) -> list[npt.NDArray[np.float32]]:
    """:func:`convolve_pairs` with each of several ``(k, n, n)`` PSF sets of one size ``n``
    (the sub-apertures' cells), the arrays transformed once for all: each set's result is the
    one :func:`convolve_pairs` gives it alone, to the bit."""
    sets = [np.asarray(k, dtype=np.float64) for k in kernel_sets]
    n = sets[0].shape[-1]
    if any(k.shape[-1] != n for k in sets):
        raise ValueError(f"kernel_sets must share one PSF size, got {[k.shape for k in sets]}")
    a, h, w = arrays.shape
    if n == 1:
        return [np.stack([arrays[i] * np.float32(k[c, 0, 0]) for i, c in pairs]) for k in sets]
    if n <= DIRECT_MAX_PX:
        return [np.stack([_direct(arrays[i], k[c]) for i, c in pairs]).astype(np.float32)
                for k in sets]
    r = n // 2
    zeros = _zero_margins(arrays)
    shape = tuple(sfft.next_fast_len(max(size + padding_px(size, r, zeros[k], spare[k]), n),
                                     real=True) for k, size in enumerate((h, w)))
    colour = sorted({i for i, _ in pairs})
    dtype = np.float64 if _needs_float64([arrays[i] for i in colour]) else np.float32
    spectra = sfft.rfft2(arrays.astype(dtype, copy=False), s=shape, workers=FFT_WORKERS)
    used = sorted({c for _, c in pairs})
    out = []
    for kernels in sets:
        kspec = dict(zip(used, sfft.rfft2(_centred(kernels[used], shape, dtype),
                                          workers=FFT_WORKERS), strict=True))
        products = np.empty((len(pairs), *spectra.shape[1:]), dtype=spectra.dtype)
        for p, (i, c) in enumerate(pairs):
            np.multiply(spectra[i], kspec[c], out=products[p])
        full = sfft.irfft2(products, s=shape, workers=FFT_WORKERS, overwrite_x=True)
        out.append(full[:, :h, :w].astype(np.float32))
        del products, full
    return out
