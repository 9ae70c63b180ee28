"""Slope CSV files: one lenslet per row.

Columns ``x_mm,y_mm,slope_x,slope_y[,weight]``: the lenslet centre relative to the pupil
centre (mm, OSA axes: x to the examiner's right, y up), the measured ``∂W/∂x, ∂W/∂y`` in
radians, and an optional non-negative weight. A header row naming the columns is allowed (then
the columns may come in any order and extra columns are ignored); without one the first four
(or five) columns are read in that order. Lines starting with ``#`` are comments.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np
import numpy.typing as npt

from vrr.io.atomic import atomic_path

__all__ = ["read_slopes_csv", "write_slopes_csv", "SLOPE_COLUMNS"]

SLOPE_COLUMNS = ("x_mm", "y_mm", "slope_x", "slope_y")


def read_slopes_csv(
    path: str | Path,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """Read ``(x_mm, y_mm, slope_x, slope_y, weights or None)`` from a slope CSV file.

    Raises
    ------
    ValueError
        Naming the file and line for a missing column, a non-numeric or non-finite value.
    FileNotFoundError
        If the file does not exist.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"slope file {str(path)!r} does not exist")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a text CSV file") from None
    rows = [
        (number, line.strip()) for number, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.strip().startswith("#")
    ]
    if not rows:
        raise ValueError(f"{path}: no slope rows (expected 'x_mm,y_mm,slope_x,slope_y' lines)")
    cells = list(csv.reader(io.StringIO("\n".join(line for _, line in rows))))
    first = [cell.strip().lower() for cell in cells[0]]
    columns = list(range(5))
    start = 0
    if first and not _is_number(first[0]):
        missing = [name for name in SLOPE_COLUMNS if name not in first]
        if missing:
            raise ValueError(
                f"{path}: header row lacks column(s) {', '.join(missing)}; expected "
                "x_mm,y_mm,slope_x,slope_y[,weight]"
            )
        columns = [first.index(name) for name in SLOPE_COLUMNS]
        columns.append(first.index("weight") if "weight" in first else -1)
        start = 1
    has_weight = columns[4] >= 0 and (start == 1 or len(cells[0]) >= 5)
    values: list[list[float]] = []
    for (number, _), row in zip(rows[start:], cells[start:]):
        wanted = columns if has_weight else columns[:4]
        if len(row) <= max(wanted):
            raise ValueError(
                f"{path}: line {number}: expected {len(wanted)} columns "
                f"(x_mm,y_mm,slope_x,slope_y{',weight' if has_weight else ''}), got {row!r}"
            )
        parsed = []
        for k in wanted:
            text_value = row[k].strip()
            if not _is_number(text_value) or not math.isfinite(float(text_value)):
                raise ValueError(f"{path}: line {number}: {text_value!r} is not a finite number")
            parsed.append(float(text_value))
        values.append(parsed)
    if not values:
        raise ValueError(f"{path}: no slope rows after the header")
    array = np.array(values, dtype=np.float64)
    weights = array[:, 4] if has_weight else None
    return array[:, 0], array[:, 1], array[:, 2], array[:, 3], weights


def write_slopes_csv(
    path: str | Path,
    x_mm: npt.ArrayLike,
    y_mm: npt.ArrayLike,
    slope_x: npt.ArrayLike,
    slope_y: npt.ArrayLike,
) -> None:
    """Write a slope CSV file (with a header row), atomically."""
    columns = [np.asarray(v, dtype=np.float64).reshape(-1) for v in (x_mm, y_mm, slope_x, slope_y)]
    if len({c.size for c in columns}) != 1:
        raise ValueError("x_mm, y_mm, slope_x and slope_y must have the same length")
    lines = [",".join(SLOPE_COLUMNS)]
    lines += [",".join(repr(float(v)) for v in row) for row in zip(*columns)]
    with atomic_path(path) as temp:
        temp.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
