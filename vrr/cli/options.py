"""What the ``vrr`` commands share, each written once: the command layout and common options.

Every command module builds its parser with :func:`add_command` (help, a wrapped description,
an ``examples:`` list) and :func:`add_actions` (for commands with actions, ``vrr eye show``),
and adds ``--eye``, ``--pupil``, ``--focus`` and ``-o`` with the functions here, so they read
and behave alike everywhere; :func:`output_path` checks an output's suffix and folder before
any work starts, and :func:`warnings_as_lines` prints Python warnings as one ``vrr: warning:``
line each.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import textwrap
import warnings
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

__all__ = [
    "add_command",
    "add_actions",
    "add_eye",
    "load_eye_arg",
    "add_pupil",
    "add_focus",
    "add_output",
    "output_path",
    "warnings_as_lines",
]

#: Width the command descriptions are wrapped to.
_WIDTH = 90


def add_command(
    subparsers: argparse._SubParsersAction,
    name: str,
    *,
    help: str,
    description: str,
    examples: Sequence[str] = (),
    func: Callable[[argparse.Namespace], int] | None = None,
) -> argparse.ArgumentParser:
    """A command (or an action of one): ``help`` for the list, a description, examples.

    ``description`` is wrapped paragraph by paragraph (blank lines separate paragraphs);
    ``examples`` are full command lines, listed under ``examples:``.
    """
    paragraphs = [textwrap.fill(" ".join(p.split()), _WIDTH) for p in description.split("\n\n")]
    epilog = "examples:\n" + "\n".join(f"  {line}" for line in examples) if examples else None
    parser = subparsers.add_parser(
        name, help=help, description="\n\n".join(paragraphs), epilog=epilog,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    if func is not None:
        parser.set_defaults(func=func)
    return parser


def add_actions(parser: argparse.ArgumentParser, title: str) -> argparse._SubParsersAction:
    """The actions of a command (``vrr eye show``); the command alone prints its help."""
    parser.set_defaults(func=lambda args: parser.print_help() or 0)
    return parser.add_subparsers(title=title, metavar="ACTION")


EYE_HELP = "eye preset name ('vrr eye list') or eye file (TOML or aberrometer CSV)"
FOCUS_HELP = "focus distance: metres, 'inf', or a target name the scene or EXR stores (e.g. 20/160)"


def add_eye(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    *,
    required: bool = False,
    positional: bool = False,
    help: str = EYE_HELP,
) -> None:
    """``--eye NAME|FILE`` (or a positional ``NAME|FILE``) and ``--chromatic MODE``.

    Commands load the eye with :func:`load_eye_arg`, which applies both (and ``--pupil``).
    """
    if positional:
        parser.add_argument("eye", metavar="NAME|FILE", help=help)
    else:
        parser.add_argument("--eye", required=required, metavar="NAME|FILE", help=help)
    from vrr.optics.eye import CHROMATIC_MODES

    parser.add_argument(
        "--chromatic", dest="chromatic_mode", choices=CHROMATIC_MODES, default=None,
        metavar="MODE",
        help="the eye's chromatic aberration: luminance (what a person perceives: one "
             "photopic PSF in all channels, grey stays grey), retinal (the optical image, "
             "colour fringes and all) or none (default: the eye file's, else luminance)",
    )


def load_eye_arg(args: argparse.Namespace, name: str | None = None) -> Any:
    """The eye of ``args.eye`` (or ``name``) with ``--pupil`` and ``--chromatic`` applied."""
    from vrr.optics.eyefile import load_eye

    return load_eye(
        args.eye if name is None else name,
        pupil_diameter_mm=getattr(args, "pupil", None),
        chromatic=getattr(args, "chromatic_mode", None),
    )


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
