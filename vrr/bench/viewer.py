"""``vrr bench viewer``: how long ``vrr view`` takes, measured in the browser, click to pixels.

The page is served as ``vrr view`` serves it (:mod:`vrr.viewer`) and driven by headless
Chromium (:mod:`vrr.viewer.browser`). Each measurement is a real mouse click on the image at a
pixel of a chosen depth; the page records, from the click event's time stamp to the moment the
new image is decoded (``img.decode()``), when the preview and then the full frame were shown
(``window.vrr.timings``), next to the seconds the server spent on each. So the times include
the focus query, HTTP, PNG encoding and decoding: what a user waits for.

For each eye: its first frame (cold: its PSFs computed), one warm-up pass over the click points,
then ``--repeats`` measured passes (warm: the PSF engine's caches hold them). Then a double click
(a second point 40 ms after the first): the first request must be cancelled (its full frame is
never shown) and the second still shown. Last, in the same process and run, ``vrr.simulate``
alone (the preview's and the full frame's, warm, median of 3): what the engine costs on the
machine at that moment, next to what the browser waited. Targets: preview within 150 ms, full
frame within 1 s. "First frame" is the eye's first in this process: its PSFs come from the
engine's disk cache when an earlier run left them there.

Results: a table on stdout, and ``viewer_latency.csv``, ``viewer_latency.md`` and
``viewer_latency.png`` under ``--out``, each saying the machine and its load average.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

DESCRIPTION = "vrr view's latency in a real browser: click to preview and to full frame"

PREVIEW_TARGET_MS = 150.0
FULL_TARGET_MS = 1000.0
#: Depths clicked on, m (the road's sign distances 20/20 .. 20/320 and the sky), each the pixel
#: nearest to it in vergence.
CLICK_DEPTHS_M = (3.6, 1.8, 0.9, 0.45, 0.23, math.inf)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scene", default="road",
                        help="bundled scene or EXR to view (default road, rendered at --size)")
    parser.add_argument("--size", default="512x384", help="frame of a bundled scene (512x384)")
    parser.add_argument("--eyes", default="typical-6mm,emmetrope,myope-2d",
                        help="comma-separated eye presets (default typical-6mm,emmetrope,"
                             "myope-2d)")
    parser.add_argument("--repeats", type=int, default=3, help="measured passes (default 3)")


def _click_points(source) -> list[tuple[str, int, int]]:
    """``(label, x, y)`` per click depth: the pixel nearest in vergence, in the frame's middle."""
    depth = source.depth_m.astype(np.float64)
    with np.errstate(divide="ignore"):
        vergence = np.where(np.isfinite(depth), 1.0 / depth, 0.0)
    h, w = vergence.shape
    inner = np.zeros_like(vergence, dtype=bool)
    inner[h // 8: h - h // 8, w // 8: w - w // 8] = True
    points = []
    for d in CLICK_DEPTHS_M:
        target = 0.0 if math.isinf(d) else 1.0 / d
        error = np.where(inner, np.abs(vergence - target), np.inf)
        y, x = np.unravel_index(int(np.argmin(error)), error.shape)
        if np.isfinite(error[y, x]) and error[y, x] < 0.1 * max(target, 0.25):
            shown = "sky" if math.isinf(depth[y, x]) else f"{depth[y, x]:.2f} m"
            points.append((shown, int(x), int(y)))
    return points


def _click(tab, source, x: int, y: int) -> None:
    box = tab.locator("#view").bounding_box()
    tab.mouse.click(box["x"] + (x + 0.5) * box["width"] / source.width,
                    box["y"] + (y + 0.5) * box["height"] / source.height)


def _timings(tab, request: int) -> dict[str, dict]:
    entries = tab.evaluate("(n) => window.vrr.timings.filter((t) => t.request === n && "
                           "t.slot === 'a')", request)
    return {entry["quality"]: entry for entry in entries}


def _measure(tab, source, eye: str, points, repeats: int) -> list[dict]:
    from vrr.viewer.browser import wait_for_full

    rows = []
    start = tab.evaluate("window.vrr.state.request")
    started = time.perf_counter()
    tab.select_option("#eyeA .eye-select", f"preset:{eye}")
    wait_for_full(tab, start + 1, timeout_ms=600_000)
    cold = _timings(tab, start + 1)
    rows.append(dict(eye=eye, click="first frame", kind="cold",
                     preview_ms=cold["preview"]["ms"], full_ms=cold["full"]["ms"],
                     server_preview_s=cold["preview"]["server_s"],
                     server_full_s=cold["full"]["server_s"]))
    print(f"  {eye}: first frame {cold['full']['ms'] / 1000:.1f} s "
          f"({time.perf_counter() - started:.1f} s with selecting)", flush=True)
    for rep in range(repeats + 1):
        for label, x, y in points:
            before = tab.evaluate("window.vrr.state.request")
            _click(tab, source, x, y)
            wait_for_full(tab, before + 1, timeout_ms=600_000)
            shown = _timings(tab, before + 1)
            if rep == 0:
                continue  # warm-up: this focus's planes computed once
            rows.append(dict(eye=eye, click=f"{label} ({x},{y})", kind="warm",
                             preview_ms=shown["preview"]["ms"], full_ms=shown["full"]["ms"],
                             preview_asked_ms=shown["preview"]["asked_ms"],
                             preview_received_ms=shown["preview"]["received_ms"],
                             server_preview_s=shown["preview"]["server_s"],
                             server_full_s=shown["full"]["server_s"]))
    # a double click: the first request is overtaken and must never show its full frame
    (_, x1, y1), (_, x2, y2) = points[0], points[-1]
    before = tab.evaluate("window.vrr.state.request")
    _click(tab, source, x1, y1)
    tab.wait_for_timeout(40)
    _click(tab, source, x2, y2)
    wait_for_full(tab, before + 2, timeout_ms=600_000)
    tab.wait_for_timeout(300)
    stale = _timings(tab, before + 1)
    second = _timings(tab, before + 2)
    rows.append(dict(eye=eye, click="double click (2nd)", kind="cancel",
                     preview_ms=second["preview"]["ms"], full_ms=second["full"]["ms"],
                     server_preview_s=second["preview"]["server_s"],
                     server_full_s=second["full"]["server_s"],
                     stale_full_shown="full" in stale))
    return rows


def _engine_alone(viewer, eye: str, focus_m: float, runs: int = 3) -> dict[str, float]:
    """Median seconds of the preview's and the full frame's ``vrr.simulate`` alone (warm), in
    this process: what the engine costs on this machine now, without server or browser."""
    import warnings

    import vrr
    from vrr.viewer.state import (
        FULL_STEP_DPT,
        PREVIEW_COMPOSITING,
        PREVIEW_STEP_DPT,
        ViewRequest,
    )

    source = viewer.source
    factor, small_rgb, small_depth = source.preview()
    eye_object = viewer.eye_of(ViewRequest(eye=f"preset:{eye}", focus_distance_m=focus_m))
    cases = {
        "preview": dict(rgb=small_rgb, depth_m=small_depth, pitch_arcmin=source.pitch_arcmin
                        * factor, step_dpt=PREVIEW_STEP_DPT, compositing=PREVIEW_COMPOSITING),
        "full": dict(rgb=source.rgb, depth_m=source.depth_m, pitch_arcmin=source.pitch_arcmin,
                     step_dpt=FULL_STEP_DPT, compositing="occlusion", behind=source.behind),
    }
    seconds = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the unmargined frame's border, said by the table
        for name, case in cases.items():
            times = []
            for _ in range(runs + 1):  # the first run makes sure the PSFs are warm
                started = time.perf_counter()
                vrr.simulate(eye=eye_object, focus_distance_m=focus_m, progress=False, **case)
                times.append(time.perf_counter() - started)
            seconds[name] = float(np.median(times[1:]))
    return seconds


def _machine() -> str:
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    return (f"{platform.node() or 'machine'}: {os.cpu_count()} CPU cores, {platform.machine()}, "
            f"load average {load} (1, 5, 15 min) at the end; VRR_THREADS="
            f"{os.environ.get('VRR_THREADS', 'unset')}")


def _summary(rows: list[dict]) -> list[str]:
    lines = []
    for eye in dict.fromkeys(r["eye"] for r in rows):
        warm = [r for r in rows if r["eye"] == eye and r["kind"] == "warm"]
        if not warm:
            continue
        preview = np.array([r["preview_ms"] for r in warm])
        full = np.array([r["full_ms"] for r in warm])
        lines.append(
            f"{eye:14s} warm clicks {len(warm):3d}  preview median {np.median(preview):6.0f} ms "
            f"max {preview.max():6.0f} ms ({np.mean(preview <= PREVIEW_TARGET_MS):4.0%} <= "
            f"{PREVIEW_TARGET_MS:.0f} ms)  full median {np.median(full):6.0f} ms max "
            f"{full.max():6.0f} ms ({np.mean(full <= FULL_TARGET_MS):4.0%} <= "
            f"{FULL_TARGET_MS:.0f} ms)")
    return lines


def _plot(rows: list[dict], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    warm = [r for r in rows if r["kind"] == "warm"]
    eyes = list(dict.fromkeys(r["eye"] for r in warm))
    fig, ax = plt.subplots(figsize=(7, 4))
    for k, eye in enumerate(eyes):
        mine = [r for r in warm if r["eye"] == eye]
        jitter = np.linspace(-0.15, 0.15, len(mine))
        ax.scatter(k + jitter - 0.2, [r["preview_ms"] for r in mine], s=12, color="C0",
                   label="preview" if k == 0 else None)
        ax.scatter(k + jitter + 0.2, [r["full_ms"] for r in mine], s=12, color="C1",
                   label="full frame" if k == 0 else None)
    ax.axhline(PREVIEW_TARGET_MS, color="C0", ls="--", lw=1, label="150 ms target")
    ax.axhline(FULL_TARGET_MS, color="C1", ls="--", lw=1, label="1 s target")
    ax.set_xticks(range(len(eyes)), eyes)
    ax.set_yscale("log")
    ax.set_ylabel("click to image shown in Chromium, ms")
    ax.set_title(title, fontsize=8)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args: argparse.Namespace) -> int:
    from playwright.sync_api import sync_playwright

    from vrr.io.atomic import atomic_path
    from vrr.viewer import EyeRegistry, Viewer, create_app, load_source, serve_in_thread
    from vrr.viewer.browser import launch_chromium, wait_for_full

    if args.repeats < 1:
        raise ValueError(f"--repeats must be >= 1, got {args.repeats}")
    width, height = (int(v) for v in args.size.lower().split("x"))
    eyes = [e.strip() for e in args.eyes.split(",") if e.strip()]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    source = load_source(args.scene, width=width, height=height,
                         say=lambda text: print(text, flush=True))
    points = _click_points(source)
    print(f"vrr bench viewer: {source.label}; clicks at {', '.join(p[0] for p in points)}",
          flush=True)
    registry = EyeRegistry(eyes[:1])
    rows: list[dict] = []
    try:
        viewer = Viewer(source, registry)
        server = serve_in_thread(create_app(viewer))
        try:
            with sync_playwright() as playwright, \
                    tempfile.TemporaryDirectory(prefix="vrr-bench-chromium-") as profile:
                context = launch_chromium(playwright, profile)
                tab = context.new_page()
                tab.goto(server.url)
                wait_for_full(tab, 1, timeout_ms=600_000)
                for eye in eyes:
                    rows += _measure(tab, source, eye, points, args.repeats)
                context.close()
        finally:
            server.stop()
        # the engine alone, in this process after the browser runs (same machine, same load)
        focus = source.targets.get("20/80", 1.0)
        engine = {eye: _engine_alone(viewer, eye, focus) for eye in eyes}
    finally:
        registry.close()
    machine = _machine()
    title = (f"vrr view latency, {source.label}, in headless Chromium; {machine}")
    header = (f"{'eye':14s} {'click':24s} {'kind':6s} {'preview ms':>10s} {'full ms':>8s} "
              f"{'server preview s':>16s} {'server full s':>13s}")
    lines = [f"{r['eye']:14s} {r['click']:24s} {r['kind']:6s} {r['preview_ms']:10.0f} "
             f"{r['full_ms']:8.0f} {r['server_preview_s']:16.3f} {r['server_full_s']:13.3f}"
             + ("  (stale full frame shown!)" if r.get("stale_full_shown") else "")
             for r in rows]
    from vrr.bench.table import print_table

    print_table(header, lines, title=title)
    summary = _summary(rows)
    for eye, seconds in engine.items():
        summary.append(f"{eye:14s} vrr.simulate alone, same run (warm, focus {focus:.3g} m): "
                       f"preview {1000 * seconds['preview']:.0f} ms, full frame "
                       f"{1000 * seconds['full']:.0f} ms")
    cancelled = [r for r in rows if r["kind"] == "cancel"]
    summary.append(f"double clicks: {sum(not r['stale_full_shown'] for r in cancelled)} of "
                   f"{len(cancelled)} stale requests cancelled (their full frame never shown)")
    print()
    for line in summary:
        print(line)
    fields = ["eye", "click", "kind", "preview_ms", "full_ms", "server_preview_s",
              "server_full_s", "preview_asked_ms", "preview_received_ms", "stale_full_shown"]
    with atomic_path(out / "viewer_latency.csv") as temp, open(temp, "w", newline="") as handle:
        handle.write(f"# {title}\n")
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (round(v, 4) if isinstance(v, float) else v)
                             for k, v in row.items()})
    with atomic_path(out / "viewer_latency.md") as temp:
        Path(temp).write_text("\n".join([f"{title}", "", "```text", header, "-" * len(header),
                                         *lines, "", *summary, "```", ""]), encoding="utf-8")
    with atomic_path(out / "viewer_latency.png") as temp:
        _plot(rows, Path(temp), title)
    print(f"\nwrote {out / 'viewer_latency.csv'}, .md and .png")
    return 0
