"""Headless Chromium for the viewer's browser tests and latency bench (Playwright, system browser).

Debian's Chromium (``/usr/bin/chromium``; ``$VRR_CHROMIUM`` to point elsewhere) is driven by
Playwright for Python with a new, empty profile and no background traffic; Playwright's own
browser downloads are never used (no ``playwright install``).
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

__all__ = ["BROWSER_ARGS", "chromium_path", "launch_chromium", "wait_for_full"]

#: Chromium's flags: headless, no sandbox (root in CI), no GPU, nothing fetched in the background.
BROWSER_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--no-first-run"]


def chromium_path() -> str | None:
    """The Chromium executable (``$VRR_CHROMIUM``, else ``/usr/bin/chromium``), or None."""
    wanted = os.environ.get("VRR_CHROMIUM", "/usr/bin/chromium")
    found = shutil.which(wanted)
    return found or (wanted if Path(wanted).is_file() else None)


def launch_chromium(playwright, profile_dir: str | os.PathLike[str], *,
                    width: int = 1280, height: int = 900):
    """A browser context of the system Chromium on the empty folder ``profile_dir``.

    Raises
    ------
    FileNotFoundError
        If Chromium is not installed (``make chromium`` installs Debian's).
    """
    executable = chromium_path()
    if executable is None:
        raise FileNotFoundError("Chromium not found at /usr/bin/chromium (install it with "
                                "'make chromium', i.e. apt-get install chromium, or set "
                                "VRR_CHROMIUM)")
    return playwright.chromium.launch_persistent_context(
        str(profile_dir), executable_path=executable, headless=True, args=BROWSER_ARGS,
        viewport={"width": width, "height": height}, device_scale_factor=1,
        accept_downloads=True)


def wait_for_full(tab, request: int, slot: str = "A", timeout_ms: int = 60_000) -> None:
    """Wait until the page's image ``slot`` shows the full frame of request ``request`` or later.

    The page sets ``data-quality`` and ``data-request`` on ``img{slot}`` once an image is
    decoded (``static/viewer.js``).
    """
    tab.wait_for_function(
        """([id, n]) => { const img = document.getElementById(id);
                          return img.dataset.quality === "full" &&
                                 Number(img.dataset.request) >= n; }""",
        arg=[f"img{slot}", request], timeout=timeout_ms)
