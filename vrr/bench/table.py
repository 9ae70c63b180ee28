"""The benchmarks' plain-text tables: an optional title, a header, a rule, one line per row.

:func:`print_rows` prints rows (dicts) by :class:`Column`: each column's heading, width and
format are written once, so a header cannot drift from its rows.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

__all__ = ["Column", "print_rows", "print_table"]

#: A format spec's alignment, sign and width (``"<12"``, ``"+9.1e"``, ``"8.4%"``).
_WIDTH = re.compile(r"^([<>^]?)[+\- ]?(\d+)")


@dataclass(frozen=True)
class Column:
    """One column of :func:`print_rows`: ``format(row[key] * scale, spec)`` under ``heading``
    (left-aligned when ``spec`` is, else right-aligned, as wide as ``spec``)."""

    key: str
    heading: str
    spec: str
    scale: float = 1.0

    def head(self) -> str:
        """The heading, aligned and padded as the values are."""
        match = _WIDTH.match(self.spec)
        if match is None:
            return self.heading
        align = "<" if match.group(1) == "<" else ">"
        return f"{self.heading:{align}{match.group(2)}}"

    def cell(self, row: Mapping) -> str:
        """This column's value of ``row``."""
        value = row[self.key]
        return format(value * self.scale if self.scale != 1.0 else value, self.spec)


def print_rows(rows: Iterable[Mapping], columns: Sequence[Column], *,
               title: str | None = None) -> None:
    """Print ``rows`` as a table of ``columns`` (see :func:`print_table`)."""
    print_table(" ".join(c.head() for c in columns),
                (" ".join(c.cell(r) for c in columns) for r in rows), title=title)


def print_table(header: str, lines: Iterable[str], *, title: str | None = None) -> None:
    """Print ``title`` (after a blank line), ``header``, a rule as wide as it, then ``lines``."""
    if title is not None:
        print()
        print(title)
    print(header)
    print("-" * len(header))
    for line in lines:
        print(line)
