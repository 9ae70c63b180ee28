"""Spectral weights of the three sRGB channels, for :func:`vrr.pointspread.psf_rgb`.

A linear-sRGB channel value of an equal-energy spectrum ``S`` is ``∫ S(λ) r̄_c(λ) dλ``, where
``r̄_c`` are the sRGB colour-matching functions: the CIE 1931 2° functions ``x̄, ȳ, z̄`` combined
by the XYZ -> linear sRGB matrix of IEC 61966-2-1. The blurred channel is then
``∫ S r̄_c PSF_λ dλ``, so for a spectrum flat across the channel's band the channel's PSF is the
``r̄_c``-weighted mean of the monochromatic PSFs. vrr uses

    w_c(λ) = max(0, r̄_c(λ)),   380 nm ≤ λ ≤ 780 nm,

clipping the negative lobes (which no physical light makes; the red channel's lobe near 440-540
nm is what clipping removes), with ``x̄, ȳ, z̄`` the CIE's own 1 nm table (CIE 018:2019,
shipped as ``vrr/data/cie/cie1931_2deg.csv`` with its source; before issue 21 vrr used the
Wyman-Sloan-Shirley fit, ~2e-3 off the table in ``V(λ)``). The
wavelengths of a channel are ``n`` equal-weight nodes: the midpoints in cumulative weight of
``n`` bands that each hold ``1/n`` of the channel's weight (a quadrature of the weighted mean).

The luminance mode weights by the photopic luminous efficiency ``V(λ) = ȳ(λ)`` (CIE 1924, the
``ȳ`` of the 1931 observer): one polychromatic PSF, as the achromatic (luminance) pathway sees
the retinal image. Through a chromatic eye both modes place their wavelengths by chromatic
defocus (:mod:`vrr.pointspread.focus_nodes`); the equal-weight nodes here
(:func:`channel_wavelengths`, :func:`luminance_wavelengths`) serve optics without chromatic
defocus, the ray-traced eye sensor and the hybrid sets, and :func:`luminance_node_count` is the
luminance mode's count before issue 21 (kept as ``vrr bench psf_colour``'s baseline).

The simple mode uses one wavelength per channel: 700, 510 and 440 nm (one representative
wavelength per channel; the centroids of the clipped weights above are about 601, 541 and
452 nm, see :func:`channel_wavelengths`).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from vrr.checks import integer

__all__ = [
    "SIMPLE_WAVELENGTHS_NM",
    "channel_wavelengths",
    "luminance_wavelengths",
    "luminance_node_count",
    "cie_xyz",
    "srgb_weights",
]

#: One wavelength per channel (R, G, B) for ``spectrum="simple"``, nm.
SIMPLE_WAVELENGTHS_NM = (700.0, 510.0, 440.0)
#: Wavelength range the weights are integrated over, nm.
RANGE_NM = (380.0, 780.0)
#: Below this defocus (D) the luminance mode uses all its nodes; beyond, proportionally fewer.
LUMINANCE_FULL_NODES_DPT = 1.25
#: Fewest luminance nodes at any defocus.
MIN_LUMINANCE_NODES = 3

#: XYZ -> linear sRGB (IEC 61966-2-1:1999, D65 white).
XYZ_TO_SRGB = np.array(
    [
        [3.2406, -1.5372, -0.4986],
        [-0.9689, 1.8758, 0.0415],
        [0.0557, -0.2040, 1.0570],
    ]
)


@lru_cache(maxsize=1)
def cie_table() -> tuple[np.ndarray, np.ndarray]:
    """The CIE 1931 2° table shipped in ``vrr/data/cie/cie1931_2deg.csv``: wavelengths (nm,
    1 nm steps, 360-830) and ``(x̄, ȳ, z̄)``, shape ``(3, n)``; read-only arrays.

    The file's header cites its source (CIE 018:2019, the CIE data set, as tabulated by the
    CVRL). ``ȳ`` is the CIE 1924 photopic luminous efficiency ``V(λ)``.
    """
    from vrr.resources import data_dir

    lines = (data_dir() / "cie" / "cie1931_2deg.csv").read_text().splitlines()
    rows = [line for line in lines if line and not line.startswith("#")][1:]  # past the header
    table = np.array([[float(v) for v in row.split(",")] for row in rows])
    wavelengths, xyz = table[:, 0].copy(), np.ascontiguousarray(table[:, 1:4].T)
    return _read_only(wavelengths), _read_only(xyz)


def cie_xyz(wavelength_nm: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """CIE 1931 2° colour-matching functions ``(x̄, ȳ, z̄)``, shape ``(3, ...)``.

    Linear interpolation of the CIE's 1 nm table (:func:`cie_table`), 0 outside 360-830 nm.
    ``ȳ`` is the photopic ``V(λ)`` (CIE 1924).
    """
    lam = np.asarray(wavelength_nm, dtype=np.float64)
    grid, xyz = cie_table()
    return np.stack([np.interp(lam, grid, row, left=0.0, right=0.0) for row in xyz])


def srgb_weights(wavelength_nm: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Clipped sRGB colour-matching functions ``w_c(λ)``, shape ``(3, ...)``, each >= 0."""
    xyz = cie_xyz(wavelength_nm)
    rgb = np.tensordot(XYZ_TO_SRGB, xyz, axes=1)
    return np.maximum(rgb, 0.0)


