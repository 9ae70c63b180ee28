"""Small CSV tables as aberrometers and wavefront sensors export them (one reader for all).

Rules shared by the aberrometer coefficient files (:mod:`vrr.optics.eyefile`) and the
Hartmann-Shack slope files (:mod:`vrr.shack_hartmann.slope_files`):

* UTF-8 text; blank lines are skipped; lines starting with ``#`` are comments (kept, so a reader
  can take ``# pupil_diameter_mm = 6.0`` from them);
* the first row is a header when its first cell is not a number; names are compared
  lower-cased and stripped;
* cells are parsed by :mod:`csv` (quoting works), and every row keeps its line number in the
  file for error messages.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

__all__ = ["CsvTable", "read_csv_table", "is_number"]


def is_number(text: str) -> bool:
    """Whether ``text`` parses as a float (``"4"``, ``"-0.1"``, ``"1e-3"``, ``"nan"``)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


@dataclass(frozen=True)
class CsvTable:
    """A CSV file's comments, optional header and data rows (see the module notes)."""

    path: Path
    comments: tuple[tuple[int, str], ...]  #: (line number, text after '#', stripped)
    header: tuple[str, ...] | None  #: lower-cased column names, or None without a header
    rows: tuple[tuple[int, tuple[str, ...]], ...]  #: (line number, stripped cells)

    def column(self, names: Sequence[str]) -> int | None:
        """Index of the first of ``names`` in the header (None if absent or no header)."""
        if self.header is None:
            return None
        for name in names:
            if name in self.header:
                return self.header.index(name)
        return None

    def number(self, line: int, text: str, name: str) -> float:
        """A finite number from a cell, or a ``ValueError`` naming the file, line and column."""
        value = text.strip()
        if not is_number(value):
            raise ValueError(f"{self.path}: line {line}: {name} must be a number, got {value!r}")
        if not math.isfinite(float(value)):
            raise ValueError(f"{self.path}: line {line}: {name} must be finite, got {value!r}")
        return float(value)


def read_csv_table(path: str | Path, *, what: str, columns: str) -> CsvTable:
    """Read a CSV table of ``what`` rows (``"coefficient"``) laid out as ``columns``.

    ``what`` and ``columns`` (``"j,coefficient_um"``) only word the error messages.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If it is not UTF-8 text or holds no data rows.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{str(path)!r} does not exist")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a text CSV file") from None
    comments = []
    lines = []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            comments.append((number, stripped[1:].strip()))
        else:
            lines.append((number, stripped))
    if not lines:
        raise ValueError(f"{path}: no {what} rows (expected '{columns}' lines)")
    cells = [tuple(cell.strip() for cell in row) for row in csv.reader(line for _, line in lines)]
    header = None
    if cells[0] and not is_number(cells[0][0]):
        header = tuple(cell.lower() for cell in cells[0])
        lines, cells = lines[1:], cells[1:]
    rows = tuple((number, row) for (number, _), row in zip(lines, cells, strict=True))
    return CsvTable(path, tuple(comments), header, rows)
