"""Coarse pyramid levels for heavily blurred planes: convolve at ``1/s`` resolution, bring back up.

A plane blurred over ``B`` pixels holds no detail much finer than ``B``, so it can be box-averaged
by ``s = 2^L`` (:func:`downsample`), convolved with the PSF resampled onto the coarse grid
(:func:`coarse_kernels`: each fine tap splatted bilinearly at ``d / s``, which keeps the PSF's sum
and centroid), and interpolated back bilinearly (:func:`upsample`, coarse pixel ``I`` centred at
fine ``s·I + (s − 1)/2``).

Error bound (:func:`choose_level`)
    Per axis the three resampling steps act on the blurred result as the transfer function
    ``H_s(f) = sinc(s f) · sinc²(s f) · sinc²(s f)`` (box average, bilinear splat of the PSF,
    bilinear interpolation), and what the PSF passes above the coarse Nyquist ``1/(2s)`` is
    aliased. With the PSF's MTF ``M(f)`` the relative error of a sinusoid of any frequency is at
    most ``max(max_{f in band} M(f) |1 − H_s(f)|, max_{f out of band} M(f))``: a plane is
    convolved at the coarsest level whose bound is within the tolerance
    (:func:`choose_level`), and the bound is reported with it.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import scipy.fft as sfft

__all__ = [
    "DEFAULT_LEVEL_TOLERANCE",
    "MAX_LEVEL",
    "choose_level",
    "level_of_spectrum",
    "downsample",
    "coarse_kernels",
    "upsample",
]

#: Default bound on a level's relative error per frequency (see the module notes). Measured with
#: ``vrr bench simulate`` against the ray-traced eye at 0.5′ (behind layer): the card over a
#: wall 52.4 dB at full resolution, 52.0 at 0.02, 48.8 at 0.05; the cubes 48.6, 46.8 at 0.05.
DEFAULT_LEVEL_TOLERANCE = 0.02
#: Coarsest level considered (s = 32).
MAX_LEVEL = 5
#: A coarse PSF narrower than this (px) is never used: the bilinear steps would dominate it.
_MIN_COARSE_PX = 5


def _mtf(kernels: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """|OTF| of each channel (max over channels), with frequency grids (cycles / fine px)."""
    n = kernels.shape[-1]
    size = max(64, 2 * n)
    # in float32: the bound is compared with tolerances of ~1e-2, float32 errs ~1e-7
    spectrum = np.abs(sfft.rfft2(kernels.astype(np.float32), s=(size, size),
                                 workers=-1)).max(axis=0)
    fy = np.fft.fftfreq(size).astype(np.float32)[:, None]
    fx = np.fft.rfftfreq(size).astype(np.float32)[None, :]
    return spectrum, fy, fx


def _bound(spectrum, fy, fx, s: int, power: int = 5) -> float:
    def h(f):
        return np.sinc(s * f) ** power

    band = (np.abs(fy) <= 0.5 / s) & (np.abs(fx) <= 0.5 / s)
    inside = spectrum * np.abs(1.0 - h(fy) * h(fx))
    return float(max(np.max(np.where(band, inside, 0.0)), np.max(np.where(band, 0.0, spectrum))))


def choose_level(kernels: npt.ArrayLike, tolerance: float, *,
                 at_level: bool = False) -> tuple[int, float]:
    """Coarsest level whose error bound is ``≤ tolerance``, and that bound (``(0, 0.0)`` if
    none); ``at_level`` as :func:`level_of_spectrum`'s."""
    k = np.asarray(kernels, dtype=np.float64)
    if tolerance <= 0.0 or k.shape[-1] < 2 * _MIN_COARSE_PX:
        return 0, 0.0
    return level_of_spectrum(*_mtf(k), k.shape[-1], tolerance, at_level=at_level)


def level_of_spectrum(spectrum: np.ndarray, fy: np.ndarray, fx: np.ndarray, n_px: int,
                      tolerance: float, *, at_level: bool = False) -> tuple[int, float]:
    """:func:`choose_level` from an MTF ``spectrum`` sampled at ``fy`` × ``fx`` (cycles per
    frame pixel, shapes ``(ny, 1)`` and ``(1, nx)``) of a PSF ``n_px`` wide.

    ``at_level``: the PSF is integrated over the level's own pixels (asked for at its pitch)
    instead of splatted onto them from the frame's, so the transfer function of the steps is
    ``sinc⁴(s f)`` (box average, coarse pixel, bilinear interpolation) instead of ``sinc⁵``.
    """
    best = (0, 0.0)
    if tolerance <= 0.0 or n_px < 2 * _MIN_COARSE_PX:
        return best
    for level in range(1, MAX_LEVEL + 1):
        s = 2**level
        if n_px / s < _MIN_COARSE_PX:
            break
        bound = _bound(spectrum, fy, fx, s, 4 if at_level else 5)
        if bound > tolerance:
            break
        best = (level, bound)
    return best


