"""``vrr view SCENE|EXR [--eye NAME|FILE] [--compare NAME|FILE] [--port P] [--host H]``."""

from __future__ import annotations

import argparse
import sys

from vrr.cli import options

__all__ = ["add_parser", "run"]

DEFAULT_EYE = "typical-6mm"
LOCAL_HOST = "127.0.0.1"


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be WIDTHxHEIGHT in pixels, got {text!r}") from None
    if width < 16 or height < 16:
        raise argparse.ArgumentTypeError(f"must be at least 16x16, got {text!r}")
    return width, height


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = options.add_command(
        subparsers, "view",
        help="an interactive page: click to refocus, change the eye, compare two eyes",
        description=(
            "Serve a local web page showing what an eye sees of a colour + depth EXR or a "
            "bundled scene (road, cubes, chart; rendered once at --size and kept in vrr's "
            "cache). Click on the image to focus at that point's depth; pick an eye preset or "
            "upload an eye file, move the pupil, choose the chromatic and compositing modes, "
            "and compare with a second eye with a draggable divider. Each change shows a "
            "quarter-resolution preview first, then the full frame.\n\n"
            "The server listens on 127.0.0.1 only, unless --host is given. It needs the "
            "optional extra: pip install 'vrr[viewer]'."
        ),
        examples=(
            "vrr view road",
            "vrr view road --eye myope-2d --compare typical-6mm",
            "vrr view scene.exr --eye my_eye.toml --port 8800 --no-browser",
        ),
        func=run,
    )
    parser.add_argument("input", metavar="SCENE|EXR",
                        help="a bundled scene name (road, cubes, chart) or an EXR with colour, "
                             "depth and vrr.pitch_arcmin (vrr render's)")
    options.add_eye(parser, help=f"{options.EYE_HELP} (default {DEFAULT_EYE})")
    parser.set_defaults(eye=DEFAULT_EYE)
    parser.add_argument("--compare", default=None, metavar="NAME|FILE",
                        help="a second eye shown beside the first, with a divider")
    parser.add_argument("--port", type=int, default=8765, metavar="P",
                        help="port to listen on (default 8765; 0 picks a free one)")
    parser.add_argument("--host", default=None, metavar="H",
                        help="address to listen on (default 127.0.0.1: this machine only); "
                             "another address lets other machines see the page and upload "
                             "eye files")
    parser.add_argument("--size", type=_size, default=(512, 384), metavar="WxH",
                        help="frame size a bundled scene is rendered at (default 512x384)")
    parser.add_argument("--no-browser", action="store_true",
                        help="do not open a browser (print the address only)")


def run(args: argparse.Namespace) -> int:
    """Run ``vrr view`` until Ctrl+C."""
    with options.warnings_as_lines(getattr(args, "command_parser", None)):
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    if not 0 <= args.port <= 65535:
        raise ValueError(f"--port must be in 0-65535, got {args.port!r}")
    try:
        import starlette  # noqa: F401
        import uvicorn  # noqa: F401
    except ImportError:
        raise ValueError("vrr view needs Starlette and uvicorn: pip install 'vrr[viewer]'") \
            from None
    from vrr.viewer import EyeRegistry, Viewer, create_app, load_source
    from vrr.viewer.server import serve

    def say(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    # everything that can be refused is refused before the server starts
    eyes = EyeRegistry([args.eye] + ([args.compare] if args.compare else []))
    try:
        width, height = args.size
        source = load_source(args.input, width=width, height=height, say=say)
        host = LOCAL_HOST if args.host is None else args.host
        allowed = None
        if args.host is not None and args.host not in (LOCAL_HOST, "localhost", "::1"):
            say(f"vrr: warning: --host {args.host}: the page is reachable from other machines "
                f"on this network, with no login; anyone who can reach it can view the image "
                f"and upload eye files")
            allowed = ["*"]
        viewer = Viewer(source, eyes, chromatic=args.chromatic_mode)
        say(f"vrr view: {source.label}, {source.pitch_arcmin:g}′ per pixel; eye {args.eye}"
            + (f", compared with {args.compare}" if args.compare else ""))
        serve(create_app(viewer, allowed_hosts=allowed), host, args.port,
              open_browser=not args.no_browser, say=say)
    except KeyboardInterrupt:
        say("vrr view: stopped")
    finally:
        eyes.close()
    return 0
