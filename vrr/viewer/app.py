"""The viewer's web app: Starlette routes over a :class:`vrr.viewer.state.Viewer`.

Starlette (an ASGI toolkit) and uvicorn (its server) do all of HTTP; this module only maps
routes to the viewer's work. The page (``static/``) asks for:

``GET /api/info``
    the source, its size and targets, the eyes, the modes, the command line's eyes.
``GET /api/image``
    one image (``quality=preview|full``, ``format=png|webp``) of a :class:`ViewRequest`, for
    ``client`` (one per tab), ``slot`` (``a``: the eye, ``b``: the compared one) and request
    number ``request``; 409 when a newer request of the same channel overtook it.
``GET /api/depth``
    the frame's z-depth, m, as little-endian float32 rows (a click focuses at once).
``GET /api/focus``, ``GET /api/psf``
    what focusing at pixel ``x, y`` does, and the PSF inset at that pixel's depth.
``GET /api/progress``
    what each image of a client is computing.
``POST /api/eye``
    an eye file (the request body, ``filename`` in the query), size-limited and read by vrr's
    checked reader.
``GET /api/download``
    the full frame as PNG or EXR, as an attachment.

Files served: the page's own assets (Starlette's ``StaticFiles``, which refuses paths outside its
folder) and nothing else; eyes are named by key (:mod:`vrr.viewer.eyes`). A request's errors
are JSON ``{"error": "..."}`` with status 400 (bad value), 404 (unknown eye or route) or 413
(upload too large); the server keeps running.
"""

from __future__ import annotations

import json
import time
from importlib import resources

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from vrr.optics.eye import CHROMATIC_MODES
from vrr.viewer.encoding import FORMATS, display_pixels, exr_bytes, image_bytes, psf_pixels
from vrr.viewer.eyes import MAX_UPLOAD_BYTES, UnknownEyeError
from vrr.viewer.state import Cancelled, Viewer, ViewRequest, focus_report

__all__ = ["create_app", "static_dir"]

LOCAL_HOSTS = ["127.0.0.1", "localhost", "[::1]", "::1"]


def static_dir():
    """The page's assets inside the package (``vrr/viewer/static``)."""
    return resources.files("vrr.viewer") / "static"


def create_app(viewer: Viewer, *, allowed_hosts: list[str] | None = None) -> Starlette:
    """The Starlette app of ``viewer``.

    ``allowed_hosts``: the ``Host`` headers answered (default the loopback names, which also
    shuts out DNS-rebinding pages); ``["*"]`` for a server reachable from other machines.
    """
    api = _Api(viewer)
    routes = [
        Route("/", api.index),
        Route("/api/info", _guarded(api.info)),
        Route("/api/image", _guarded(api.image)),
        Route("/api/depth", _guarded(api.depth)),
        Route("/api/focus", _guarded(api.focus)),
        Route("/api/psf", _guarded(api.psf)),
        Route("/api/progress", _guarded(api.progress)),
        Route("/api/eye", _guarded(api.upload), methods=["POST"]),
        Route("/api/download", _guarded(api.download)),
        Mount("/static", StaticFiles(directory=str(static_dir())), name="static"),
    ]
    hosts = LOCAL_HOSTS if allowed_hosts is None else allowed_hosts
    return Starlette(routes=routes, middleware=[Middleware(TrustedHostMiddleware,
                                                           allowed_hosts=hosts)],
                     exception_handlers={404: _not_found})


def _error(status: int, message: str) -> JSONResponse:
    return JSONResponse({"error": message}, status_code=status)


def _guarded(handler):
    """``handler`` with the viewer's errors as JSON: 404 unknown eye, 409 overtaken, 400 bad."""
    async def wrapped(request):
        try:
            return await handler(request)
        except UnknownEyeError as exc:
            return _error(404, str(exc))
        except Cancelled as exc:
            return _error(409, str(exc))
        except ValueError as exc:
            return _error(400, str(exc))
    return wrapped


async def _not_found(request, exc) -> JSONResponse:
    return _error(404, f"no such page {request.url.path[:80]!r}")


