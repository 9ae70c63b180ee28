"""Running the viewer's app with uvicorn: blocking (the CLI) or in a thread (tests, bench).

uvicorn binds the socket; with ``port=0`` the system picks a free port, which
:class:`RunningServer` reads back from the bound socket.
"""

from __future__ import annotations

import threading
import time

__all__ = ["RunningServer", "serve_in_thread", "serve"]


class RunningServer:
    """A uvicorn server in a daemon thread; ``url`` once started, ``stop()`` to end it."""

    def __init__(self, app, host: str = "127.0.0.1", port: int = 0) -> None:
        import uvicorn

        config = uvicorn.Config(app, host=host, port=port, log_level="warning",
                                access_log=False, lifespan="off")
        self._server = uvicorn.Server(config)
        self._thread = threading.Thread(target=self._server.run, name="vrr-view", daemon=True)
        self.host = host

    def start(self, timeout_s: float = 20.0) -> RunningServer:
        self._thread.start()
        deadline = time.monotonic() + timeout_s
        while not self._server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                raise RuntimeError("the viewer's server did not start")
            time.sleep(0.02)
        return self

    @property
    def port(self) -> int:
        sockets = [s for server in self._server.servers for s in server.sockets]
        return int(sockets[0].getsockname()[1])

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}/"

    def alive(self) -> bool:
        return self._thread.is_alive()

    def stop(self) -> None:
        self._server.should_exit = True
        self._thread.join(timeout=10)

    def __enter__(self) -> RunningServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def serve_in_thread(app, host: str = "127.0.0.1", port: int = 0) -> RunningServer:
    """Start ``app`` on ``host:port`` (0: any free port) in a thread; returns once it listens."""
    return RunningServer(app, host, port).start()


def serve(app, host: str, port: int, *, open_browser: bool = True, say=print) -> None:
    """Serve ``app`` until interrupted (Ctrl+C), opening the page in a browser if asked."""
    import webbrowser

    server = serve_in_thread(app, host, port)
    shown = "127.0.0.1" if host in ("0.0.0.0", "::") else host
    url = f"http://{shown}:{server.port}/"
    say(f"vrr view: serving {url} (Ctrl+C to stop)")
    if open_browser and not webbrowser.open(url):
        say("vrr view: no browser found to open; open the address above")
    try:
        while server.alive():
            time.sleep(0.5)
    finally:
        server.stop()
