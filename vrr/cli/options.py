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
import os
import re
import sys
import tempfile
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
    "in_flags",
    "PARAMETER_FLAGS",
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
    parser.set_defaults(command_parser=parser)  # for in_flags: the options this command has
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

    pupil = getattr(args, "pupil", None)
    return load_eye(
        args.eye if name is None else name,
        pupil_diameter_mm=None if pupil == "auto" else pupil,
        chromatic=getattr(args, "chromatic_mode", None),
    )


def add_pupil(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    *,
    required: bool = False,
    help: str = "viewing pupil diameter, mm (default: the eye's; at most its measured pupil)",
    auto: bool = False,
    default: float | None = None,
) -> None:
    """``--pupil MM`` (or ``--pupil auto`` with ``auto``: from the adapting luminance)."""
    parser.add_argument("--pupil", type=number_or_auto("a diameter in mm") if auto else float,
                        default=default, required=required, metavar="MM|auto" if auto else "MM",
                        help=help)


def add_pitch(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    *,
    default: float | None,
    default_text: str,
    of: str = "at the image centre",
) -> None:
    """``--pitch ARCMIN``, the pixel pitch ``of`` what is made (checked where it is used, by
    :func:`vrr.checks.pixel_pitch`, so that the refusal comes before any work)."""
    parser.add_argument("--pitch", type=float, default=default, metavar="ARCMIN",
                        help=f"pixel pitch {of}, arcmin (default {default_text})")


def number_or_auto(what: str) -> Callable[[str], float | str]:
    """An argparse ``type`` taking a number or ``'auto'``; ``what`` names the number."""

    def parse(text: str) -> float | str:
        if text == "auto":
            return text
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {what} or 'auto', got {text!r}") from None

    return parse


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
    """``-o/--output FILE`` whose suffix must be one of ``suffixes`` (checked by
    :func:`output_path`)."""
    metavar = "OUT" + "|OUT".join(suffixes)
    parser.add_argument("-o", "--output", required=required, metavar=metavar,
                        help=help or f"file to write ({', '.join(suffixes)})")


def output_path(
    text: str, suffixes: Sequence[str], *, option: str = "-o", inputs: Sequence[str] = ()
) -> Path:
    """The output path, once it is known to be writable, of a known format, and no input.

    Checked before any work starts: the suffix (the format follows it), that it is not a
    folder, that its folder exists and takes a new file, and that it is none of ``inputs``
    (an output never overwrites what the command reads).

    Raises
    ------
    ValueError
        Wrong suffix; a folder; one of the inputs.
    FileNotFoundError
        If the folder does not exist.
    PermissionError
        If the folder does not take a new file.
    """
    from vrr.io.atomic import check_output

    path = check_output(text, suffixes, name=option)
    for source in inputs:
        if _same_file(Path(source), path):
            raise ValueError(f"{option} {text!r} is the input {source!r}; write to another file "
                             f"(an output never overwrites its input)")
    folder = path.parent if str(path.parent) else Path(".")
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".vrr-probe-"):
            pass
    except OSError as exc:
        raise PermissionError(f"{option} {text!r}: cannot write in folder {str(folder)!r} "
                              f"({exc.strerror or exc})") from None
    return path


def _same_file(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
        return a.resolve() == b.resolve()
    except OSError:
        return False


#: Python parameter names and the flags that set them, for :func:`in_flags`.
PARAMETER_FLAGS = {
    "pitch_arcmin": "--pitch", "overscan_px": "--overscan", "pupil_diameter_mm": "--pupil",
    "focus_distance_m": "--focus", "step_dpt": "--step", "max_dpt": "--max-dpt",
    "exposure_ev": "--exposure", "stiles_crawford_rho": "--stiles-crawford",
    "depth_channel": "--depth-channel", "depth_kind": "--depth-kind",
    "depth_scale": "--depth-scale", "tone": "--tone", "method": "--method", "bits": "--bits",
    "width": "--width", "height": "--height", "spp": "--spp", "layers": "--layers",
    "layer": "--layer", "tolerance": "--tolerance", "uncovered": "--uncovered",
    "compositing": "--compositing", "seed": "--seed", "eye": "--eye",
}


def in_flags(message: str, parser: argparse.ArgumentParser | None) -> str:
    """A library message reworded for the command line: ``tone='reinhard'`` -> ``--tone reinhard``.

    Only names of :data:`PARAMETER_FLAGS` whose flag ``parser`` has are changed:
    ``name='value'`` and ``name=value`` become ``--flag value``, ``name=`` becomes ``--flag``,
    and a bare name with an underscore (``pitch_arcmin``) becomes its flag, unless it is a key
    of a file (dotted, quoted or in a ``# name = value`` comment line).
    """
    if parser is None:
        return message
    known = {flag for action in parser._actions for flag in action.option_strings}
    for name, flag in PARAMETER_FLAGS.items():
        if flag not in known:
            continue
        message = re.sub(rf"(?<![\w.-]){name}=(['\"]?)([^'\",;)\s]*)\1(?=[\s,;).]|$)",
                         lambda m, flag=flag: f"{flag} {m.group(2)}".rstrip(), message)
        if "_" in name:
            # a name quoted or after '# ' is a file's key, not a parameter: left as it is
            message = re.sub(rf"(?<![\w.'#-])(?<!# ){name}(?![\w=])", flag, message)
    return message


@contextlib.contextmanager
def warnings_as_lines(parser: argparse.ArgumentParser | None = None) -> Iterator[None]:
    """Within the block, each warning is one ``vrr: warning: ...`` line on stderr.

    With the command's ``parser`` the line speaks in its flags (:func:`in_flags`).
    """
    def show(message, category, filename, lineno, file=None, line=None) -> None:
        print(f"vrr: warning: {in_flags(str(message), parser)}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.showwarning = show
        yield
