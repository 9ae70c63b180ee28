"""The sweep spec: a TOML file naming inputs × eyes × pupils × focus distances, every key checked.

::

    inputs = ["road.exr"]                      # vrr render EXRs (relative to the spec file)
    eyes = ["emmetrope", "myope-2d", "pop/"]   # presets, eye files, or folders of eye files
    focus = [1.0, "inf", "20/160"]             # metres, "inf", or target names in the EXRs
    pupils_mm = [3.0, 5.0, "auto"]             # optional; default each eye's own pupil
    format = "png"                             # optional, "png" (default) or "exr"

Any other key is an error naming it. Paths are relative to the spec file's folder (or to the
``base_dir`` given to :meth:`SweepSpec.from_dict`). An ``eyes`` entry is a folder when it ends
in ``/`` or names an existing folder (every ``*.toml`` and ``*.csv`` in it, sorted by name); a
file when it ends in ``.toml``/``.csv`` or contains a path separator; else a preset name.
Target names are checked against each input when the sweep is planned
(:mod:`vrr.sweeps.tasks`), where the file contents are read. A pupil ``"auto"`` is
``--pupil auto``'s (:func:`vrr.optics.pupil_size.adapted_pupil`): Watson & Yellott's for each
input's mean luminance (an input in cd/m², as ``vrr render night-road`` writes) and each eye's
age, to 0.01 mm; its frames go in that pupil's folder.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vrr.checks import one_of, positive
from vrr.resources import preset_names

__all__ = ["FORMATS", "SPEC_KEYS", "EyeSource", "SweepSpec", "read_spec"]

#: Output formats of the frames.
FORMATS = ("png", "exr")
#: The keys a spec may hold (``inputs``, ``eyes`` and ``focus`` are required).
SPEC_KEYS = ("inputs", "eyes", "focus", "pupils_mm", "format")
#: The ``pupils_mm`` entry that takes each input's adapted pupil (module notes).
AUTO_PUPIL = "auto"
_REQUIRED = ("inputs", "eyes", "focus")
_EYE_SUFFIXES = (".toml", ".csv")


@dataclass(frozen=True)
class EyeSource:
    """One eye of a sweep: its label (the frame folder) and a preset name or file path."""

    label: str
    source: str  #: a preset name or an absolute file path, as :func:`vrr.load_eye` takes it
    entry: str  #: the ``eyes`` entry it came from (for messages)


@dataclass(frozen=True)
class SweepSpec:
    """A checked sweep spec (module notes); build it with :func:`read_spec` or :meth:`from_dict`.

    Attributes
    ----------
    inputs : tuple of Path
        The input EXRs, absolute.
    eyes : tuple of EyeSource
        Every eye, folders expanded, labels unique.
    focus : tuple of float or str
        Distances in metres (``inf`` allowed) and target names, in the spec's order.
    pupils_mm : tuple of float or "auto", or None
        Viewing pupils, mm, or ``"auto"`` (module notes); None for each eye's own.
    format : {"png", "exr"}
    """

    inputs: tuple[Path, ...]
    eyes: tuple[EyeSource, ...]
    focus: tuple[float | str, ...]
    pupils_mm: tuple[float | str, ...] | None
    format: str

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], base_dir: str | os.PathLike[str] = ".",
                  *, where: str = "spec") -> SweepSpec:
        """Check a spec's table (as TOML gives it); paths are relative to ``base_dir``.

        Raises
        ------
        ValueError
            Naming the key (``spec: eyes[2]: ...``) for an unknown or missing key, a wrong
            type, an empty list, a bad value or a duplicate.
        FileNotFoundError
            For an input, eye file or eye folder that does not exist.
        """
        if not isinstance(data, Mapping):
            raise ValueError(f"{where}: must be a table of {', '.join(SPEC_KEYS)}")
        unknown = sorted(set(data) - set(SPEC_KEYS))
        if unknown:
            raise ValueError(f"{where}: unknown key {unknown[0]!r}; allowed keys: "
                             f"{', '.join(SPEC_KEYS)}")
        for key in _REQUIRED:
            if key not in data:
                raise ValueError(f"{where}: {key} is required")
        base = Path(base_dir).resolve()
        inputs = tuple(_input(base, text, f"{where}: inputs[{i}]")
                       for i, text in enumerate(_list(data, "inputs", where)))
        _unique([p.stem for p in inputs], [str(p) for p in inputs], f"{where}: inputs",
                "input files share the name")
        eyes = tuple(e for i, text in enumerate(_list(data, "eyes", where))
                     for e in _eyes(base, text, f"{where}: eyes[{i}]"))
        _unique([e.label for e in eyes], [e.source for e in eyes], f"{where}: eyes",
                "eyes share the label")
        focus = tuple(_focus(value, f"{where}: focus[{i}]")
                      for i, value in enumerate(_list(data, "focus", where, strings=False)))
        _unique([focus_label(f) for f in focus], [repr(f) for f in focus], f"{where}: focus",
                "focus values share the file name")
        pupils = None
        if "pupils_mm" in data:
            pupils = tuple(positive(v, f"{where}: pupils_mm[{i}]") if not isinstance(v, str)
                           else v if v == AUTO_PUPIL else _fail(
                               f"{where}: pupils_mm[{i}]", f"must be a number or 'auto', got {v!r}")
                           for i, v in enumerate(_list(data, "pupils_mm", where, strings=False)))
            _unique([pupil_label(p) for p in pupils], [repr(p) for p in pupils],
                    f"{where}: pupils_mm", "pupils share the folder name")
        fmt = one_of(data.get("format", "png"), f"{where}: format", FORMATS)
        return cls(inputs, eyes, focus, pupils, fmt)


def read_spec(path: str | os.PathLike[str]) -> SweepSpec:
    """Read and check a sweep spec TOML file (paths in it are relative to its folder).

    Raises
    ------
    FileNotFoundError
        If the file (or an input or eye it names) does not exist.
    ValueError
        If it is not TOML, or for any bad key (named, with the file).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"sweep spec {str(path)!r} does not exist")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: not a valid TOML sweep spec: {exc}") from None
    return SweepSpec.from_dict(data, path.parent, where=str(path))


