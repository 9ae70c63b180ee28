"""Progress of long work, on stderr: a tqdm bar on a terminal, plain lines elsewhere.

One helper for every progress display of vrr (rendering, the planes of a simulation):
:func:`progress_bar` returns an object used as ``with progress_bar(total, ...) as bar:
bar.update(n)``. ``enabled`` decides:

* ``True``: a tqdm bar (``tqdm.auto``: a widget in notebooks), also when stderr is not a
  terminal;
* ``False``: nothing;
* ``None`` (the default everywhere): a tqdm bar when stderr is a terminal; otherwise
  (a log file, a pipe, a batch job) one plain line such as ``vrr simulate: planes 12/41
  (29%), 8.1 s`` at most every :data:`LINE_INTERVAL_S` seconds, and a last line when the work
  ends, so short work stays silent and long work is seen to progress.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["LINE_INTERVAL_S", "PlainProgress", "progress_bar"]

#: Seconds between two plain progress lines (the first comes after this long, too).
LINE_INTERVAL_S = 2.0


class PlainProgress:
    """Plain-text progress lines (the tqdm calls vrr uses: ``update``, context manager)."""

    def __init__(self, total: int, desc: str, unit: str, *, file: TextIO | None = None,
                 interval_s: float = LINE_INTERVAL_S, clock=time.monotonic) -> None:
        self.total = int(total)
        self.desc = desc
        self.unit = unit
        self.n = 0
        self._file = file
        self._interval = float(interval_s)
        self._clock = clock
        self._start = clock()
        self._last = self._start
        self._printed = False
        self._printed_n = -1  # the count of the last line printed
        self._closed = False

    def _line(self) -> None:
        elapsed = self._clock() - self._start
        share = f" ({100.0 * self.n / self.total:.0f}%)" if self.total > 0 else ""
        print(f"{self.desc}: {self.n}/{self.total} {self.unit}{share}, {elapsed:.1f} s",
              file=self._file or sys.stderr, flush=True)
        self._printed = True
        self._printed_n = self.n

    def update(self, n: int = 1) -> None:
        self.n += int(n)
        now = self._clock()
        if now - self._last >= self._interval:
            self._last = now
            self._line()

    def close(self) -> None:
        """A last line, if any line was printed (so a log shows where the work ended) and the
        last one printed does not already say it."""
        if self._printed and not self._closed:
            self._closed = True
            if self._printed_n != self.n:
                self._line()

    def __enter__(self) -> PlainProgress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _Silent:
    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self) -> _Silent:
        return self

    def __exit__(self, *exc) -> None:
        pass


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def progress_bar(total: int, desc: str, unit: str = "it", enabled: bool | None = None):
    """A progress display for ``total`` steps of work on stderr (see the module notes)."""
    if enabled is False:
        return _Silent()
    if enabled is None and not _is_terminal(sys.stderr):
        return PlainProgress(total, desc, unit)
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False)
