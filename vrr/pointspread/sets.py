"""Many planes' PSF sets at once: :func:`psf_rgb_planes`, :func:`psf_rgb` over worker threads.

A simulation asks for one :func:`psf_rgb` per dioptric plane (41 of them from 0 to 10 D). Each
set is independent of the others, and one set leaves a core idle most of the time: its FFTs use
both cores of a 2-core machine, but the pupil, the phasor and the pixel integration between
them run on one, and small PSFs spend much of their time in Python. So the sets are computed in
``threads`` worker threads (numpy and the FFTs release the GIL), the largest blur first, so the
last ones to finish are small.

Measured (``vrr bench psf``, the ``Full sets`` table, on the 2-core CI-like machine): the
emmetrope's 41 planes in luminance mode 1.3–1.8 s one after another, 0.96–1.16 s in two
threads; ``keratoconus``, whose large transforms already keep both cores and the memory busy,
9.4–11.1 s against 7.8–10.0 s. The PSFs are the same to the bit: each set is computed exactly as
:func:`psf_rgb` computes it, in whatever thread (tested).

Each PSF checks its own memory against vrr's budget (:mod:`vrr.memory`) before it allocates;
with ``threads`` sets in flight the peak is up to ``threads`` times one set's.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import as_completed

import numpy as np
import numpy.typing as npt

from vrr.checks import integer
from vrr.optics.eye import Eye
from vrr.optics.wavefront import Wavefront
from vrr.pointspread.api import psf_rgb
from vrr.threads import Workers, thread_count

__all__ = ["psf_rgb_planes"]



def psf_rgb_planes(
    optics: Wavefront | Eye,
    defocus_dpt: Sequence[float] | npt.ArrayLike,
    *,
    threads: int | None = None,
    on_done: Callable[[float], None] | None = None,
    **options,
) -> list[npt.NDArray[np.float64]]:
    """:func:`psf_rgb` at each defocus of ``defocus_dpt``, computed in worker threads.

    Parameters
    ----------
    optics : Wavefront or Eye
        As :func:`psf_rgb`.
    defocus_dpt : sequence of float
        The planes' defocus, D (finite), in any order; repeated values are computed once.
    threads : int, optional
        Worker threads (>= 1; default :func:`vrr.threads.thread_count`, ``$VRR_THREADS`` or
        the cores up to 4). 1 computes the sets one after another in the calling thread.
    on_done : callable, optional
        Called in the calling thread with each distinct defocus as its set is done (for a
        progress bar).
    **options
        Any other keyword of :func:`psf_rgb` (``pitch_arcmin``, ``method``, ``tolerance``,
        ``cache``, …) except ``return_info``.

    Returns
    -------
    list of (3, n, n) float64
        One set per entry of ``defocus_dpt``, in its order: each exactly what
        ``psf_rgb(optics, defocus_dpt=d, **options)`` returns.

    Raises
    ------
    ValueError
        For a defocus that is not a finite number, ``threads`` < 1, or ``return_info``; and
        whatever :func:`psf_rgb` raises for the options.
    """
    if "return_info" in options:
        raise ValueError("psf_rgb_planes does not take return_info; call psf_rgb for one plane")
    workers = thread_count() if threads is None else integer(threads, "threads", minimum=1)
    planes = [_defocus(d, i) for i, d in enumerate(np.ravel(np.asarray(defocus_dpt,
                                                                       dtype=object)))]
    distinct = sorted(set(planes), key=abs, reverse=True)  # the largest blur first

    def one(defocus: float) -> npt.NDArray[np.float64]:
        return psf_rgb(optics, defocus_dpt=defocus, **options)

    done: dict[float, npt.NDArray[np.float64]] = {}
    if workers == 1 or len(distinct) < 2:
        for defocus in distinct:
            done[defocus] = one(defocus)
            if on_done is not None:
                on_done(defocus)
    else:
        # (on an error, or Ctrl-C, the sets not yet started are dropped, not computed)
        with Workers(min(workers, len(distinct))) as pool:
            futures = {pool.submit(one, defocus): defocus for defocus in distinct}
            for future in as_completed(futures):
                done[futures[future]] = future.result()
                if on_done is not None:
                    on_done(futures[future])
    # each entry its own array, as psf_rgb returns (a repeated plane is not an alias)
    given: set[float] = set()
    out = []
    for d in planes:
        out.append(done[d].copy() if d in given else done[d])
        given.add(d)
    return out


def _defocus(value, index: int) -> float:
    try:
        d = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"defocus_dpt[{index}] must be a number (D), got {value!r}") from None
    if not math.isfinite(d):
        raise ValueError(f"defocus_dpt[{index}] must be finite, got {value!r}")
    return d
