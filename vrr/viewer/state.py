"""The viewer's state and work: one request is one frozen :class:`ViewRequest`.

Every image the page shows is computed from a :class:`ViewRequest` (eye, pupil, chromatic
mode, compositing, focus, preview or full) and nothing else: the server keeps no per-tab
settings that two tabs could overwrite. What it does keep is shared and guarded:

* :class:`Channels`: per tab (``client``) and image (``slot``: the eye or the compared eye),
  the newest request number. A request whose number has been overtaken is *stale*: it stops
  at its next PSF batch or plane (:class:`Cancelled`), so a new click never waits for an old
  frame. Each channel also says what it is computing (the page's status line).
* one compute lock: frames are computed one at a time (vrr's engine already spreads one frame
  over worker threads); a stale request gives the lock up as soon as it gets it.

A preview is the same simulation on the :data:`~vrr.viewer.source.PREVIEW_FACTOR`-times coarser
frame, with planes :data:`PREVIEW_STEP_DPT` apart and the RAYS sum: about a tenth of a
second warm at 512x384, replaced by the full frame when that is done.
"""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from vrr.checks import one_of, positive
from vrr.layered.level_choice import SET_WAVELENGTHS
from vrr.optics.eye import CHROMATIC_MODES, Eye
from vrr.viewer.eyes import EyeRegistry
from vrr.viewer.source import Source

__all__ = ["ViewRequest", "Channels", "Ticket", "Cancelled", "Viewer", "QUALITIES",
           "PREVIEW_STEP_DPT", "FULL_STEP_DPT", "MAX_CHANNELS", "focus_report"]

QUALITIES = ("preview", "full")
#: Plane spacing of the full frame, D (RAYS's 0.25 D, as ``vrr simulate``).
FULL_STEP_DPT = 0.25
#: Plane spacing of a preview, D: half the planes of the full frame.
PREVIEW_STEP_DPT = 0.5
#: Compositing of a preview: the RAYS sum, a quarter the cost of occlusion-aware compositing.
PREVIEW_COMPOSITING = "sum"
#: Channels remembered at once (tabs x images); the least recently used is forgotten.
MAX_CHANNELS = 256
#: PSF sets computed between two checks for staleness (and progress updates).
PSF_BATCH = 4


class Cancelled(Exception):
    """A newer request on the same channel overtook this one."""


@dataclass(frozen=True)
class ViewRequest:
    """Everything one image depends on (validated; the page's query string parsed once)."""

    eye: str  #: eye key (:class:`vrr.viewer.eyes.EyeRegistry`)
    focus_distance_m: float  #: where the eye tries to focus, m (inf allowed)
    pupil_diameter_mm: float | None = None  #: viewing pupil (None: the eye's)
    chromatic: str | None = None  #: one of CHROMATIC_MODES (None: the eye's)
    compositing: str = "occlusion"
    quality: str = "full"

    def __post_init__(self) -> None:
        object.__setattr__(self, "focus_distance_m",
                           positive(self.focus_distance_m, "focus", allow_inf=True))
        if self.pupil_diameter_mm is not None:
            object.__setattr__(self, "pupil_diameter_mm",
                               positive(self.pupil_diameter_mm, "pupil"))
        if self.chromatic is not None:
            one_of(self.chromatic, "chromatic", CHROMATIC_MODES)
        one_of(self.compositing, "compositing", ("occlusion", "sum"))
        one_of(self.quality, "quality", QUALITIES)

    @classmethod
    def from_query(cls, query, prefix: str = "") -> ViewRequest:
        """From the page's query parameters (``eye``, ``focus``, ``pupil``, ``chromatic``,
        ``compositing``, ``quality``; ``prefix`` picks e.g. the compared eye's ``b_eye``).

        Raises
        ------
        ValueError
            Naming the parameter, for a missing eye, a focus or pupil that is not a number
            > 0 (``inf`` allowed for focus), or an unknown mode.
        """
        def get(name: str, default=None):
            value = query.get(prefix + name, default)
            return None if value in (None, "") else value

        eye = get("eye")
        if eye is None:
            raise ValueError(f"{prefix}eye is required")
        return cls(eye=str(eye), focus_distance_m=_number(get("focus", "inf"), "focus"),
                   pupil_diameter_mm=None if get("pupil") is None else _number(get("pupil"),
                                                                               "pupil"),
                   chromatic=get("chromatic"), compositing=get("compositing", "occlusion"),
                   quality=get("quality", "full"))


