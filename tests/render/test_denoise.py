"""Opt-in denoising (Intel Open Image Denoise): nearer converged, recorded, never for truths."""

from __future__ import annotations

import numpy as np
import pytest

from vrr.quality import display_scores
from vrr.render import render_scene

#: The denoised 4-spp render must beat the raw one against a 256-spp render by at least this
#: much (dB as displayed). OIDN typically gains 8-15 dB at a few spp; 3 dB fails a denoiser
#: that does nothing or is fed the wrong auxiliary images, not one that is merely modest.
GAIN_DB = 3.0
#: The frame's mean colour is kept: a denoiser redistributes light, it does not make it.
MEAN_RTOL = 0.02
SIZE = dict(width=96, height=72, progress=False)


def test_a_denoised_render_is_closer_to_converged_and_says_so(variant, tmp_path):
    # pyoidn is the opt-in extra vrr[denoise]; make test installs it, so its absence fails here
    from vrr.io.exr import read_exr_attributes

    # a grainy render (vrr 0.x's sampler and lights) for the denoiser to work on
    options = dict(SIZE, variant=variant, sampler="independent", ambient_weight=1)
    converged = render_scene("cubes", spp=256, seed=1, **options).rgb
    raw = render_scene("cubes", spp=4, seed=2, **options)
    denoised = render_scene("cubes", tmp_path / "d.exr", spp=4, seed=2, denoise=True, **options)
    raw_db, _ = display_scores(raw.rgb, converged)
    denoised_db, _ = display_scores(denoised.rgb, converged)
    assert denoised_db > raw_db + GAIN_DB, (raw_db, denoised_db)
    assert denoised.rgb.mean() == pytest.approx(converged.mean(), rel=MEAN_RTOL)
    assert np.array_equal(denoised.depth_m, raw.depth_m)  # depth is never denoised
    assert "Open Image Denoise" in read_exr_attributes(tmp_path / "d.exr")["vrr.denoised"]
    assert "vrr.denoised" not in raw.attributes


def test_denoise_is_refused_for_truths_and_peeled_layers(variant, monkeypatch):
    options = dict(SIZE, variant=variant, spp=2, denoise=True)
    with pytest.raises(ValueError, match="never denoised"):
        render_scene("cubes", focus_distance_m=1.0, **options)
    with pytest.raises(ValueError, match="one layer"):
        render_scene("cubes", layers=2, **options)
    import sys

    monkeypatch.setitem(sys.modules, "pyoidn", None)  # as if it were not installed
    with pytest.raises(ValueError, match=r"pip install 'vrr\[denoise\]'"):
        render_scene("cubes", **options)
