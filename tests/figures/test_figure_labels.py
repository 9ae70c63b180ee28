"""What the figures' labels and notes say (issue 24: 9, 11, 12)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import vrr
from vrr.figures.context import view_label
from vrr.figures.psf_sheet import OBJECT_DPT, row_defocus_dpt
from vrr.figures.registry import figure_notes
from vrr.layered.border import ApproximateBorderWarning

#: The road's 20/640 post, m.
NEAR_POST_M = 0.1128


def test_a_presbyope_panel_says_where_it_is_sharp_not_only_where_it_tries():
    eye = vrr.load_eye("presbyope-60")
    label = view_label(eye, f"20/640 post ({NEAR_POST_M:.2g} m)", "vrr occlusion",
                       focus_distance_m=NEAR_POST_M)
    # independent: Hofstetter's amplitude 18.5 - 0.3 * 60 = 0.5 D, less the eye's own refraction
    # M (positive: a hyperopic error the accommodation must first overcome): about 2.9 m
    amplitude = 18.5 - 0.3 * eye.age_years
    near_point_m = 1.0 / (amplitude - eye.refraction_dpt)
    assert f"but sharp only at {near_point_m:.3g} m" in label


def test_a_myope_looking_far_is_sharp_only_at_its_far_point():
    eye = vrr.load_eye("myope-2d")
    label = view_label(eye, "infinity", "vrr occlusion", focus_distance_m=math.inf)
    # -2.00 DS at 12 mm: -2 / (1 + 0.012 * 2) = -1.953 D at the cornea, far point 0.512 m
    assert "but sharp only at 0.512 m" in label


def test_an_eye_that_reaches_its_focus_gets_no_third_line():
    for name, focus in (("emmetrope", NEAR_POST_M), ("emmetrope", math.inf),
                        ("myope-2d", 0.4)):
        label = view_label(vrr.load_eye(name), "x", "vrr", focus_distance_m=focus)
        assert label.count("\n") == 1, (name, label)


def test_every_psf_sheet_row_shows_its_eyes_condition():
    assert row_defocus_dpt(vrr.load_eye("emmetrope")) == list(OBJECT_DPT)
    myope = row_defocus_dpt(vrr.load_eye("myope-2d"))
    corneal_dpt = -2.0 / (1.0 + 0.012 * 2.0)  # -2.00 DS at 12 mm, at the cornea
    np.testing.assert_allclose(myope, [corneal_dpt + v for v in OBJECT_DPT], atol=0.01)
    # so its first PSF is not the emmetrope's (issue 24, 12: it was, at Δ = 0)
    blurred = vrr.psf(vrr.load_eye("myope-2d"), defocus_dpt=myope[0], pitch_arcmin=2.0)
    sharp = vrr.psf(vrr.load_eye("emmetrope"), defocus_dpt=0.0, pitch_arcmin=2.0)
    assert blurred.max() < 0.5 * sharp.max()


def _caught(*messages):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for category, text in messages:
            warnings.warn(text, category, stacklevel=1)
    return caught


def test_border_warnings_of_a_figure_are_one_note_without_render_advice():
    border = "the outer {} px of the frame are approximate (...); render with a margin " \
             "('vrr render --overscan auto', the default) to make them exact"
    caught = _caught(*[(ApproximateBorderWarning, border.format(w)) for w in (12, 40, 7)],
                     (UserWarning, "something else"), (UserWarning, "something else"))
    notes = figure_notes(caught)
    assert notes[0] == "something else" and len(notes) == 2
    assert notes[1].startswith("3 panels: the outer 40 px or less approximate")
    assert "vrr render" not in " ".join(notes) and "--overscan" not in " ".join(notes)


@pytest.mark.parametrize("messages", [[], [(UserWarning, "a")]])
def test_no_border_note_without_border_warnings(messages):
    assert not [n for n in figure_notes(_caught(*messages)) if "panel" in n]
