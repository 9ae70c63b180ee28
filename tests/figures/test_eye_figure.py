"""``vrr psf``'s figure with PSFs wider than the MTF's transform (issue 24: 7), and its panels'
text kept apart (15)."""

from __future__ import annotations

import pytest

import vrr
from vrr.figures.eye_numbers import eye_numbers
from vrr.figures.eye_panels import eye_figure, eye_plot
from vrr.figures.metrics import MTF_PAD_PX
from vrr.layered.reference import disk_psf

#: A 4 mm eye 10 D out of focus spreads light over a disk 4e-3 * 10 rad = 137.5' across: a
#: field of about 141 px at 1', and 561 px at 0.25' (wider than MTF_PAD_PX = 256).
WIDE_DEFOCUS_DPT = 10.0


@pytest.fixture
def disk_engine(monkeypatch):
    """vrr.psf replaced by the analytic geometric disk (fast, and independent of the engine)."""
    real = vrr.psf

    def psf(optics, *, defocus_dpt=0.0, pitch_arcmin=0.5, return_info=False, **options):
        if not isinstance(optics, vrr.Eye):  # the diffraction limit: the real (small) one
            return real(optics, pitch_arcmin=pitch_arcmin, **options)
        image = disk_psf(defocus_dpt, optics.pupil_diameter_mm, pitch_arcmin)

        class Info:
            method = "disk"
        return (image, Info()) if return_info else image

    monkeypatch.setattr(vrr, "psf", psf)


def test_psfs_wider_than_the_transform_share_one_frequency_axis(disk_engine):
    eye = vrr.load_eye("emmetrope")
    numbers = eye_numbers(eye, [0.0, WIDE_DEFOCUS_DPT], pitch_arcmin=0.25,
                          through_focus=False)
    assert numbers.psfs[1].shape[0] > MTF_PAD_PX > numbers.psfs[0].shape[0]
    n = numbers.mtf_frequency_cpd.size
    assert all(curve.size == n for curve in numbers.mtfs) and numbers.diffraction_mtf.size == n
    # an MTF: 1 at zero frequency, never above it (the |OTF| of a non-negative PSF)
    for curve in [*numbers.mtfs, numbers.diffraction_mtf]:
        assert curve[0] == pytest.approx(1.0) and curve.max() <= 1.0 + 1e-12


def test_the_figure_of_a_wide_psf_is_drawn(disk_engine, tmp_path):
    eye = vrr.load_eye("emmetrope")
    numbers = eye_numbers(eye, [0.0, WIDE_DEFOCUS_DPT], pitch_arcmin=0.25)
    assert eye_figure(numbers, tmp_path / "wide.png").stat().st_size > 0


def test_no_panel_title_lies_on_the_labels_of_the_row_above():
    # the real engine at 2' pixels (fast); the keratoconus's PSF labels sat on the 2-D MTF's
    # two-line title under tight_layout
    eye = vrr.load_eye("keratoconus")
    figure = eye_plot(eye_numbers(eye, [0.0, 1.0, 3.0], pitch_arcmin=2.0))
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    axes = [a for a in figure.get_axes() if a.get_subplotspec() is not None]  # no colour bars
    top = [a for a in axes if a.get_subplotspec().rowspan.start == 0]
    bottom = [a for a in axes if a.get_subplotspec().rowspan.start == 1]
    labels = [a.xaxis.label.get_window_extent(renderer) for a in top]
    labels += [t.get_window_extent(renderer) for a in top for t in a.get_xticklabels()
               if t.get_text()]
    titles = [a.title.get_window_extent(renderer) for a in bottom if a.get_title()]
    assert titles and labels
    overlaps = [(t, b) for t in titles for b in labels if t.overlaps(b)]
    assert not overlaps