class _Api:
    """The routes' handlers over one viewer."""

    def __init__(self, viewer: Viewer) -> None:
        self.viewer = viewer

    async def index(self, request) -> FileResponse:
        return FileResponse(str(static_dir() / "index.html"), media_type="text/html")

    async def info(self, request) -> JSONResponse:
        viewer, source = self.viewer, self.viewer.source
        return JSONResponse(dict(
            label=source.label, note=source.note, width=source.width, height=source.height,
            pitch_arcmin=source.pitch_arcmin, targets=source.targets,
            preview_factor=source.preview()[0],
            eyes=[vars(choice) for choice in viewer.eyes.choices()],
            started=viewer.eyes.started_keys, chromatic=list(CHROMATIC_MODES),
            chromatic_start=viewer.chromatic or "",
            compositing=["occlusion", "sum"], max_upload_bytes=MAX_UPLOAD_BYTES,
        ))

    async def image(self, request) -> Response:
        q, viewer = request.query_params, self.viewer
        view = ViewRequest.from_query(q)
        fmt = q.get("format", "png")
        if fmt not in FORMATS:
            raise ValueError(f"format must be one of {', '.join(FORMATS)}, got {fmt[:20]!r}")
        eye = viewer.eye_of(view)
        ticket = viewer.channels.begin(q.get("client", ""), q.get("slot", "a"),
                                       _request_number(q), viewer.describe(view, eye))
        exposure, tone = _exposure(q), q.get("tone", "clip")

        def work() -> tuple[bytes, float, float]:
            # one worker thread does it all: a thread hop costs on a loaded machine
            started = time.perf_counter()
            linear = viewer.image(view, ticket)
            seconds = time.perf_counter() - started
            pixels, clipped = display_pixels(linear, exposure_ev=exposure, tone=tone)
            return image_bytes(pixels, fmt), seconds, clipped

        body, seconds, clipped = await run_in_threadpool(work)
        return Response(body, media_type=FORMATS[fmt], headers={
            "X-VRR-What": ticket.what.encode("ascii", "replace").decode(),
            "X-VRR-Seconds": f"{seconds:.3f}", "X-VRR-Clipped": f"{clipped:.4f}",
            "X-VRR-Request": str(ticket.number), "Cache-Control": "no-store",
        })

    async def depth(self, request) -> Response:
        # the frame's depth once, so that a click focuses without asking the server first
        source = self.viewer.source
        return Response(source.depth_m.astype("<f4").tobytes(),
                        media_type="application/octet-stream",
                        headers={"X-VRR-Width": str(source.width),
                                 "X-VRR-Height": str(source.height)})

    async def focus(self, request) -> JSONResponse:
        q = request.query_params
        eye = self.viewer.eye_of(ViewRequest.from_query(q))
        distance = self.viewer.source.depth_at(_int(q, "x"), _int(q, "y"))
        return JSONResponse(dict(focus_report(eye, distance), eye=eye.name))

    async def psf(self, request) -> Response:
        q = request.query_params
        kernel, facts = await run_in_threadpool(self.viewer.psf, ViewRequest.from_query(q),
                                                _int(q, "x"), _int(q, "y"))
        pixels, facts["binned"] = psf_pixels(kernel)
        return Response(image_bytes(pixels), media_type="image/png",
                        headers={"X-VRR-PSF": json.dumps(facts), "Cache-Control": "no-store"})

    async def progress(self, request) -> JSONResponse:
        return JSONResponse(self.viewer.channels.status(request.query_params.get("client", "")))

    async def upload(self, request) -> JSONResponse:
        declared = request.headers.get("content-length")
        if declared is not None and declared.isdigit() and int(declared) > MAX_UPLOAD_BYTES:
            return _error(413, f"eye file is {declared} bytes; at most {MAX_UPLOAD_BYTES} are "
                               f"accepted")
        data = bytearray()
        async for chunk in request.stream():
            data += chunk
            if len(data) > MAX_UPLOAD_BYTES:
                return _error(413, f"eye file is over {MAX_UPLOAD_BYTES} bytes; at most "
                                   f"{MAX_UPLOAD_BYTES} are accepted")
        choice = await run_in_threadpool(self.viewer.eyes.upload,
                                         request.query_params.get("filename", ""), bytes(data))
        return JSONResponse(vars(choice))

    async def download(self, request) -> Response:
        q, viewer = request.query_params, self.viewer
        fmt = q.get("format", "png")
        if fmt not in ("png", "exr"):
            raise ValueError(f"format must be png or exr, got {fmt[:20]!r}")
        view = ViewRequest.from_query(dict(q, quality="full"))
        eye = viewer.eye_of(view)
        ticket = viewer.channels.begin(q.get("client", ""), "download", _request_number(q),
                                       viewer.describe(view, eye))
        linear = await run_in_threadpool(viewer.image, view, ticket)
        name = f"vrr-{eye.name or 'eye'}-{_focus_name(view.focus_distance_m)}"
        if fmt == "exr":
            body = await run_in_threadpool(exr_bytes, linear, viewer.source.depth_m, {
                "vrr.source": viewer.source.label, "vrr.eye": eye.name,
                "vrr.focus_m": repr(view.focus_distance_m),
                "vrr.pitch_arcmin": repr(viewer.source.pitch_arcmin),
                "vrr.compositing": view.compositing,
                "vrr.depth": "input first-surface z-depth (m)"})
            media = "image/x-exr"
        else:
            pixels, _ = display_pixels(linear, exposure_ev=_exposure(q),
                                       tone=q.get("tone", "clip"))
            body, media = image_bytes(pixels, "png"), "image/png"
        return Response(body, media_type=media, headers={
            "Content-Disposition": f'attachment; filename="{name}.{fmt}"'})


def _int(query, name: str) -> int:
    text = query.get(name)
    try:
        return int(text)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a whole number of pixels, got {str(text)[:20]!r}") \
            from None


def _request_number(query) -> int:
    text = query.get("request", "0")
    return int(text) if text.isdigit() and len(text) < 16 else 0


def _exposure(query) -> float:
    text = query.get("exposure", "0") or "0"
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"exposure must be a number of stops, got {text[:20]!r}") from None


def _focus_name(distance_m: float) -> str:
    return "inf" if distance_m == float("inf") else f"{distance_m:.3g}m"


