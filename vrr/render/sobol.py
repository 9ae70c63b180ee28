"""Owen-scrambled Sobol points in Dr.Jit: a randomised low-discrepancy set per pixel, in 4-D.

The ray-traced eye integrates each pixel over its area (2-D) and the pupil (2-D). Mitsuba's
samplers give each 2-D pair its own stratified set and pair them at random ("padding"), which
stratifies the pixel and the pupil apart but not their interaction: a defocused edge crossing
the blur depends on pixel position and pupil point together. Sobol's first four dimensions,
taken jointly, form a ``(t, m, 4)``-net for every ``2^m`` prefix, stratified in all four at
once.

Each dimension ``d`` of point ``i`` is ``C_d · bits(i)`` over GF(2) (:func:`sobol_matrices`,
from the primitive polynomials and initial direction numbers of Joe & Kuo 2008, the set scipy
uses too), randomised by nested uniform (Owen) scrambling with a hash (Burley 2020,
"Practical hash-based Owen scrambling", JCGT 9(4)): ``reverse(laine_karras(reverse(x), seed))``
with a seed per pixel, dimension and render. Owen scrambling keeps the net's stratification,
makes each point uniform on ``[0, 1)^4`` (an unbiased estimate) and gives independent sets to
different seeds (the two halves of :mod:`vrr.render.noise`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["sobol_matrices", "owen_sobol", "hash_u32", "SOBOL_DIMENSIONS"]

#: Dimensions :func:`owen_sobol` provides: the pixel's 2-D and the pupil's 2-D.
SOBOL_DIMENSIONS = 4
#: (degree s, coefficients a, initial m_1..m_s) of Sobol dimensions 2-4 (Joe & Kuo 2008);
#: dimension 1 is the van der Corput sequence.
_JOE_KUO = ((1, 0, (1,)), (2, 1, (1, 3)), (3, 1, (1, 3, 1)))
_BITS = 32


def sobol_matrices(dimensions: int = SOBOL_DIMENSIONS) -> np.ndarray:
    """Direction numbers ``v[d, k]`` (uint32): point ``i`` is the XOR of ``v[d, k]`` over its
    set bits ``k``."""
    if not 1 <= dimensions <= 1 + len(_JOE_KUO):
        raise ValueError(f"dimensions must be 1 to {1 + len(_JOE_KUO)}, got {dimensions!r}")
    v = np.zeros((dimensions, _BITS), dtype=np.uint64)
    v[0] = [1 << (_BITS - 1 - k) for k in range(_BITS)]
    for d, (s, a, initial) in enumerate(_JOE_KUO[: dimensions - 1], start=1):
        m = list(initial)
        for k in range(s, _BITS):
            value = m[k - s] ^ (m[k - s] << s)
            for j in range(1, s):
                if (a >> (s - 1 - j)) & 1:
                    value ^= m[k - j] << j
            m.append(value)
        v[d] = [m[k] << (_BITS - 1 - k) for k in range(_BITS)]
    return (v & 0xFFFFFFFF).astype(np.uint32)


def hash_u32(value, salt: int):
    """A 32-bit integer hash of ``value`` (Dr.Jit UInt32) and a constant ``salt`` (PCG-style)."""
    import drjit as dr

    x = (value ^ dr.opaque(type(value), salt & 0xFFFFFFFF)) * 0x9E3779B9 + 0x6C8E9CF5
    x = ((x >> ((x >> 28) + 4)) ^ x) * 277803737
    return (x >> 22) ^ x


def _reverse_bits(x):
    x = ((x >> 1) & 0x55555555) | ((x & 0x55555555) << 1)
    x = ((x >> 2) & 0x33333333) | ((x & 0x33333333) << 2)
    x = ((x >> 4) & 0x0F0F0F0F) | ((x & 0x0F0F0F0F) << 4)
    x = ((x >> 8) & 0x00FF00FF) | ((x & 0x00FF00FF) << 8)
    return (x >> 16) | (x << 16)


def _owen_scramble(x, seed):
    # Burley (2020), listing 3: Laine-Karras permutation in bit-reversed order
    x = _reverse_bits(x)
    x ^= x * 0x3D20ADEA
    x += seed
    x *= (seed >> 16) | 1
    x ^= x * 0x05526C56
    x ^= x * 0x53A22864
    return _reverse_bits(x)


def owen_sobol(index, pixel_seed, count_bits: int, dimensions: int = SOBOL_DIMENSIONS):
    """Owen-scrambled Sobol point ``index`` of a pixel's set, each dimension in ``[0, 1)``.

    Parameters
    ----------
    index : drjit UInt32
        The sample's index in its pixel's set, ``< 2**count_bits``.
    pixel_seed : drjit UInt32
        A seed per pixel and render (hashed again per dimension).
    count_bits : int
        Bits of the largest index (only these direction numbers are summed).
    dimensions : int, default 4

    Returns
    -------
    list of drjit Float
        One coordinate per dimension.
    """
    import drjit as dr
    import mitsuba as mi

    matrices = sobol_matrices(dimensions)
    coordinates = []
    for d in range(dimensions):
        x = dr.zeros(mi.UInt32, dr.width(index))
        for k in range(max(1, count_bits)):
            x = dr.select((index & (1 << k)) == 0, x, x ^ int(matrices[d, k]))
        scrambled = _owen_scramble(x, hash_u32(pixel_seed, 0x5F3759DF * (d + 1)))
        # the top 24 bits, so that the float is exact and below 1
        coordinates.append(mi.Float(scrambled >> 8) * (1.0 / (1 << 24)))
    return coordinates
