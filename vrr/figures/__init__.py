"""Vision-realistic figures: labelled contact sheets of what eyes see, built on vrr's public API.

``vrr figure NAME|all`` makes them (:func:`make_figures`); ``vrr psf`` draws one eye's optics.
Figure modules, one per figure, each with ``TITLE`` and ``make(context)``:
:mod:`~vrr.figures.cubes` (RAYS's four cubes), :mod:`~vrr.figures.road` (the road to Point
RAYS), :mod:`~vrr.figures.chart` (a letter chart through defocus, Krueger et al.),
:mod:`~vrr.figures.psf_sheet` (every preset's wavefront, PSFs and MTF),
:mod:`~vrr.figures.occlusion` (one depth edge: RAYS sum, vrr, ray-traced eye),
:mod:`~vrr.figures.before_after` (a patient before and after correction),
:mod:`~vrr.figures.speed` (``vrr bench``'s speed against error) and
:mod:`~vrr.figures.night` (the night road: glare by age, cataract and LASIK, against CIE 146).

Shared parts: :mod:`~vrr.figures.registry` (the names, running them), :mod:`~vrr.figures.context`
(renders, simulations, progress, timings), :mod:`~vrr.figures.cache` (renders and PSFs kept
between runs), :mod:`~vrr.figures.sizes` (tiny/small/full), :mod:`~vrr.figures.sheet` (panels
and contact sheets), :mod:`~vrr.figures.metrics` (MTF, diffraction limit, encircled energy),
:mod:`~vrr.figures.eye_numbers` and :mod:`~vrr.figures.eye_panels` (one eye's optics, for
``vrr psf`` and the ``psf`` figure), and :mod:`~vrr.figures.gallery` (the README's images).
"""

from vrr.figures.registry import FIGURES, FigureRun, figure_title, make_figures
from vrr.figures.sizes import SIZES, FigureSize

__all__ = ["FIGURES", "SIZES", "FigureSize", "FigureRun", "figure_title", "make_figures"]
