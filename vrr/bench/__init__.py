"""Benchmarks: ``vrr bench NAME`` commands that print and save tables and plots (not tests).

:mod:`~vrr.bench.psf` times each PSF method against its error to the quadrature reference
(issue 21's cases in :mod:`~vrr.bench.psf_reference`, the luminance mode's spectral sum in
:mod:`~vrr.bench.psf_colour`), and (:mod:`~vrr.bench.full_sets`) the whole PSF set of a
simulation cold and warm;
:mod:`~vrr.bench.simulate` scores the layered simulation against the ray-traced eye and times
it against the FFT floor of the same work, on the cases of :mod:`~vrr.bench.simulate_cases`
whose renders :mod:`~vrr.bench.render_cache` keeps on disk; :mod:`~vrr.bench.sweep` times sweeps
on Dask against the number of workers and a plain loop; :mod:`~vrr.bench.border` scores the
frame's edge band with and without a margin; :mod:`~vrr.bench.viewer` times ``vrr view`` in a
browser, click to image; :mod:`~vrr.bench.accuracy` scores the simulation against the ray-traced
eye on the seeded random scenes of :mod:`~vrr.bench.corpus` (:mod:`~vrr.bench.corpus_xml` writes
their XML); :mod:`~vrr.bench.scatter` times the eye's intraocular scatter on a warm frame and
prints its veil against CIE 146; :mod:`~vrr.bench.noise` measures the default render's noise,
time and bias against a converged render (and the ray-traced eye's truths at equal noise);
:mod:`~vrr.bench.table` prints their text tables and :mod:`~vrr.bench.repeat` reads their
``--repeat``.
The command is :mod:`vrr.cli.bench`.
"""

__all__: list[str] = []
