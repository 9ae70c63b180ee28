"""The benchmarks' plain-text tables: an optional title, a header, a rule, one line per row."""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["print_table"]


def print_table(header: str, lines: Iterable[str], *, title: str | None = None) -> None:
    """Print ``title`` (after a blank line), ``header``, a rule as wide as it, then ``lines``."""
    if title is not None:
        print()
        print(title)
    print(header)
    print("-" * len(header))
    for line in lines:
        print(line)
