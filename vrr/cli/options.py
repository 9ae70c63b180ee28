"""Options several ``vrr`` commands share, each written once: eye, pupil, focus, output.

Every command module calls these to add its options, so ``--eye``, ``--pupil``, ``--focus`` and
``-o`` read and behave alike everywhere; :func:`output_path` checks an output's suffix and
folder before any work starts, and :func:`warnings_as_lines` prints Python warnings as one
``vrr: warning:`` line each.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path

__all__ = [
    "add_eye",
    "add_pupil",
    "add_focus",
    "add_output",
    "output_path",
    "warnings_as_lines",
]

EYE_HELP = "eye preset name ('vrr eye list') or eye file (TOML or aberrometer CSV)"
FOCUS_HELP = "focus distance: metres, 'inf', or a target name the scene or EXR stores (e.g. 20/160)"


def add_eye(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    *,
    required: bool = False,
    positional: bool = False,
    help: str = EYE_HELP,
) -> None:
    """``--eye NAME|FILE`` (or a positional ``NAME|FILE``)."""
    if positional:
        parser.add_argument("eye", metavar="NAME|FILE", help=help)
    else:
        parser.add_argument("--eye", required=required, metavar="NAME|FILE", help=help)


def add_pupil(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    *,
    required: bool = False,
    help: str = "viewing pupil diameter, mm (default: the eye's; at most its measured pupil)",
) -> None:
    """``--pupil MM``."""
    parser.add_argument("--pupil", type=float, default=None, required=required, metavar="MM",
                        help=help)


def add_focus(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    *,
    required: bool = False,
    help: str = FOCUS_HELP,
) -> None:
    """``--focus M|TARGET|inf`` (parsed later with :func:`vrr.checks.parse_focus`)."""
    parser.add_argument("--focus", required=required, metavar="M|TARGET|inf", help=help)


def add_output(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    *,
    suffixes: Sequence[str],
    required: bool = True,
    help: str | None = None,
) -> None:
    """``-o/--output FILE`` whose suffix must be one of ``suffixes`` (checked by :func:`output_path`)."""
    metavar = "OUT" + "|OUT".join(suffixes)
    parser.add_argument("-o", "--output", required=required, metavar=metavar,
                        help=help or f"file to write ({', '.join(suffixes)})")


def output_path(text: str, suffixes: Sequence[str], *, option: str = "-o") -> Path:
    """The output path, once its suffix and folder are known to be fine.

    Raises
    ------
    ValueError
        If the suffix is not one of ``suffixes``.
    FileNotFoundError
        If the folder does not exist.
    """
    path = Path(text)
    if path.suffix.lower() not in suffixes:
        raise ValueError(f"{option} must end in {' or '.join(suffixes)}, got {text!r}")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(f"output folder {str(folder)!r} does not exist")
    return path


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"vrr: warning: {message}", file=sys.stderr)


@contextlib.contextmanager
def warnings_as_lines() -> Iterator[None]:
    """Within the block, each warning is printed as one ``vrr: warning: ...`` line on stderr."""
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        yield
