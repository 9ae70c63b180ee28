"""Planning a sweep: one task per input × eye × pupil × focus, each keyed by its content.

Frames go to ``DIR/frames/<input>/<eye>/<pupil>mm/<focus>.<ext>`` and each finished frame has a
record ``DIR/records/<input>/<eye>/<pupil>mm/<focus>.<ext>.json`` holding its content key and
its metrics row, written (atomically) after the frame itself. A frame is *done* when its file
and its record exist and the record's key is the task's key.

The key is the SHA-256 of everything the frame's pixels depend on: the input file's bytes (not
its name), the eye as an eye file's text without its name (:func:`vrr.optics.eyefile.eye_to_toml`:
wavefront, viewing pupil, focusing, Stiles-Crawford, chromatic), the focus distance in metres,
the format and the simulation and encoding settings (:mod:`vrr.sweeps.frame`), and vrr's
version. So an input edited in place, or an eye file changed, recomputes its frames; a rerun
with the same contents skips them; and a frame whose content was already made under another
name (an input or eye file renamed) is copied from there instead of recomputed.

The eye's Strehl ratio is that of ``vrr eye show`` "in focus": the viewing wavefront at the
given pupil with ``c(2,0)`` nulled, at the reference wavelength, with its Stiles-Crawford
apodisation (:func:`vrr.optics.strehl.strehl_ratio`); the higher-order RMS is that of the
viewing wavefront (orders >= 3), µm.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from vrr.checks import parse_focus
from vrr.optics.eye import Eye
from vrr.sweeps.frame import PNG_SETTINGS, SIMULATE_SETTINGS, SceneInput, read_scene
from vrr.sweeps.spec import AUTO_PUPIL, SweepSpec, focus_label, pupil_label

__all__ = ["FrameTask", "SweepPlan", "plan_sweep", "frame_key", "RECORDS", "FRAMES"]

#: Sub-folders of the output folder.
FRAMES = "frames"
RECORDS = "records"


@dataclass(frozen=True)
class FrameTask:
    """One frame to make: what, where (relative to the output folder), and its content key."""

    index: int  #: position in the plan (the row order of metrics.csv)
    input_index: int
    input_name: str
    eye_label: str
    eye: Eye = field(repr=False)
    pupil_mm: float
    focus: str  #: the focus as the spec gives it (``1``, ``inf``, ``20/160``)
    focus_m: float
    output: str  #: ``frames/...`` (POSIX, relative)
    key: str
    strehl: float
    higher_order_rms_um: float

    @property
    def record(self) -> str:
        """``records/...json`` (POSIX, relative): the record of this frame."""
        return f"{RECORDS}/{self.output[len(FRAMES) + 1:]}.json"


@dataclass
class SweepPlan:
    """Every task of a sweep, with what an earlier run already made."""

    out_dir: Path
    scenes: list[SceneInput]
    tasks: list[FrameTask]
    #: task index -> the metrics row recorded for it (its frame is done)
    done: dict[int, dict] = field(default_factory=dict)
    #: task index -> a done frame with the same key elsewhere in the folder (copy it)
    same_content: dict[int, tuple[Path, dict]] = field(default_factory=dict)

    @property
    def pending(self) -> list[FrameTask]:
        """Tasks to compute: neither done nor copyable."""
        return [t for t in self.tasks if t.index not in self.done
                and t.index not in self.same_content]


def frame_key(scene_digest: str, eye: Eye, focus_m: float, fmt: str) -> str:
    """The content key of a frame (module notes)."""
    from vrr import __version__
    from vrr.optics.eyefile import eye_to_toml

    content = {
        "vrr": __version__, "input_sha256": scene_digest, "eye": eye_to_toml(eye, name=""),
        "focus_m": repr(float(focus_m)), "format": fmt, "simulate": SIMULATE_SETTINGS,
        "encode": PNG_SETTINGS if fmt == "png" else "exr float32",
    }
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()


def plan_sweep(spec: SweepSpec, out_dir: str | os.PathLike[str]) -> SweepPlan:
    """Read the inputs and eyes of ``spec`` and list its tasks, marking what is done.

    Raises
    ------
    ValueError
        For a focus target an input does not store, or a pupil larger than an eye's measured
        pupil (naming the input or eye), before any frame is made.
    """
    from vrr.optics.eyefile import load_eye
    from vrr.optics.strehl import strehl_ratio

    out = Path(out_dir)
    scenes = [read_scene(path) for path in spec.inputs]
    eyes: dict[tuple, tuple[Eye, float, float]] = {}

    def eye_of(source, pupil, i: int) -> tuple[Eye, float, float]:
        """The eye at ``pupil`` (``"auto"``: input ``i``'s adapted one), its Strehl ratio and
        higher-order RMS, made once."""
        key = (source.label, pupil, i if pupil == AUTO_PUPIL else None)
        if key not in eyes:
            try:
                eye = load_eye(source.source,
                               pupil_diameter_mm=None if pupil == AUTO_PUPIL else pupil)
                if pupil == AUTO_PUPIL:
                    eye = _adapted(eye, scenes[i], spec.inputs[i])
            except ValueError as exc:
                raise ValueError(f"eyes: {source.entry!r} at pupil {pupil} mm: {exc}") from None
            strehl = strehl_ratio(eye.wavefront_at(0.0),
                                  stiles_crawford_rho=eye.stiles_crawford_rho)
            eyes[key] = (eye, strehl, eye.viewing_wavefront.higher_order_rms_um)
        return eyes[key]

    for source in spec.eyes:  # every eye's errors before any input's
        for pupil in spec.pupils_mm or (None,):
            if pupil != AUTO_PUPIL:
                eye_of(source, pupil, 0)
    tasks = []
    for i, (path, scene) in enumerate(zip(spec.inputs, scenes, strict=True)):
        distances = [_focus_m(f, scene, path) for f in spec.focus]
        for source in spec.eyes:
            for pupil in spec.pupils_mm or (None,):
                eye, strehl, ho_rms = eye_of(source, pupil, i)
                for focus, focus_m in zip(spec.focus, distances, strict=True):
                    output = "/".join((FRAMES, path.stem, source.label,
                                       pupil_label(eye.pupil_diameter_mm),
                                       f"{focus_label(focus)}.{spec.format}"))
                    tasks.append(FrameTask(
                        len(tasks), i, path.stem, source.label, eye, eye.pupil_diameter_mm,
                        _focus_text(focus), focus_m, output,
                        frame_key(scene.digest, eye, focus_m, spec.format), strehl, ho_rms,
                    ))
    plan = SweepPlan(out, scenes, tasks)
    _mark_done(plan)
    return plan


def _adapted(eye: Eye, scene: SceneInput, path: Path) -> Eye:
    """``eye`` at ``--pupil auto``'s pupil for the input (floored to 0.01 mm, its folder)."""
    import dataclasses
    import math

    from vrr.optics.pupil_size import adapted_pupil, adapting_luminance_cd_m2, frame_field_deg2

    window = scene.window
    luminance, source = adapting_luminance_cd_m2(
        window.crop(scene.layers[0][0]), units=scene.units, what=f"input {path.name}",
        hint="give pupils_mm numbers")
    chosen = adapted_pupil(eye, luminance,
                           frame_field_deg2(window.height, window.width, scene.pitch_arcmin),
                           source=source)
    return dataclasses.replace(eye, pupil_diameter_mm=math.floor(
        chosen.pupil_diameter_mm * 100.0) / 100.0)


def _focus_m(focus: float | str, scene: SceneInput, path: Path) -> float:
    if not isinstance(focus, str):
        return focus
    return parse_focus(focus, scene.targets, name=f"focus {focus!r} for input {path.name}")


def _focus_text(focus: float | str) -> str:
    return focus if isinstance(focus, str) else ("inf" if focus == float("inf") else f"{focus:g}")


def read_record(path: Path) -> dict | None:
    """A record file's ``{"key", "row"}``, or None when missing or unreadable."""
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or not isinstance(record.get("row"), dict):
        return None
    return record


def _mark_done(plan: SweepPlan) -> None:
    out = plan.out_dir
    records = out / RECORDS
    by_key: dict[str, tuple[Path, dict]] = {}
    if records.is_dir():
        for path in sorted(records.rglob("*.json")):
            record = read_record(path)
            if record is None:
                continue
            frame = out / FRAMES / path.relative_to(records).with_suffix("")
            if frame.is_file() and frame.stat().st_size > 0:
                by_key.setdefault(str(record.get("key")), (frame, record["row"]))
    for task in plan.tasks:
        record = read_record(out / task.record)
        frame = out / task.output
        if (record is not None and record.get("key") == task.key and frame.is_file()
                and frame.stat().st_size > 0):
            plan.done[task.index] = record["row"]
        elif task.key in by_key:
            plan.same_content[task.index] = by_key[task.key]
