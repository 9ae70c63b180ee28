"""The eyes a viewer may show: bundled presets, the files it was started with, and uploads.

The page names an eye by a key, never by a path: ``preset:NAME``, ``file:N`` (the N-th eye
file given on the command line) or ``upload:DIGEST``. Anything else is refused, so no request
can make the server read a file it was not started with (``../`` and absolute paths included).
An upload is at most :data:`MAX_UPLOAD_BYTES`, must be ``.toml`` or ``.csv``, and is parsed by
vrr's own checked reader (:func:`vrr.optics.eyefile.read_eye_file`) from a private temporary
folder; its errors name the uploaded file, not the temporary one.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import re
import tempfile
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from vrr.optics.eye import Eye, chromatic_mode

__all__ = ["EyeRegistry", "EyeChoice", "UnknownEyeError", "MAX_UPLOAD_BYTES", "UPLOAD_SUFFIXES",
           "MAX_UPLOADS"]

#: Largest eye file accepted from the page, bytes (a full 10th-order TOML is ~3 kB).
MAX_UPLOAD_BYTES = 64 * 1024
#: Eye file kinds vrr reads.
UPLOAD_SUFFIXES = (".toml", ".csv")
#: Uploaded eyes kept at once (the oldest goes first).
MAX_UPLOADS = 32

_FILENAME = re.compile(r"[A-Za-z0-9._ -]{1,80}")


class UnknownEyeError(KeyError):
    """An eye key that is neither a preset, a started-with file nor an upload."""

    def __str__(self) -> str:
        return str(self.args[0])


@dataclass(frozen=True)
class EyeChoice:
    """One eye the page can pick: its key, a label and the measured pupil (slider maximum)."""

    key: str
    label: str
    measured_pupil_mm: float
    pupil_mm: float  #: the eye's own viewing pupil (the slider's start)
    description: str


class EyeRegistry:
    """Presets, command-line eye files and uploads, looked up by key (thread-safe)."""

    def __init__(self, started: Sequence[str | os.PathLike[str]] = ()) -> None:
        from vrr.optics.eyefile import load_eye
        from vrr.resources import preset_names

        self._lock = threading.Lock()
        self._eyes: dict[str, Eye] = {}
        self._uploads: list[str] = []
        for name in preset_names():
            self._eyes[f"preset:{name}"] = load_eye(name)
        #: the keys of the eyes named on the command line (preset names or files), in order
        self.started_keys: list[str] = []
        for n, name_or_path in enumerate(started):
            key = f"preset:{name_or_path}"
            if key not in self._eyes:
                # a command-line file is read (and refused) before the server starts
                key = f"file:{n}"
                self._eyes[key] = load_eye(name_or_path)
            self.started_keys.append(key)
        self._folder = tempfile.TemporaryDirectory(prefix="vrr-view-eyes-")

    def choices(self) -> list[EyeChoice]:
        """Every eye the page may pick, presets first."""
        with self._lock:
            items = list(self._eyes.items())
        return [_choice(key, eye) for key, eye in items]

    def eye(self, key: str, *, pupil_diameter_mm: float | None = None,
            chromatic: str | None = None) -> Eye:
        """The eye of ``key`` with the viewing pupil and chromatic mode asked for.

        Raises
        ------
        UnknownEyeError
            For a key that names no eye (a path, ``../``, an expired upload).
        ValueError
            For a pupil larger than the measured one or an unknown chromatic mode.
        """
        with self._lock:
            eye = self._eyes.get(str(key))
        if eye is None:
            raise UnknownEyeError(
                f"unknown eye {str(key)[:80]!r}: pick a preset, an eye file the viewer was "
                f"started with, or upload one (eyes are never read from paths on the page)")
        changes = {}
        if pupil_diameter_mm is not None:
            changes["pupil_diameter_mm"] = pupil_diameter_mm
        if chromatic is not None:
            changes["chromatic"] = chromatic_mode(chromatic)
        return dataclasses.replace(eye, **changes) if changes else eye

    def upload(self, filename: str, data: bytes) -> EyeChoice:
        """Read an uploaded eye file and keep it; its choice (key ``upload:DIGEST``).

        Raises
        ------
        ValueError
            For a file over :data:`MAX_UPLOAD_BYTES`, a name without ``.toml``/``.csv`` or with
            other characters than letters, digits, ``._ -``, or any error of vrr's eye file
            reader (naming the uploaded file's field).
        """
        from vrr.optics.eyefile import read_eye_file

        if len(data) > MAX_UPLOAD_BYTES:
            raise ValueError(f"eye file {filename[:80]!r} is {len(data)} bytes; at most "
                             f"{MAX_UPLOAD_BYTES} are accepted")
        name = Path(str(filename)).name
        if not _FILENAME.fullmatch(name):
            raise ValueError(f"eye file name {str(filename)[:80]!r} must be letters, digits, "
                             f"'._ -' (at most 80)")
        suffix = Path(name).suffix.lower()
        if suffix not in UPLOAD_SUFFIXES:
            raise ValueError(f"eye file {name!r} must end in {' or '.join(UPLOAD_SUFFIXES)}")
        digest = hashlib.sha256(data).hexdigest()[:16]
        # the reader names the eye after the file's stem: keep the user's name in a folder
        # of its own under the private temporary folder
        folder = Path(self._folder.name) / digest
        folder.mkdir(exist_ok=True)
        path = folder / name
        path.write_bytes(data)
        try:
            eye = read_eye_file(path)
        except ValueError as exc:
            raise ValueError(str(exc).replace(str(path), name)) from None
        finally:
            path.unlink(missing_ok=True)
        key = f"upload:{digest}"
        with self._lock:
            self._eyes[key] = eye
            if key in self._uploads:
                self._uploads.remove(key)
            self._uploads.append(key)
            while len(self._uploads) > MAX_UPLOADS:
                self._eyes.pop(self._uploads.pop(0), None)
        return _choice(key, eye)

    def close(self) -> None:
        """Remove the uploads' temporary folder."""
        self._folder.cleanup()


def _choice(key: str, eye: Eye) -> EyeChoice:
    return EyeChoice(key, _label(key, eye), eye.wavefront.pupil_diameter_mm,
                     eye.pupil_diameter_mm, _description(eye))


def _label(key: str, eye: Eye) -> str:
    kind = key.split(":", 1)[0]
    name = eye.name or key
    return name if kind == "preset" else f"{name} ({'file' if kind == 'file' else 'uploaded'})"


def _description(eye: Eye) -> str:
    focusing = eye.focusing
    if focusing == "natural" and math.isfinite(eye.amplitude_dpt):
        focusing += f", accommodation up to {eye.amplitude_dpt:.2g} D"
    return (f"{eye.wavefront.pupil_diameter_mm:g} mm measured pupil, refraction "
            f"{round(eye.refraction_dpt, 2) + 0.0:+.2f} D, {focusing} focusing, chromatic "
            f"{eye.chromatic}")
