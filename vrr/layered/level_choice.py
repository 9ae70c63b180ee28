"""A plane's pyramid level chosen before its PSFs are computed, so they are asked for at its pitch.

:func:`vrr.layered.pyramid.choose_level` takes the coarsest level whose error bound is within
the tolerance from the MTF of the plane's PSFs at the frame's pitch. A plane convolved on level
``L`` needs its PSFs integrated over pixels ``2**L`` times larger; whether that is cheaper
depends on the method. A wave set costs about the same at any pitch (its transforms are sized
by the field's angle over ``λ/D``, not by the pixels: measured 0.7-1.5x the 0.5′ time at
2-8′), but where the blur spans many waves ``auto`` computes a set on a coarse level as the
polychromatic hybrid (:func:`vrr.pointspread.engine.hybrid_suits`), 5-20x cheaper.

So :func:`plane_level` returns None (the plane keeps the frame-pitch path: its wave set at the
frame's pitch, the level from its MTF, the PSFs resampled) unless ``auto`` takes the hybrid on
a coarse level; then the level is chosen from the MTF of the hybrid set at the frame's pitch
(:data:`PROBE_RAYS` rays, no convolution beyond the set's own), whose transfer function is
within :data:`vrr.pointspread.engine.AUTO_HYBRID_TRANSFER_ERROR` of the wave set's, and only on
levels where ``auto`` takes the hybrid. ``tests/layered/test_level_choice.py`` checks the wave
set's exact bound at the chosen level against the tolerance (keratoconus at 8 and 10 D: 0.008
and 0.016, the same as the probe's to 1e-4).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from vrr.layered.pyramid import MAX_LEVEL, _bound, _mtf, level_of_spectrum
from vrr.optics.eye import Eye
from vrr.optics.wavefront import Wavefront
from vrr.pointspread.request import DEFAULT_TOLERANCE
from vrr.threads import Workers, thread_count

__all__ = ["plane_level", "plane_levels", "PROBE_RAYS", "SET_WAVELENGTHS"]

#: Rays of the probe (the hybrid set at the frame's pitch whose MTF chooses the level): its
#: MTF's noise is then ~1/sqrt(2e6) = 7e-4, well under the level tolerance.
PROBE_RAYS = 2_000_000
#: ``n_wavelengths`` of the sets :func:`vrr.simulate` asks for (:func:`vrr.psf_rgb`'s default
#: is 3): two thirds of the spectral nodes calibrated for a PSF's L1 at 0.5′. A plane's error
#: in the frame is its transfer function's, per frequency, at the pitch of use: against twice
#: the calibrated count, the largest ``|OTF|`` error is 0.0005-0.0037 (keratoconus, 6 mm, -2 to
#: 5 D; the 4 mm emmetrope, -0.5 to 4 D; in the chosen level's band 0.0003-0.0024), a fifth of
#: the level tolerance (0.02) or less; one third of the count erred up to 0.019 (0.0146 in band).
#: The road's cold PSFs then cost about two thirds (docs/guide/psf-accuracy.md, "The cold road").
SET_WAVELENGTHS = 2


@lru_cache(maxsize=4096)
def plane_level(
    optics: Wavefront | Eye,
    defocus_dpt: float,
    *,
    pitch_arcmin: float,
    tolerance: float,
    method: str = "auto",
) -> tuple[int, float] | None:
    """The pyramid level of the plane at ``defocus_dpt`` and its error bound, or None.

    None: the plane's PSFs are asked for at the frame's pitch and its level is chosen from
    their MTF, as before (the set is not one that ``auto`` computes more cheaply on a coarse
    level: a wave set costs the same at any pitch, the module notes). Memoised (a pure
    function of frozen optics and numbers): a simulation asks for the same planes on every
    frame.

    Parameters
    ----------
    optics : Wavefront or Eye
        As :func:`vrr.pointspread.psf_rgb`.
    defocus_dpt : float
        The plane's defocus, D.
    pitch_arcmin : float
        The frame's pixel pitch, arcmin.
    tolerance : float
        The level tolerance (:func:`vrr.layered.pyramid.choose_level`); 0 gives level 0.
    method : str, default "auto"
        The PSF method (:mod:`vrr.pointspread`); only ``"auto"`` changes with the pitch.

    Returns
    -------
    (level, bound) or None
    """
    if tolerance <= 0.0:
        return 0, 0.0
    if method != "auto" or not isinstance(optics, Eye):
        return None
    from vrr.pointspread.api import _hybrid_channels, _set_plan, sharpest_node
    from vrr.pointspread.engine import hybrid_suits

    # the plan psf_rgb makes for the frame's pitch (memoised: shared with a level-0 plane's)
    options = (("pitch_arcmin", pitch_arcmin), ("method", "auto"), ("size_px", None),
               ("tolerance", DEFAULT_TOLERANCE), ("n_rays", None))
    _, wavelengths, weights, requests, _, _ = _set_plan(optics, float(defocus_dpt), "cie",
                                                        SET_WAVELENGTHS, options)
    # the set's nodes do not depend on the pitch: auto's choice on each level is arithmetic
    rms_waves, blur_rad = sharpest_node(optics, float(defocus_dpt), wavelengths)

    def hybrid_at(level: int) -> bool:
        return hybrid_suits(rms_waves=rms_waves, blur_rad=blur_rad,
                            pitch_arcmin=pitch_arcmin * 2**level)

    coarsest = max((lv for lv in range(1, MAX_LEVEL + 1) if hybrid_at(lv)), default=0)
    if coarsest == 0:
        return None
    probe, _ = _hybrid_channels([r.replace(n_rays=PROBE_RAYS) for r in requests], weights, None)
    distinct = probe[:1] if np.array_equal(probe[0], probe[2]) else probe
    spectrum, fy, fx = _mtf(distinct)
    level, bound = level_of_spectrum(spectrum, fy, fx, probe.shape[-1], tolerance,
                                     at_level=True)
    level = min(level, coarsest)
    while level > 0 and not hybrid_at(level):
        level -= 1
    if level == 0:
        return None
    return level, _bound(spectrum, fy, fx, 2**level, 4)


def plane_levels(optics: Wavefront | Eye, defocus_dpt: Sequence[float], *, pitch_arcmin: float,
                 tolerance: float, method: str = "auto",
                 threads: int | None = None) -> list[tuple[int, float] | None]:
    """:func:`plane_level` of each defocus, computed in worker threads (the largest first)."""
    planes = [float(d) for d in np.ravel(defocus_dpt)]

    def one(d: float) -> tuple[int, float] | None:
        return plane_level(optics, d, pitch_arcmin=pitch_arcmin, tolerance=tolerance,
                           method=method)

    workers = thread_count() if threads is None else threads
    if workers == 1 or len(planes) < 2:
        return [one(d) for d in planes]
    with Workers(min(workers, len(planes))) as pool:
        order = sorted(set(planes), key=abs, reverse=True)
        futures = [pool.submit(one, d) for d in order]
        done = {d: f.result() for d, f in zip(order, futures, strict=True)}
    return [done[d] for d in planes]
