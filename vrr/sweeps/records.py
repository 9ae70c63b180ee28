"""What a sweep writes on the client: frames, their records and ``metrics.csv``, all atomically.

``metrics.csv`` has one row per frame of the spec, in plan order, with the columns
:data:`COLUMNS`: ``input``, ``eye``, ``pupil_mm``, ``focus`` (as the spec gives it),
``focus_m``, ``output`` (relative to the output folder), ``seconds`` (the worker's time for the
frame: simulation, scores and encoding), ``psnr_db`` and ``ssim`` (against the sharp input,
as displayed), ``strehl`` and ``higher_order_rms_um`` (the eye's, at that pupil;
:mod:`vrr.sweeps.tasks`), ``status`` and ``warnings``. ``status`` is ``done`` (made by this
run), ``skipped`` (made by an earlier run with the same content), ``copied`` (same content made
under another name, copied) or ``failed: ...`` (the error; the frame is not written).
"""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

from vrr.io.atomic import atomic_path
from vrr.sweeps.frame import FrameResult
from vrr.sweeps.tasks import FrameTask

__all__ = ["COLUMNS", "METRICS_FILE", "row_of", "store_frame", "store_copy", "write_metrics",
           "remove_stale_temporaries"]

#: The columns of metrics.csv.
COLUMNS = ("input", "eye", "pupil_mm", "focus", "focus_m", "output", "seconds", "psnr_db",
           "ssim", "strehl", "higher_order_rms_um", "status", "warnings")
#: Name of the table in the output folder.
METRICS_FILE = "metrics.csv"


def row_of(task: FrameTask, result: FrameResult | None, status: str) -> dict:
    """The metrics row of a task (``result`` None for a task that produced nothing)."""
    def rounded(value: float | None, digits: int) -> float | str:
        return "" if value is None else round(float(value), digits)

    return {
        "input": task.input_name, "eye": task.eye_label, "pupil_mm": task.pupil_mm,
        "focus": task.focus, "focus_m": task.focus_m, "output": task.output,
        "seconds": rounded(result.seconds if result else None, 4),
        "psnr_db": rounded(result.psnr_db if result else None, 3),
        "ssim": rounded(result.ssim if result else None, 5),
        "strehl": round(task.strehl, 6), "higher_order_rms_um": round(task.higher_order_rms_um, 6),
        "status": status, "warnings": "; ".join(result.warnings) if result else "",
    }


def _write_record(out: Path, task: FrameTask, row: dict) -> None:
    path = out / task.record
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as temp:
        temp.write_text(json.dumps({"key": task.key, "row": row}, indent=1), encoding="utf-8")


def store_frame(out: Path, task: FrameTask, result: FrameResult) -> dict:
    """Write a finished frame, then its record; the row (a failed frame writes nothing)."""
    if result.error is not None or result.data is None:
        return row_of(task, result, f"failed: {result.error}")
    target = out / task.output
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as temp:
        temp.write_bytes(result.data)
    row = row_of(task, result, "done")
    _write_record(out, task, row)
    return row


def store_copy(out: Path, task: FrameTask, source: Path, source_row: dict) -> dict:
    """Copy a frame of the same content made under another name; the row."""
    target = out / task.output
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as temp:
        shutil.copyfile(source, temp)
    row = {**row_of(task, None, "copied"),
           **{k: source_row.get(k, "") for k in ("seconds", "psnr_db", "ssim", "warnings")}}
    _write_record(out, task, row)
    return row


def write_metrics(out: Path, rows: list[dict]) -> Path:
    """``metrics.csv`` in ``out`` (replaced atomically)."""
    path = out / METRICS_FILE
    with atomic_path(path) as temp, open(temp, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows({k: row.get(k, "") for k in COLUMNS} for row in rows)
    return path


def remove_stale_temporaries(out: Path, tasks: list[FrameTask]) -> int:
    """Remove temporary files a killed client left beside its frames and records; how many.

    Only names :func:`vrr.io.atomic.atomic_path` makes for this sweep's own targets
    (``.<stem>.*.tmp<suffix>``) are touched.
    """
    targets: dict[Path, set[str]] = {}
    for task in tasks:
        for relative in (task.output, task.record):
            target = out / relative
            targets.setdefault(target.parent, set()).add(target.name)
    removed = 0
    for folder, names in targets.items():
        if not folder.is_dir():
            continue
        for temp in folder.glob(".*.tmp*"):
            if any(temp.name.startswith(f".{Path(n).stem}.")
                   and temp.name.endswith(f".tmp{Path(n).suffix}") for n in names):
                temp.unlink(missing_ok=True)
                removed += 1
    return removed