def _equal_weight_nodes(weights: np.ndarray, grid: np.ndarray, n: int) -> np.ndarray:
    """Midpoints in cumulative weight of ``n`` bands holding ``1/n`` of ``weights`` each, nm."""
    targets = (np.arange(n) + 0.5) / n
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (weights[1:] + weights[:-1]))])
    cdf /= cdf[-1]
    return np.round(np.interp(targets, cdf, grid), 3)


def channel_wavelengths(n_per_channel: int) -> tuple[np.ndarray, np.ndarray]:
    """Wavelengths (nm) and weights for each channel, both of shape ``(3, n_per_channel)``.

    Weights of a channel sum to 1.
    """
    return _channel_nodes(integer(n_per_channel, "n_wavelengths", minimum=1))


@lru_cache(maxsize=32)
def _channel_nodes(n: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`channel_wavelengths`, memoised (a pure function of ``n``; read-only arrays): every
    ``psf_rgb`` call asks for the nodes, cache hits included."""
    grid = np.linspace(*RANGE_NM, 4001)
    weights = srgb_weights(grid)
    wavelengths = np.stack([_equal_weight_nodes(weights[c], grid, n) for c in range(3)])
    return _read_only(wavelengths), _read_only(np.full((3, n), 1.0 / n))


def luminance_wavelengths(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` equal-weight wavelengths (nm) of the photopic ``V(λ)`` and their weights (sum 1).

    Examples
    --------
    >>> wavelengths, weights = luminance_wavelengths(1)
    >>> 555 < float(wavelengths[0]) < 565, float(weights.sum())
    (True, 1.0)
    """
    return _luminance_nodes(integer(n, "n_wavelengths", minimum=1))


@lru_cache(maxsize=32)
def _luminance_nodes(n: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`luminance_wavelengths`, memoised like :func:`_channel_nodes`."""
    grid = np.linspace(*RANGE_NM, 4001)
    nodes = _equal_weight_nodes(cie_xyz(grid)[1], grid, n)
    return _read_only(nodes), _read_only(np.full(n, 1.0 / n))


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


def luminance_node_count(n_max: int, defocus_dpt: float) -> int:
    """V(λ) nodes for a luminance PSF at ``defocus_dpt``: ``n_max`` up to 1.25 D, fewer beyond.

    ``max(3, ceil(n_max · min(1, 1.25 / |Δ|)))``. Measured on the clear 4 mm eye (the worst
    case: no higher-order aberrations blur the chromatic spread away) against 24 nodes, the
    wave PSF's L1 error is 0.03 with 9 nodes in focus and at 1 D, 0.029 with 5 nodes at 2 D,
    0.024 with 3 at 4 D and 0.014 with 3 at 10 D: the spectral quadrature's error falls as
    the blur grows, so the cost (wave PSFs at large defocus) falls threefold at no loss.

    Examples
    --------
    >>> [luminance_node_count(9, d) for d in (0.0, 1.0, 2.0, 4.0, 10.0)]
    [9, 9, 6, 3, 3]
    """
    n_max = integer(n_max, "n_wavelengths", minimum=1)
    share = min(1.0, LUMINANCE_FULL_NODES_DPT / max(abs(float(defocus_dpt)), 1e-12))
    return min(n_max, max(MIN_LUMINANCE_NODES, math.ceil(n_max * share - 1e-9)))