def downsample(stack: np.ndarray, s: int) -> np.ndarray:
    """Box average of ``(m, h, w)`` by ``s`` (zero-padded to a multiple of ``s``), float32."""
    m, h, w = stack.shape
    hc, wc = -(-h // s), -(-w // s)
    if (hc * s, wc * s) != (h, w):
        padded = np.zeros((m, hc * s, wc * s), dtype=np.float32)
        padded[:, :h, :w] = stack
        stack = padded
    # rows first (the reduced axis has the contiguous rows inside it), then the columns as a
    # sum of ``s`` strided slices: both stream through memory, unlike one 5-d reduction
    rows = stack.reshape(m, hc, s, wc * s).sum(axis=2, dtype=np.float32)
    coarse = rows[..., 0::s].copy()
    for phase in range(1, s):
        coarse += rows[..., phase::s]
    coarse *= np.float32(1.0 / (s * s))
    return coarse


def coarse_kernels(kernels: np.ndarray, s: int) -> np.ndarray:
    """The PSFs on the grid ``s`` times coarser: fine tap at offset ``d`` splatted at ``d / s``."""
    n = kernels.shape[-1]
    r = n // 2
    rc = int(math.ceil(r / s)) + 1
    nc = 2 * rc + 1
    pos = np.arange(-r, r + 1) / s + rc
    i0 = np.floor(pos).astype(int)
    f = pos - i0
    # each fine row, then each fine column, splatted onto its two coarse neighbours: the fine
    # taps are in order and the spacing 1/s < 1 leaves no coarse index out between the first
    # and last, so each neighbour's sums are runs (reduceat; with two taps per row this beats a
    # matrix product, whose BLAS threads also stall on a busy machine)
    first = np.flatnonzero(np.diff(i0, prepend=-1))
    out = np.asarray(kernels, dtype=np.float64)
    for axis in (1, 2):
        moved = np.moveaxis(out, axis, 0)
        weights = f.reshape(-1, *([1] * (moved.ndim - 1)))
        acc = np.zeros((nc, *moved.shape[1:]))
        acc[i0[first]] += np.add.reduceat((1.0 - weights) * moved, first, axis=0)
        acc[i0[first] + 1] += np.add.reduceat(weights * moved, first, axis=0)  # (< nc: rc > r/s)
        out = np.moveaxis(acc, 0, axis)
    return np.ascontiguousarray(out)


def _up_axis(coarse: np.ndarray, s: int, n_fine: int, axis: int) -> np.ndarray:
    """Bilinear interpolation along ``axis`` (1 or 2) onto ``n_fine`` fine pixels.

    Fine pixel ``s k + φ`` lies at coarse position ``k + δ_φ``, ``δ_φ = (φ − (s − 1)/2) / s``
    in ``(−½, ½)``: it is ``c[k] + δ_φ (c[k ± 1] − c[k])``, the neighbour on ``δ_φ``'s side
    (none beyond the edges, where the edge value is held). Each phase ``φ`` is one strided
    slice, so the work is a few passes over the output.
    """
    n = coarse.shape[axis]

    def along(part):
        index = [slice(None)] * coarse.ndim
        index[axis] = part
        return tuple(index)

    step = np.diff(coarse, axis=axis)  # c[k + 1] − c[k]
    shape = list(coarse.shape)
    shape[axis] = n * s
    out = np.empty(shape, dtype=np.float32)
    if axis == coarse.ndim - 1:
        # along the contiguous axis each phase's slice is strided: write it whole, from the
        # steps to either neighbour padded with the edge's zero
        steps = {1: np.zeros_like(coarse), -1: np.zeros_like(coarse)}
        steps[1][along(slice(0, n - 1))] = step
        np.negative(step, out=steps[-1][along(slice(1, n))])
    for phase in range(s):
        delta = (phase - (s - 1) / 2.0) / s
        view = out[along(slice(phase, None, s))]
        if axis == coarse.ndim - 1:
            np.multiply(steps[1 if delta >= 0 else -1], np.float32(abs(delta)), out=view)
            view += coarse
            continue
        # across rows each phase is whole rows: c[k] + δ step[k] (δ ≥ 0) or c[k] + δ step[k − 1],
        # the held edge row copied, with no padded step arrays
        inner, edge = ((slice(0, n - 1), slice(n - 1, n)) if delta >= 0
                       else (slice(1, n), slice(0, 1)))
        np.multiply(step, np.float32(delta), out=view[along(inner)])
        view[along(inner)] += coarse[along(inner)]
        view[along(edge)] = coarse[along(edge)]
    return out[along(slice(0, n_fine))]


def upsample(coarse: np.ndarray, s: int, shape: tuple[int, int]) -> np.ndarray:
    """Bilinear interpolation of ``(m, hc, wc)`` back to ``(m, *shape)``, float32.

    Coarse pixel ``I`` is centred on fine ``s I + (s − 1)/2`` (the box of :func:`downsample`);
    beyond the outermost centres the edge value is held.
    """
    # columns first: the pass whose phases are strided in memory runs on the smaller array
    cols = _up_axis(np.asarray(coarse, dtype=np.float32), s, shape[1], 2)
    return _up_axis(cols, s, shape[0], 1)
