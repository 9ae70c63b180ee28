"""How many threads vrr's own parallel work may use: one setting for all of vrr.

vrr runs independent pieces of one job side by side in threads: the PSF sets of a
simulation's planes (:func:`vrr.pointspread.psf_rgb_planes`), the layers of its domain and the
blur of the next planes while one is composited (:mod:`vrr.layered.compositing`). numpy and the
FFTs release the GIL, so on a 2-core machine this nearly halves a frame. The count is
:func:`thread_count`: the environment variable :data:`ENV_THREADS` (``VRR_THREADS=1`` runs
everything in the calling thread), else the machine's cores, at most :data:`MAX_DEFAULT_THREADS`.

Where processes already fill the cores (``vrr sweep``'s embedded cluster sets ``VRR_THREADS=1``
in its workers; do the same for ``dask worker`` processes) more threads would only contend.
"""

from __future__ import annotations

import os
from concurrent.futures import Future, ThreadPoolExecutor

__all__ = ["ENV_THREADS", "MAX_DEFAULT_THREADS", "MIN_THREADED_PIXELS", "thread_count",
           "frame_threads", "Workers"]

#: Environment variable giving the number of threads (an integer >= 1).
ENV_THREADS = "VRR_THREADS"
#: The default's cap: measured only on 2 cores, and each thread's FFTs use every core as well.
MAX_DEFAULT_THREADS = 4
#: A frame whose padded domain (the frame and the blur's margin) is smaller than this many
#: pixels runs its own work in one thread: the pools and hand-offs then cost about what they
#: gain. The road cropped about its centre, warm, on 2 cores, one thread against two: domain
#: 55 k px (96x128 frame) 44 against 52 ms, 126 k px (192x256) 123 against 127 ms, 503 k px
#: (384x512) 447 against 361 ms, 1.4 M px (784x1040) 937 against 796 ms.
MIN_THREADED_PIXELS = 1 << 18


def thread_count() -> int:
    """``$VRR_THREADS``, else the machine's CPU count capped at :data:`MAX_DEFAULT_THREADS`.

    Raises
    ------
    ValueError
        If ``VRR_THREADS`` is set but is not an integer >= 1.
    """
    text = os.environ.get(ENV_THREADS, "").strip()
    if not text:
        return max(1, min(MAX_DEFAULT_THREADS, os.cpu_count() or 1))
    try:
        count = int(text)
    except ValueError:
        count = 0
    if count < 1:
        raise ValueError(f"{ENV_THREADS} must be an integer >= 1, got {text!r}")
    return count


def frame_threads(pixels: int, useful: int) -> int:
    """Threads for one frame's work over ``pixels`` pixels that can use at most ``useful``:
    :func:`thread_count` capped at ``useful``, or 1 below :data:`MIN_THREADED_PIXELS`."""
    if pixels < MIN_THREADED_PIXELS:
        return 1
    return max(1, min(useful, thread_count()))


class Workers:
    """A pool of ``count`` worker threads, or (``count`` < 2) the calling thread itself, whose
    ``submit`` then runs the call at once and returns its finished future. Leaving the block
    drops what has not started (on an error, nothing more is computed) and waits for the rest.
    """

    def __init__(self, count: int) -> None:
        self._pool = ThreadPoolExecutor(max_workers=count) if count >= 2 else None

    def __enter__(self) -> Workers:
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)

    def submit(self, function, *args, **kwargs) -> Future:
        if self._pool is not None:
            return self._pool.submit(function, *args, **kwargs)
        done: Future = Future()
        try:
            done.set_result(function(*args, **kwargs))
        except BaseException as error:  # delivered by result(), as from a worker
            done.set_exception(error)
        return done