def _number(text, name: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {str(text)[:40]!r}") from None


@dataclass
class Ticket:
    """One request's place in its channel: staleness and what it is doing."""

    channels: Channels
    key: tuple[str, str]
    number: int
    what: str = ""
    stage: str = "waiting"
    done: int = 0
    total: int = 0
    started: float = field(default_factory=time.monotonic)

    def stale(self) -> bool:
        return self.channels.newest(self.key) > self.number

    def check(self) -> None:
        """Raise :class:`Cancelled` if a newer request took this channel."""
        if self.stale():
            raise Cancelled(f"request {self.number} on {self.key[1]} was overtaken")

    def report(self, stage: str, done: int = 0, total: int = 0) -> None:
        self.stage, self.done, self.total = stage, done, total


class Channels:
    """The newest request of each (client, slot) and what it is computing (thread-safe)."""

    def __init__(self, limit: int = MAX_CHANNELS) -> None:
        self._lock = threading.Lock()
        self._newest: OrderedDict[tuple[str, str], Ticket] = OrderedDict()
        self._limit = limit

    def begin(self, client: str, slot: str, number: int, what: str) -> Ticket:
        """A ticket for request ``number``; a lower number than the channel's is stale at once."""
        key = (str(client)[:64], str(slot)[:16])
        ticket = Ticket(self, key, int(number), what=what)
        with self._lock:
            current = self._newest.get(key)
            if current is None or current.number <= ticket.number:
                self._newest[key] = ticket
            self._newest.move_to_end(key)
            while len(self._newest) > self._limit:
                self._newest.popitem(last=False)
        return ticket

    def newest(self, key: tuple[str, str]) -> int:
        with self._lock:
            ticket = self._newest.get(key)
        return -1 if ticket is None else ticket.number

    def status(self, client: str) -> list[dict]:
        """What each image of ``client`` is computing (for the page's status line)."""
        with self._lock:
            tickets = [t for (c, _), t in self._newest.items() if c == str(client)[:64]]
        return [dict(slot=t.key[1], request=t.number, what=t.what, stage=t.stage, done=t.done,
                     total=t.total, seconds=round(time.monotonic() - t.started, 2))
                for t in tickets]


def focus_report(eye: Eye, distance_m: float) -> dict:
    """What focusing at ``distance_m`` does: the distance, where the eye is sharp, and a line.

    ``reachable`` is false when the eye cannot focus there (a myope beyond the far point, a
    presbyope nearer than the near point): ``sharp_m`` then says where it does focus.
    """
    sharp = eye.in_focus_distance_m(distance_m)
    error_dpt = eye.defocus_dpt(distance_m, distance_m)
    reachable = abs(error_dpt) < 1e-3
    shown = _metres(distance_m)
    if reachable:
        text = f"focused at {shown}"
    else:
        side = "near" if error_dpt > 0 else "far"
        text = (f"{eye.name or 'this eye'} cannot focus at {shown}: it is sharp at "
                f"{_metres(sharp)} ({abs(error_dpt):.2f} D too {side})")
    return dict(distance_m=None if math.isinf(distance_m) else distance_m,
                sharp_m=None if math.isinf(sharp) else sharp, reachable=reachable,
                error_dpt=error_dpt, text=text)


def _metres(distance_m: float) -> str:
    return "infinity" if math.isinf(distance_m) else f"{distance_m:.3g} m"


class Viewer:
    """The source, the eyes and the channels; computes images, PSF insets and focus reports."""

    def __init__(self, source: Source, eyes: EyeRegistry, *, chromatic: str | None = None
                 ) -> None:
        self.source = source
        self.eyes = eyes
        #: the chromatic mode the page starts with (None: each eye's own)
        self.chromatic = None if chromatic is None else one_of(chromatic, "chromatic",
                                                               CHROMATIC_MODES)
        self.channels = Channels()
        self._compute = threading.Lock()
        self._vergences: dict[tuple[str, bool], list[np.ndarray]] = {}
        # (eye key, pupil, chromatic, pitch) -> defocus values whose PSFs were computed; were
        # the engine's cache to drop one, simulate computes it again (unreported, still right)
        self._computed: dict[tuple, set[float]] = {}

    def eye_of(self, request: ViewRequest) -> Eye:
        return self.eyes.eye(request.eye, pupil_diameter_mm=request.pupil_diameter_mm,
                             chromatic=request.chromatic)

    def describe(self, request: ViewRequest, eye: Eye) -> str:
        """One line for the page: what this request computes."""
        factor, rgb, _ = self.source.preview()
        if request.quality == "preview":
            size = f"preview {rgb.shape[1]}x{rgb.shape[0]} (1/{factor}), " \
                   f"{PREVIEW_STEP_DPT:g} D planes, {PREVIEW_COMPOSITING}"
        else:
            size = f"full {self.source.width}x{self.source.height}, {FULL_STEP_DPT:g} D " \
                   f"planes, {request.compositing}"
        return (f"{size}: {eye.name}, {eye.pupil_diameter_mm:g} mm pupil, chromatic "
                f"{eye.chromatic}, focus {_metres(request.focus_distance_m)}")

    def image(self, request: ViewRequest, ticket: Ticket | None = None
              ) -> npt.NDArray[np.float32]:
        """The simulated frame of ``request`` (linear float32; preview: the coarse frame).

        Raises
        ------
        Cancelled
            When ``ticket`` is overtaken (checked between PSF batches and planes).
        """
        import warnings

        import vrr
        from vrr.layered.border import ApproximateBorderWarning

        eye = self.eye_of(request)
        if self.source.view_shift_arcmin is not None:  # vrr render --line-of-sight
            from vrr.optics.line_of_sight import eye_for_shifted_view

            eye = eye_for_shifted_view(eye, self.source.view_shift_arcmin)
        if request.quality == "preview":
            factor, rgb, depth = self.source.preview()
            pitch, step, compositing, behind = (self.source.pitch_arcmin * factor,
                                                PREVIEW_STEP_DPT, PREVIEW_COMPOSITING, [])
        else:
            rgb, depth, pitch = self.source.rgb, self.source.depth_m, self.source.pitch_arcmin
            step, compositing = FULL_STEP_DPT, request.compositing
            behind = self.source.behind if compositing == "occlusion" else []
        ticket = ticket or Ticket(self.channels, ("", ""), 0)
        ticket.report("waiting for the previous frame")
        with self._compute:
            ticket.check()
            key = (request.quality, bool(behind))
            if key not in self._vergences:
                # the distinct vergences of the frame (and the layers behind), once per frame
                self._vergences[key] = [np.unique(_vergence(d)) for d in
                                        [depth] + [b for _, b in behind]]
            # the PSFs this eye (as the request names it) already has at this pitch; forgotten
            # all at once past MAX_CHANNELS eyes (a pupil slider makes a new one per step)
            if len(self._computed) > MAX_CHANNELS:
                self._computed.clear()
            done = self._computed.setdefault(
                (request.eye, request.pupil_diameter_mm, request.chromatic, pitch), set())
            self._psfs(eye, request.focus_distance_m, self._vergences[key], pitch, step,
                       ticket, done)
            planes = [0]

            def on_plane(record) -> None:
                planes[0] += 1
                ticket.report("planes", planes[0], 0)
                ticket.check()

            ticket.report("planes")
            with warnings.catch_warnings():
                # the frame's border is approximate (no overscan in a viewer's frame); the page
                # shows the frame as the EXR holds it
                warnings.simplefilter("ignore", ApproximateBorderWarning)
                # one aperture: "auto" sub-apertures cost an aberrated eye ~3x the frame,
                # past the viewer's latency targets (docs/guide/viewer.md)
                image = vrr.simulate(rgb, depth, eye, focus_distance_m=request.focus_distance_m,
                                     pitch_arcmin=pitch, step_dpt=step, compositing=compositing,
                                     behind=behind, progress=False, on_plane=on_plane,
                                     subapertures=1)
            ticket.report("done")
        return image

    def _psfs(self, eye: Eye, focus_m: float, vergences: list[np.ndarray], pitch: float,
              step: float, ticket: Ticket, done: set[float]) -> None:
        """Compute the planes' PSFs in batches (progress, staleness); simulate then finds them
        in the engine's cache. ``vergences``: the distinct vergences of each layer, D;
        ``done``: the defocus values computed before (skipped; those computed are added)."""
        from vrr.layered import planes_for, sharp_vergence_dpt
        from vrr.layered.pipeline import plane_defocus_dpt
        from vrr.layered.planes import split
        from vrr.pointspread import psf_rgb_planes

        nearest = max(float(v.max()) for v in vergences)
        planes = planes_for(eye, focus_m, step_dpt=step, max_dpt=nearest if nearest > 0 else step)
        sharp = sharp_vergence_dpt(eye, focus_m)
        used: set[int] = set()
        for v in vergences:
            lower, _ = split(v, planes)
            used.update(int(j) for j in np.unique(lower))
            used.update(int(j) + 1 for j in np.unique(lower))
        # the pipeline's own defocus values, so the same keys hit the engine's cache
        defocus = sorted({plane_defocus_dpt(planes, sharp, j) for j in used if j < planes.size}
                         - done)
        for start in range(0, len(defocus), PSF_BATCH):
            ticket.report("PSFs", start, len(defocus))
            ticket.check()
            batch = defocus[start:start + PSF_BATCH]
            psf_rgb_planes(eye, batch, pitch_arcmin=pitch, method="auto",
                           n_wavelengths=SET_WAVELENGTHS)
            done.update(batch)
        ticket.report("PSFs", len(defocus), len(defocus))

    def psf(self, request: ViewRequest, x: int, y: int) -> tuple[np.ndarray, dict]:
        """The PSF (3, n, n) of the pixel ``(x, y)``'s depth for ``request``, and its facts."""
        from vrr.pointspread import psf_rgb

        eye = self.eye_of(request)
        distance = self.source.depth_at(x, y)
        defocus = round(eye.defocus_dpt(distance, request.focus_distance_m), 9)
        kernel = np.asarray(psf_rgb(eye, defocus_dpt=defocus,
                                    pitch_arcmin=self.source.pitch_arcmin), dtype=np.float64)
        return kernel, dict(distance_m=None if math.isinf(distance) else distance,
                            defocus_dpt=defocus, size_px=int(kernel.shape[-1]),
                            pitch_arcmin=self.source.pitch_arcmin)


def _vergence(depth) -> np.ndarray:
    d = np.asarray(depth, dtype=np.float64)
    with np.errstate(divide="ignore"):
        return np.where(np.isfinite(d), 1.0 / d, 0.0)
