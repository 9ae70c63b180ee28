"""The layered engine's PSF request: plane j's PSFs at the pitch of pyramid level l
(``kernel_of_plane(j, level)``, ``kernels_of_planes(js, done, levels=...)``; issue 21/22)."""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from vrr.layered.level_choice import SET_WAVELENGTHS
from vrr.layered.pipeline import _prepare

#: The request runs the same engine on the same arguments: identical to round-off.
SAME_TOL = 1e-12


def _prepared(**options) -> dict:
    rgb = np.full((16, 16, 3), 0.5, dtype=np.float32)
    depth = np.linspace(0.5, 3.0, 16 * 16, dtype=np.float32).reshape(16, 16)
    eye = vrr.Eye(vrr.Wavefront({}, 3.0), chromatic="none")
    return _prepare(rgb, depth, eye, focus_distance_m=2.0, pitch_arcmin=0.5, **options)


def test_a_planes_psf_at_level_l_is_integrated_at_the_pitch_times_2_to_the_l() -> None:
    prepared = _prepared()
    planes = prepared["planes_dpt"]
    j = int(np.argmax(planes))  # the nearest plane: the most defocused
    eye = vrr.Eye(vrr.Wavefront({}, 3.0), chromatic="none")
    defocus = float(planes[j]) - 0.5  # sharp at 2 m
    for level in (0, 2):
        got = prepared["kernel_of_plane"](j, level)
        expected = vrr.psf_rgb(eye, defocus_dpt=round(defocus, 9), pitch_arcmin=0.5 * 2**level,
                               n_wavelengths=SET_WAVELENGTHS)
        assert got.shape == expected.shape
        assert np.abs(got - expected).max() < SAME_TOL
    counted = []
    many = prepared["kernels_of_planes"]([j, j], lambda: counted.append(1), levels=[2, 0])
    assert np.abs(many[0] - prepared["kernel_of_plane"](j, 2)).max() < SAME_TOL
    assert np.abs(many[1] - prepared["kernel_of_plane"](j, 0)).max() < SAME_TOL
    assert len(counted) == 2
    assert many[0].shape[-1] < many[1].shape[-1]  # coarser pixels: fewer of them


def test_a_callers_own_kernels_are_at_level_0_only() -> None:
    prepared = _prepared(kernels=lambda d: vrr.psf_rgb(vrr.Wavefront({}, 3.0), defocus_dpt=d))
    assert prepared["kernel_of_plane"](0).shape[0] == 3
    with pytest.raises(ValueError, match="level 0"):
        prepared["kernel_of_plane"](0, 1)


def test_levels_must_match_the_planes() -> None:
    prepared = _prepared()
    with pytest.raises(ValueError, match="one pyramid level per plane"):
        prepared["kernels_of_planes"]([0, 1], lambda: None, levels=[0])
    with pytest.raises(ValueError, match="levels"):
        prepared["kernels_of_planes"]([0], lambda: None, levels=[-1])
