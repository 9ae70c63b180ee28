"""vrr's own threads (``vrr.threads``): the setting, and that threads never change a result.

The layered engine blurs planes ahead in worker threads and the PSF engine computes the planes'
sets side by side; with ``VRR_THREADS=1`` all of it runs in the calling thread. The frames and
the PSFs must be the same to the bit either way: the threads only decide where each piece runs.
"""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from vrr import threads
from vrr.pointspread import psf_rgb_planes
from vrr.threads import ENV_THREADS, MAX_DEFAULT_THREADS, thread_count


def test_default_and_environment(monkeypatch):
    monkeypatch.delenv(ENV_THREADS, raising=False)
    assert 1 <= thread_count() <= MAX_DEFAULT_THREADS
    monkeypatch.setenv(ENV_THREADS, "3")
    assert thread_count() == 3


@pytest.mark.parametrize("text", ["0", "-2", "two", "1.5"])
def test_bad_setting_names_the_variable(monkeypatch, text):
    monkeypatch.setenv(ENV_THREADS, text)
    with pytest.raises(ValueError, match=ENV_THREADS):
        thread_count()


@pytest.fixture(scope="module")
def card_over_wall():
    """A textured card at 0.5 m over a textured wall at 2 m, with the wall behind the card."""
    rng = np.random.default_rng(7)
    h, w = 48, 64
    wall = rng.random((h, w, 3)).astype(np.float32)
    card = rng.random((h, w, 3)).astype(np.float32)
    on_card = np.zeros((h, w), dtype=bool)
    on_card[8:40, 10:36] = True
    front = np.where(on_card[..., None], card, wall)
    depth = np.where(on_card, 0.5, 2.0).astype(np.float32)
    behind = [(wall, np.where(on_card, 2.0, np.inf).astype(np.float32))]
    return front, depth, behind


def test_one_thread_gives_the_same_frame_and_psfs(monkeypatch, card_over_wall):
    front, depth, behind = card_over_wall
    eye = vrr.load_eye("emmetrope", pupil_diameter_mm=3.0)

    def run():
        frame = vrr.simulate(front, depth, eye, focus_distance_m=2.0, behind=behind,
                             progress=False)
        sets = psf_rgb_planes(eye, [0.0, 1.5, 0.5], cache=False)
        return frame, sets

    # a frame this small composites in one thread by default: lift the threshold so the
    # planes really are blurred ahead in workers
    monkeypatch.setattr(threads, "MIN_THREADED_PIXELS", 0)
    monkeypatch.setenv(ENV_THREADS, "2")
    threaded = run()
    monkeypatch.setenv(ENV_THREADS, "1")
    alone = run()
    np.testing.assert_array_equal(threaded[0], alone[0])
    for a, b in zip(threaded[1], alone[1], strict=True):
        np.testing.assert_array_equal(a, b)
    # the card's blur reaches the wall: the frame is not just the input
    assert np.abs(threaded[0] - front).max() > 0.05


def test_small_frames_composite_in_one_thread(monkeypatch):
    from vrr.threads import MIN_THREADED_PIXELS, frame_threads

    monkeypatch.setenv(ENV_THREADS, "4")
    assert frame_threads(MIN_THREADED_PIXELS - 1, 2) == 1
    assert frame_threads(MIN_THREADED_PIXELS, 2) == 2
    assert frame_threads(MIN_THREADED_PIXELS, 8) == 4
    monkeypatch.setenv(ENV_THREADS, "1")
    assert frame_threads(10 * MIN_THREADED_PIXELS, 2) == 1


@pytest.mark.parametrize("count", [1, 2])
def test_workers_run_calls_and_deliver_errors(count):
    from vrr.threads import Workers

    def fail():
        raise ValueError("no")

    with Workers(count) as workers:
        assert workers.submit(pow, 2, 10).result() == 1024
        with pytest.raises(ValueError, match="no"):
            workers.submit(fail).result()
