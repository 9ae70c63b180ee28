"""The README's screenshot of ``vrr view``: ``python -m vrr.viewer.screenshot [OUT.png]``.

The road (rendered once at 512x384, cached), eye A ``typical-6mm`` beside eye B ``myope-2d``
with the divider right of the centre, focused by a click on the 20/80 sign (0.9 m), the PSF inset at
the cursor over the far road; taken in headless Chromium (:mod:`vrr.viewer.browser`).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

__all__ = ["take_screenshot"]

DEFAULT_OUT = Path("assets/viewer.png")


def take_screenshot(out: str | Path = DEFAULT_OUT, *, scene: str = "road",
                    eyes: tuple[str, str] = ("typical-6mm", "myope-2d")) -> Path:
    """Serve ``scene`` with two eyes, click on its 20/80 target, and save the page as ``out``."""
    from playwright.sync_api import sync_playwright

    from vrr.io.atomic import atomic_path
    from vrr.viewer import EyeRegistry, Viewer, create_app, load_source, serve_in_thread
    from vrr.viewer.browser import launch_chromium, wait_for_full

    source = load_source(scene, say=lambda text: print(text, file=sys.stderr))
    x, y = _on_sign(source.depth_m, source.targets.get("20/80", 0.9))
    hover = _on_sign(source.depth_m, source.targets.get("20/20", 3.6))
    registry = EyeRegistry(list(eyes))
    try:
        server = serve_in_thread(create_app(Viewer(source, registry)))
        try:
            with sync_playwright() as playwright, \
                    tempfile.TemporaryDirectory(prefix="vrr-shot-") as profile:
                context = launch_chromium(playwright, profile, width=1120, height=720)
                tab = context.new_page()
                tab.goto(server.url)
                wait_for_full(tab, 1, "A", timeout_ms=600_000)
                wait_for_full(tab, 1, "B", timeout_ms=600_000)
                # the divider right of the 20/80 sign: A's focused sign and B's near signs
                tab.evaluate("window.vrr.state.divider = 0.62; applyDivider()")
                box = tab.locator("#view").bounding_box()
                scale = box["width"] / source.width
                tab.mouse.click(box["x"] + (x + 0.5) * scale, box["y"] + (y + 0.5) * scale)
                wait_for_full(tab, 2, "A", timeout_ms=600_000)
                wait_for_full(tab, 2, "B", timeout_ms=600_000)
                # the cursor over the far road: the PSF inset shows its blur
                tab.mouse.move(box["x"] + (hover[0] + 0.5) * scale,
                               box["y"] + (hover[1] + 0.5) * scale)
                tab.wait_for_function("document.getElementById('psf').src.startsWith('blob:')")
                tab.wait_for_timeout(500)
                out = Path(out)
                out.parent.mkdir(parents=True, exist_ok=True)
                with atomic_path(out, (".png",)) as temp:
                    tab.screenshot(path=str(temp), full_page=True)
                context.close()
        finally:
            server.stop()
    finally:
        registry.close()
    return out


def _on_sign(depth_m, distance_m: float) -> tuple[int, int]:
    """A pixel ``(x, y)`` of the sign at ``distance_m``: at that depth, and so are the pixels
    four rows above and below (a sign faces the eye; the road's depth changes with the row)."""
    import numpy as np

    d = np.asarray(depth_m, dtype=np.float64)
    near = np.abs(d - distance_m) < 0.01 * distance_m
    upright = near & np.roll(near, 4, axis=0) & np.roll(near, -4, axis=0)
    ys, xs = np.nonzero(upright if upright.any() else near)
    k = len(ys) // 2
    return int(xs[k]), int(ys[k])


if __name__ == "__main__":
    print(f"wrote {take_screenshot(sys.argv[1] if len(sys.argv) > 1 else DEFAULT_OUT)}")
