"""The plane lattice has no plane a sliver from an end (a depth change of parts in 10⁶ would
then move a surface between two planes that occlude each other: s31-001, 0.7 dB)."""

from __future__ import annotations

import numpy as np

from vrr.layered.planes import END_MERGE_FRACTION, plane_vergences


def test_no_plane_lies_a_sliver_from_an_end():
    # focused on the nearest object: the focus (float64) and the nearest depth (float32) differ
    # by round-off only, and must not make two planes
    sharp = 1.0 / 0.5316
    nearest = 1.0 / float(np.float32(0.5316))
    planes = plane_vergences(sharp, 0.25, nearest, finest_dpt=0.0625)
    gaps = np.diff(planes)
    assert gaps.min() > END_MERGE_FRACTION * 0.0625
    assert planes[-1] == nearest and planes[0] == 0.0
    # away from the ends the lattice is untouched: every inner plane a whole step from focus
    inner = planes[1:-1]
    np.testing.assert_allclose((inner - sharp) / 0.0625, np.round((inner - sharp) / 0.0625),
                               atol=1e-9)