# ------------------------------------------------------------------------------ labels
def safe_name(text: str) -> str:
    """``text`` as one path component: characters other than ``A-Za-z0-9._+-`` become ``_``."""
    name = "".join(c if c.isascii() and (c.isalnum() or c in "._+-") else "_" for c in text)
    return name if name.strip(".") else "_" + name


def focus_label(focus: float | str) -> str:
    """File stem of a focus value: ``1m``, ``0.45m``, ``inf``, or the target name (``20_160``)."""
    if isinstance(focus, str):
        return safe_name(focus)
    return "inf" if math.isinf(focus) else f"{focus:g}m"


def pupil_label(pupil_mm: float | str) -> str:
    """Folder name of a pupil: ``3mm``, ``2.5mm`` (``auto`` before it is chosen)."""
    return pupil_mm if pupil_mm == AUTO_PUPIL else f"{pupil_mm:g}mm"


# ------------------------------------------------------------------------------ checks
def _fail(field: str, message: str) -> Any:
    raise ValueError(f"{field}: {message}")


def _list(data: Mapping[str, Any], key: str, where: str, *, strings: bool = True) -> list:
    value = data[key]
    kind = "strings" if strings else "values"
    if not isinstance(value, list) or not value:
        _fail(f"{where}: {key}", f"must be a non-empty list of {kind}, got {value!r}")
    if strings:
        for i, item in enumerate(value):
            if not isinstance(item, str) or not item.strip():
                _fail(f"{where}: {key}[{i}]", f"must be a non-empty string, got {item!r}")
    return value


def _unique(labels: list[str], sources: list[str], field: str, what: str) -> None:
    seen: dict[str, str] = {}
    for label, source in zip(labels, sources, strict=True):
        if label in seen:
            _fail(field, f"{what} {label!r} ({seen[label]} and {source}); rename one")
        seen[label] = source


def _input(base: Path, text: str, field: str) -> Path:
    path = (base / text).resolve()
    if not path.is_file():
        raise FileNotFoundError(f"{field}: input {text!r} does not exist (looked for {path})")
    return path


def _eyes(base: Path, text: str, field: str) -> list[EyeSource]:
    path = base / text
    if text.endswith(("/", os.sep)) or path.is_dir():
        if not path.is_dir():
            raise FileNotFoundError(f"{field}: eye folder {text!r} does not exist")
        files = sorted(p for p in path.iterdir()
                       if p.is_file() and p.suffix.lower() in _EYE_SUFFIXES)
        if not files:
            _fail(field, f"eye folder {text!r} holds no .toml or .csv eye files")
        return [EyeSource(safe_name(p.stem), str(p.resolve()), text) for p in files]
    if path.suffix.lower() in _EYE_SUFFIXES or "/" in text or os.sep in text:
        if not path.is_file():
            raise FileNotFoundError(f"{field}: eye file {text!r} does not exist")
        return [EyeSource(safe_name(path.stem), str(path.resolve()), text)]
    if text not in preset_names():
        _fail(field, f"unknown eye {text!r}: give a preset ({', '.join(preset_names())}), "
                     "an eye file or a folder of eye files")
    return [EyeSource(text, text, text)]


def _focus(value: object, field: str) -> float | str:
    if isinstance(value, str):
        text = value.strip()
        if not text:
            _fail(field, "must be metres, 'inf' or a target name, got ''")
        return math.inf if text.lower() in ("inf", "infinity") else text
    return positive(value, field, allow_inf=True)
