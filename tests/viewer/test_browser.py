"""The viewer in a real browser (headless Chromium driven by Playwright).

Each test acts as a user would (a click, a select, a file chooser, a drag) and checks what the
page shows against the optics of the test scene (tests/viewer/conftest.py): a focused object
has more gradient energy than the same object blurred by defocus.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.viewer.conftest import (
    FAR_BOX,
    HEIGHT,
    NEAR_BOX,
    WIDTH,
    gradient_energy,
    shown_pixels,
)
from vrr.viewer.browser import wait_for_full

#: Gradient energy ratio taken as "sharper": defocus of 2 D over a 4 mm pupil blurs the 2-px
#: texture over ~14 px, which removes nearly all of its gradient energy (a ratio of ~10 or more
#: is expected); 2 leaves room for the wall's small residual blur and the 8-bit encoding.
SHARPER = 2.0


def _request(tab) -> int:
    return tab.evaluate("window.vrr.state.request")


def _click_pixel(tab, x: float, y: float) -> None:
    box = tab.locator("#view").bounding_box()
    tab.mouse.click(box["x"] + (x + 0.5) * box["width"] / WIDTH,
                    box["y"] + (y + 0.5) * box["height"] / HEIGHT)


def test_page_loads_and_shows_an_image(page):
    pixels = shown_pixels(page)
    assert pixels.shape == (HEIGHT, WIDTH, 3)
    assert pixels.std() > 10  # the textured scene, not a blank
    assert "shown: full 128x96" in page.locator("#status").inner_text()
    assert "scene.exr" in page.locator("#source").inner_text()


def test_click_on_the_near_object_makes_it_sharper(page):
    before = gradient_energy(shown_pixels(page), NEAR_BOX)  # focused at infinity at start
    rows, cols = NEAR_BOX
    start = _request(page)
    _click_pixel(page, (cols.start + cols.stop) / 2, (rows.start + rows.stop) / 2)
    wait_for_full(page, start + 1)
    after = gradient_energy(shown_pixels(page), NEAR_BOX)
    assert after > SHARPER * before, (before, after)
    assert "0.5 m" in page.locator("#focus").inner_text()
    # the wall, now 1.75 D out of focus, lost sharpness
    assert gradient_energy(shown_pixels(page), FAR_BOX) < after


def test_changing_the_eye_changes_the_image(page):
    # focused at infinity: the emmetrope sees the far wall sharply, a 2 D myope cannot
    sharp = gradient_energy(shown_pixels(page), FAR_BOX)
    start = _request(page)
    page.select_option("#eyeA .eye-select", "preset:myope-2d")
    wait_for_full(page, start + 1)
    blurred = gradient_energy(shown_pixels(page), FAR_BOX)
    assert sharp > SHARPER * blurred, (sharp, blurred)
    assert "myope-2d" in page.locator("#status").inner_text()


def test_the_divider_shows_two_eyes(page):
    start = _request(page)
    page.check("#compare")
    wait_for_full(page, start + 1, "A")
    wait_for_full(page, start + 1, "B")
    a, b = shown_pixels(page, "A"), shown_pixels(page, "B")
    # the two eyes differ on the far wall (emmetrope sharp, myope blurred)
    assert gradient_energy(a, FAR_BOX) > SHARPER * gradient_energy(b, FAR_BOX)
    # drag the divider to a quarter of the width
    view = page.locator("#view").bounding_box()
    handle = page.locator("#divider").bounding_box()
    page.mouse.move(handle["x"] + handle["width"] / 2, handle["y"] + handle["height"] / 2)
    page.mouse.down()
    page.mouse.move(view["x"] + 0.25 * view["width"], view["y"] + view["height"] / 2, steps=5)
    page.mouse.up()
    assert page.evaluate("window.vrr.state.divider") == pytest.approx(0.25, abs=0.02)
    shot = _screenshot(page)  # (H * zoom, W * zoom, 3) of #view
    zoom = page.evaluate("document.getElementById('imgA').clientWidth") // WIDTH
    centres = np.arange(WIDTH) * zoom + zoom // 2
    rows = np.arange(HEIGHT) * zoom + zoom // 2
    seen = shot[np.ix_(rows, centres)].astype(int)
    left, right = slice(0, WIDTH // 4 - 2), slice(WIDTH // 4 + 2, WIDTH)
    labels = slice(12, HEIGHT)  # below the eye labels drawn over the top rows
    assert np.abs(seen[labels, left] - a[labels, left]).max() <= 3
    diff = np.abs(seen[labels, right] - b[labels, right]).max(axis=-1)
    assert diff.max() <= 3, (np.argwhere(diff > 3)[:10], diff.shape, (diff > 3).sum())


def _screenshot(page) -> np.ndarray:
    import io

    from PIL import Image

    data = page.locator("#view").screenshot(animations="disabled")
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))


def test_an_invalid_eye_file_shows_a_message_and_the_server_keeps_running(page, server):
    bad = b'[wavefront]\npupil_diameter_mm = -6\n'
    page.set_input_files("#eyeA .eye-file", files=[
        {"name": "broken.toml", "mimeType": "application/toml", "buffer": bad}])
    message = page.locator("#message")
    message.wait_for(state="visible")
    text = message.inner_text()
    assert "broken.toml" in text and "wavefront.pupil_diameter_mm" in text
    assert server.alive()
    # the page still works: a click refocuses and shows a new frame
    start = _request(page)
    _click_pixel(page, 100, 50)
    wait_for_full(page, start + 1)
    assert "4 m" in page.locator("#focus").inner_text()
