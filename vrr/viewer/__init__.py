"""``vrr view``: a local web page to refocus, change the eye and compare two eyes.

:mod:`~vrr.viewer.source` loads what is shown (an EXR, or a bundled scene rendered once and
cached), :mod:`~vrr.viewer.eyes` holds the eyes the page may pick (presets, the command line's
files, size-limited uploads read by vrr's checked reader), :mod:`~vrr.viewer.state` turns one
frozen request into an image (previews, cancellation of stale requests, progress),
:mod:`~vrr.viewer.encoding` makes PNG/WebP/EXR bytes, :mod:`~vrr.viewer.app` is the Starlette
app, :mod:`~vrr.viewer.server` runs it with uvicorn and :mod:`~vrr.viewer.browser` drives
headless Chromium for the browser tests, the latency bench and the README's screenshot
(:mod:`~vrr.viewer.screenshot`). Starlette and uvicorn are the
optional extra ``vrr[viewer]``; importing this package does not import them.
"""

from vrr.viewer.eyes import EyeRegistry
from vrr.viewer.source import Source, load_source
from vrr.viewer.state import Viewer, ViewRequest

__all__ = ["EyeRegistry", "Source", "Viewer", "ViewRequest", "load_source", "create_app",
           "serve_in_thread"]


def create_app(viewer: Viewer, **options):
    """The Starlette app of ``viewer`` (:func:`vrr.viewer.app.create_app`)."""
    from vrr.viewer.app import create_app as make

    return make(viewer, **options)


def serve_in_thread(app, host: str = "127.0.0.1", port: int = 0):
    """Run ``app`` in a thread (:func:`vrr.viewer.server.serve_in_thread`)."""
    from vrr.viewer.server import serve_in_thread as run

    return run(app, host, port)
