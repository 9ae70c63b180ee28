"""Many planes' PSF sets over worker threads (``vrr.pointspread.psf_rgb_planes``).

The threads only change where a set is computed, so each set must be exactly what ``psf_rgb``
returns for its plane, in the order asked, whatever the threads finish first.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import vrr
from vrr.pointspread import clear_cache, psf_rgb, psf_rgb_planes

#: Planes of different blur (their sets finish in another order than asked), one repeated.
DEFOCUS_DPT = [0.0, 2.5, -0.75, 6.0, 2.5, 1.25]


@pytest.fixture(scope="module")
def eye():
    return vrr.load_eye("emmetrope", pupil_diameter_mm=3.0)


def test_each_set_is_psf_rgb_of_its_plane_to_the_bit(eye):
    clear_cache()
    together = psf_rgb_planes(eye, DEFOCUS_DPT, threads=2, cache=False)
    assert len(together) == len(DEFOCUS_DPT)
    for d, got in zip(DEFOCUS_DPT, together, strict=True):
        np.testing.assert_array_equal(got, psf_rgb(eye, defocus_dpt=d, cache=False))
    # a repeated plane is computed once but returned as its own array
    assert together[1] is not together[4]
    together[1][...] = 0.0
    assert together[4].sum() == pytest.approx(3.0)


def test_one_thread_and_progress_calls(eye):
    seen = []
    sets = psf_rgb_planes(eye, [1.0, 0.0, 1.0], threads=1, cache=False, on_done=seen.append)
    assert sorted(seen) == [0.0, 1.0]  # each distinct plane once
    np.testing.assert_array_equal(sets[0], sets[2])


@pytest.mark.parametrize(
    ("defocus", "options", "match"),
    [
        ([0.0, float("nan")], {}, r"defocus_dpt\[1\] must be finite"),
        (["near"], {}, r"defocus_dpt\[0\] must be a number"),
        ([0.0], {"threads": 0}, "threads"),
        ([0.0], {"return_info": True}, "return_info"),
    ],
)
def test_bad_input_is_named(eye, defocus, options, match):
    with pytest.raises(ValueError, match=match):
        psf_rgb_planes(eye, defocus, cache=False, **options)


def test_an_error_stops_the_planes_not_yet_started(eye, monkeypatch):
    import vrr.pointspread.sets as sets

    started = []

    def failing(optics, *, defocus_dpt, **options):
        started.append(defocus_dpt)
        if defocus_dpt == 9.0:
            raise ValueError("plane 9 D failed")
        time.sleep(0.05)  # the others take a while, as real sets do
        return np.zeros((3, 1, 1))

    monkeypatch.setattr(sets, "psf_rgb", failing)
    with pytest.raises(ValueError, match="plane 9 D failed"):
        psf_rgb_planes(eye, [0.25 * k for k in range(37)], threads=2)
    # the largest blur is asked first; it fails at once, and the other 36 (1.8 s of work for
    # two threads) are dropped: only those already running when it failed have started
    assert started[0] == 9.0
    assert len(started) <= 6, started
