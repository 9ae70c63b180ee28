"""Fixtures of the viewer's tests: a small synthetic scene, a running server, a browser.

The scene (:data:`WIDTH` x :data:`HEIGHT`, :data:`PITCH_ARCMIN` per pixel) is a textured wall
at :data:`FAR_M` with a textured square at :data:`NEAR_M` on its left: focused at infinity an
aberration-free 4 mm eye blurs the square over ``pupil x vergence = 4 mm x 2 D = 8 mrad``
(27.5′, about 14 px) and the wall over 1/4 as much, so either is clearly sharper when focused on.

The browser is Debian's Chromium (``/usr/bin/chromium``, installed by ``make chromium``) driven
by Playwright for Python, with a new empty profile; Playwright's own browsers are never
downloaded. Where Chromium is missing the browser tests are skipped with the reason, except
under CI (``$CI`` set), where they fail.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from vrr.viewer.browser import wait_for_full

WIDTH, HEIGHT = 128, 96
PITCH_ARCMIN = 2.0
NEAR_M, FAR_M = 0.5, 4.0
#: The near square: rows and columns of the frame.
NEAR_BOX = (slice(24, 72), slice(12, 60))
#: A patch of the wall away from the square (beyond the square's blur).
FAR_BOX = (slice(20, 76), slice(80, 120))


def scene_arrays() -> tuple[np.ndarray, np.ndarray]:
    """Colour and depth of the test scene (seeded random textures of 2-px blocks)."""
    rng = np.random.default_rng(20261222)

    def texture(h: int, w: int) -> np.ndarray:
        coarse = rng.random((h // 2 + 1, w // 2 + 1, 3))
        return np.kron(coarse, np.ones((2, 2, 1)))[:h, :w].astype(np.float32) * 0.8 + 0.1

    rgb = texture(HEIGHT, WIDTH)
    depth = np.full((HEIGHT, WIDTH), FAR_M, dtype=np.float32)
    rows, cols = NEAR_BOX
    rgb[rows, cols] = texture(rows.stop - rows.start, cols.stop - cols.start)
    depth[rows, cols] = NEAR_M
    return rgb, depth


@pytest.fixture(scope="session")
def scene_exr(tmp_path_factory) -> Path:
    import vrr

    rgb, depth = scene_arrays()
    path = tmp_path_factory.mktemp("viewer") / "scene.exr"
    vrr.write_exr(path, rgb, depth, attributes={"vrr.pitch_arcmin": repr(PITCH_ARCMIN)})
    return path


@pytest.fixture(scope="module")
def viewer(scene_exr):
    from vrr.viewer import EyeRegistry, Viewer, load_source

    eyes = EyeRegistry(["emmetrope"])
    yield Viewer(load_source(str(scene_exr)), eyes)
    eyes.close()


@pytest.fixture(scope="module")
def server(viewer):
    from vrr.viewer import create_app, serve_in_thread

    running = serve_in_thread(create_app(viewer))
    yield running
    running.stop()


@pytest.fixture(scope="module")
def browser_context(tmp_path_factory):
    from playwright import sync_api

    from vrr.viewer.browser import chromium_path, launch_chromium

    if chromium_path() is None:
        reason = ("Chromium not found at /usr/bin/chromium (install it with 'make chromium', "
                  "i.e. apt-get install chromium, or set VRR_CHROMIUM)")
        if os.environ.get("CI"):
            pytest.fail(reason + "; CI must run the browser tests")
        pytest.skip(reason)
    with sync_api.sync_playwright() as playwright:
        context = launch_chromium(playwright, tmp_path_factory.mktemp("chromium-profile"))
        yield context
        context.close()


@pytest.fixture
def page(browser_context, server):
    """A new tab on the viewer, once it shows its first full frame."""
    tab = browser_context.new_page()
    tab.goto(server.url)
    wait_for_full(tab, 1)
    yield tab
    tab.close()


def shown_pixels(tab, slot: str = "A") -> np.ndarray:
    """The pixels (H, W, 3) uint8 of the image element ``img{slot}`` as decoded by the page."""
    flat = tab.evaluate(
        """(id) => { const img = document.getElementById(id);
                     const c = document.createElement("canvas");
                     c.width = img.naturalWidth; c.height = img.naturalHeight;
                     const g = c.getContext("2d"); g.drawImage(img, 0, 0);
                     return [c.width, c.height,
                             Array.from(g.getImageData(0, 0, c.width, c.height).data)]; }""",
        f"img{slot}")
    width, height, data = flat
    return np.asarray(data, dtype=np.uint8).reshape(height, width, 4)[..., :3]


def gradient_energy(pixels: np.ndarray, box) -> float:
    """Mean squared finite difference (both axes) of the grey level inside ``box``."""
    grey = np.asarray(pixels, dtype=np.float64).mean(axis=-1)[box]
    return float(np.mean(np.diff(grey, axis=0) ** 2) + np.mean(np.diff(grey, axis=1) ** 2))
