"""Atomic file output: write to a temporary file beside the target, rename on success.

:func:`write_csv_rows` writes a table of dict rows that way (the benchmarks' and figures'
CSV files).
"""

from __future__ import annotations

import contextlib
import csv
import os
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

__all__ = ["atomic_path", "check_output", "write_csv_rows"]


def check_output(
    path: str | os.PathLike[str], suffixes: Sequence[str] = (), *, name: str = "output"
) -> Path:
    """``path`` as a :class:`~pathlib.Path`, once it can be an output file of that format.

    A file's format follows its name, so the suffix must be one of ``suffixes`` (when given);
    the path must not be a folder, and its folder must exist. ``name`` words the messages
    (the command line passes its option, ``-o``).

    Raises
    ------
    ValueError
        Wrong suffix, or the path is a folder.
    FileNotFoundError
        If the folder does not exist.
    """
    target = Path(path)
    if target.is_dir():
        raise ValueError(f"{name} {str(target)!r} is a folder; give a file name"
                         + (f" ending in {' or '.join(suffixes)}" if suffixes else ""))
    if suffixes and target.suffix.lower() not in suffixes:
        raise ValueError(f"{name} must end in {' or '.join(suffixes)}, got {str(target)!r} "
                         f"(the format follows the name)")
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(f"output folder {str(folder)!r} does not exist")
    return target


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], suffixes: Sequence[str] = ()) -> Iterator[Path]:
    """Yield a temporary path in the target's folder; rename it onto ``path`` on success.

    On any exception the temporary file is removed and ``path`` is left as it was, so a failed
    run never leaves a half-written output. The temporary name keeps the target's suffix
    (writers such as Mitsuba and Pillow choose the format from it). The target is checked
    first with :func:`check_output` (``suffixes``: the formats the writer makes).

    Raises
    ------
    ValueError
        Wrong suffix, or the target is a folder.
    FileNotFoundError
        If the target's folder does not exist.
    """
    target = check_output(path, suffixes)
    folder = target.parent if str(target.parent) else Path(".")
    handle, temp_name = tempfile.mkstemp(
        prefix=f".{target.stem}.", suffix=f".tmp{target.suffix}", dir=folder
    )
    os.close(handle)
    temp = Path(temp_name)
    try:
        yield temp
        if not temp.exists() or temp.stat().st_size == 0:
            raise OSError(f"writing {str(target)!r} produced no data")
        # mkstemp creates 0600; give the output the permissions a plain open() would
        os.chmod(temp, 0o666 & ~_umask())
        os.replace(temp, target)
    finally:
        with contextlib.suppress(FileNotFoundError):
            temp.unlink()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_csv_rows(
    path: str | os.PathLike[str],
    rows: Sequence[Mapping[str, object]],
    *,
    fields: Sequence[str] | None = None,
) -> Path:
    """Write ``rows`` as a CSV table with a header row, atomically; return the path.

    ``fields`` are the columns in order (default: every key of the rows, in first-seen order);
    a row without a column leaves its cell empty.

    Raises
    ------
    ValueError
        No rows and no fields, a row with a key not in ``fields``, or a bad target (as for
        :func:`atomic_path`).
    """
    columns = list(fields) if fields is not None else list(
        dict.fromkeys(key for row in rows for key in row))
    if not columns:
        raise ValueError("write_csv_rows: no columns (give rows or fields)")
    with atomic_path(path) as temp, open(temp, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, restval="")
        writer.writeheader()
        writer.writerows(rows)
    return Path(path)
