"""Slope CSV files: one lenslet per row.

Columns ``x_mm,y_mm,slope_x,slope_y[,weight]``: the lenslet centre relative to the pupil
centre (mm, OSA axes: x to the examiner's right, y up), the measured ``∂W/∂x, ∂W/∂y`` in
radians, and an optional non-negative weight. A header row naming the columns is allowed (then
the columns may come in any order and extra columns are ignored); without one the first four
(or five) columns are read in that order. Lines starting with ``#`` are comments
(:func:`vrr.io.csv_table.read_csv_table`, the reader of aberrometer files too).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt

from vrr.io.atomic import atomic_path
from vrr.io.csv_table import read_csv_table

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
    table = read_csv_table(path, what="slope", columns=",".join(SLOPE_COLUMNS))
    names = [*SLOPE_COLUMNS, "weight"]
    if table.header is not None:
        missing = [name for name in SLOPE_COLUMNS if table.column((name,)) is None]
        if missing:
            raise ValueError(
                f"{table.path}: header row lacks column(s) {', '.join(missing)}; expected "
                "x_mm,y_mm,slope_x,slope_y[,weight]"
            )
        columns = [table.column((name,)) for name in names]
        has_weight = columns[4] is not None
    else:
        columns = list(range(5))
        has_weight = bool(table.rows) and len(table.rows[0][1]) >= 5
    wanted = columns if has_weight else columns[:4]
    values: list[list[float]] = []
    for number, row in table.rows:
        if len(row) <= max(wanted):
            raise ValueError(
                f"{table.path}: line {number}: expected {len(wanted)} columns "
                f"(x_mm,y_mm,slope_x,slope_y{',weight' if has_weight else ''}), got {list(row)!r}"
            )
        # names has the weight column's name too; wanted may stop before it
        values.append([table.number(number, row[k], name)
                       for k, name in zip(wanted, names, strict=False)])
    if not values:
        raise ValueError(f"{table.path}: no slope rows after the header")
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
    lines += [",".join(repr(float(v)) for v in row) for row in zip(*columns, strict=True)]
    with atomic_path(path) as temp:
        temp.write_text("\n".join(lines) + "\n", encoding="utf-8")
