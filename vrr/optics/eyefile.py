"""Eye files (TOML), aberrometer CSV, and the bundled presets (``vrr/data/eyes/``).

TOML schema (every key below; any other key is an error)::

    name = "my eye"                 # optional label
    description = "..."             # optional
    [wavefront]                     # either this table ...
    pupil_diameter_mm = 6.0         # required, > 0
    wavelength_nm = 555             # optional, default 555
    coefficients_um = { "4" = 0.12, "12" = 0.05 }   # ANSI j -> micrometres
    [prescription]                  # ... or this one (not both)
    sphere_dpt = -2.0               # required
    cylinder_dpt = 0.0              # optional
    axis_deg = 0.0                  # optional, 0-180
    vertex_distance_mm = 12.0       # optional, default 0
    pupil_diameter_mm = 5.0         # required
    wavelength_nm = 555             # optional
    [eye]                           # optional
    pupil_diameter_mm = 4.0         # viewing pupil, <= the measured one
    focusing = "natural"            # "ideal" (default) or "natural"
    age_years = 30
    accommodation_amplitude_dpt = 8.0
    stiles_crawford_rho = 0.05      # mm^-2
    chromatic = "luminance"         # "luminance" (default), "retinal" or "none"; true = "retinal"
    pigmentation = 0.5              # CIE 146 ocular pigmentation p, 0-1.5 (default 0.5)
    straylight_log_s = 1.4          # measured straylight parameter log s (vrr.optics.scatter)

Aberrometer CSV (read by :func:`vrr.io.csv_table.read_csv_table`): one ``j,coefficient_um`` row
per mode (a header row naming the columns is allowed; extra columns are ignored; ``mean_um`` is
accepted for population tables), ``#`` comments, and the pupil either in a comment line
``# pupil_diameter_mm = 6.0`` (likewise ``# wavelength_nm = 555``) or given as an argument.

Errors name the file and the field (``eye.toml: wavefront.pupil_diameter_mm must be a finite
number > 0, got -6``), with the wording of :mod:`vrr.checks`.
"""

from __future__ import annotations

import dataclasses
import os
import re
import tomllib
from pathlib import Path
from typing import Any

from vrr.checks import finite, non_negative, one_of, positive, pupil_diameter
from vrr.io.csv_table import read_csv_table
from vrr.optics import zernike as zk
from vrr.optics.chromatic import WAVELENGTH_RANGE_NM
from vrr.optics.eye import FOCUSING_MODES, Eye, chromatic_mode
from vrr.optics.wavefront import MAX_ORDER, Wavefront
from vrr.resources import preset_names, presets_dir

__all__ = ["read_eye_file", "load_eye", "preset_names", "eye_to_toml", "write_eye_file"]

_TOP_KEYS = {"name", "description", "wavefront", "prescription", "eye"}
_WAVEFRONT_KEYS = {"pupil_diameter_mm", "wavelength_nm", "coefficients_um"}
_PRESCRIPTION_KEYS = {
    "sphere_dpt", "cylinder_dpt", "axis_deg", "vertex_distance_mm", "pupil_diameter_mm",
    "wavelength_nm",
}
_EYE_KEYS = {
    "pupil_diameter_mm", "focusing", "age_years", "accommodation_amplitude_dpt",
    "stiles_crawford_rho", "chromatic", "pigmentation", "straylight_log_s",
}
_MAX_J = zk.num_terms(MAX_ORDER) - 1
#: Largest coefficient an eye file may hold, µm: ten times the defocus of a -30 D eye over a
#: 10 mm pupil (108 µm); beyond it a value is a unit slip (nm, mm), not an eye.
MAX_COEFFICIENT_UM = 1000.0


def load_eye(
    name_or_path: str | Path,
    *,
    pupil_diameter_mm: float | None = None,
    chromatic: str | bool | None = None,
) -> Eye:
    """An :class:`Eye` from a preset name or a file path (TOML or CSV).

    ``chromatic`` (``"luminance"``, ``"retinal"``, ``"none"``; default the file's) overrides
    how the eye's chromatic aberration is shown (:mod:`vrr.optics.eye`).
    """
    if chromatic is not None:
        mode = chromatic_mode(chromatic)
        return dataclasses.replace(
            load_eye(name_or_path, pupil_diameter_mm=pupil_diameter_mm), chromatic=mode
        )
    if pupil_diameter_mm is not None:
        pupil_diameter_mm = pupil_diameter(pupil_diameter_mm, "pupil_diameter_mm")
    text = str(name_or_path)
    path = Path(text)
    if path.suffix.lower() in (".toml", ".csv") or os.sep in text or path.exists():
        if not path.exists():
            raise FileNotFoundError(f"eye file {text!r} does not exist")
        return read_eye_file(path, pupil_diameter_mm=pupil_diameter_mm)
    preset = presets_dir() / f"{text}.toml"
    if not preset.exists():
        names = ", ".join(preset_names()) or f"(none found in {presets_dir()})"
        raise ValueError(f"unknown eye {text!r}: give a preset name ({names}) or an eye file path")
    return read_eye_file(preset, pupil_diameter_mm=pupil_diameter_mm)


def read_eye_file(path: str | Path, *, pupil_diameter_mm: float | None = None) -> Eye:
    """Read an eye from TOML or aberrometer CSV.

    ``pupil_diameter_mm`` is the measured pupil for a CSV without one in its header; for TOML
    it overrides the viewing pupil of the ``[eye]`` table.

    Raises
    ------
    ValueError
        Naming the file and the field, for every malformed input.
    """
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"eye file {str(path)!r} is a folder; give a .toml or .csv eye file "
                         f"in it, or a preset name")
    if not path.is_file():
        raise FileNotFoundError(f"eye file {str(path)!r} does not exist")
    if path.suffix.lower() == ".csv":
        return _read_csv(path, pupil_diameter_mm)
    return _read_toml(path, pupil_diameter_mm)


# --------------------------------------------------------------------------- TOML
def _fail(path: Path, field: str, message: str) -> ValueError:
    return ValueError(f"{path}: {field}: {message}")


def _number(path: Path, table: dict[str, Any], key: str, where: str, *, required: bool = False,
            minimum: float | None = None, strict: bool = True, default: Any = None) -> Any:
    """A number from a TOML table, checked by :mod:`vrr.checks` (``minimum`` is 0 or None)."""
    field = f"{where}.{key}" if where else key
    if key not in table:
        if required:
            raise _fail(path, field, "is required")
        return default
    check = finite if minimum is None else (positive if strict else non_negative)
    try:
        return check(table[key], field)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def _check_keys(path: Path, table: Any, allowed: set[str], where: str) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise _fail(path, where, f"must be a table, got {table!r}")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise _fail(
            path, f"{where}.{unknown[0]}" if where else unknown[0],
            f"unknown key; allowed keys: {', '.join(repr(k) for k in sorted(allowed))}",
        )
    return table


def _read_toml(path: Path, viewing_pupil_mm: float | None) -> Eye:
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: not a valid TOML eye file: {exc}") from None
    _check_keys(path, data, _TOP_KEYS, "")
    has_w, has_p = "wavefront" in data, "prescription" in data
    if has_w == has_p:
        raise _fail(path, "wavefront/prescription",
                    "give exactly one of [wavefront] or [prescription]")
    if has_w:
        wavefront = _toml_wavefront(
            path, _check_keys(path, data["wavefront"], _WAVEFRONT_KEYS, "wavefront"))
    else:
        wavefront = _toml_prescription(
            path, _check_keys(path, data["prescription"], _PRESCRIPTION_KEYS, "prescription")
        )
    eye_table = _check_keys(path, data.get("eye", {}), _EYE_KEYS, "eye")
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise _fail(path, key, f"must be a string, got {data[key]!r}")
    return _make_eye(path, wavefront, eye_table, data.get("name", path.stem), viewing_pupil_mm)


def _toml_wavefront(path: Path, table: dict[str, Any]) -> Wavefront:
    pupil = _pupil(path, table, "wavefront", required=True)
    wavelength = _wavelength(path, table, "wavefront")
    raw = table.get("coefficients_um", {})
    if not isinstance(raw, dict):
        raise _fail(path, "wavefront.coefficients_um", "must be a table of ANSI j = micrometres")
    coefficients: dict[int, float] = {}
    for key in raw:
        field = f"wavefront.coefficients_um.{key}"
        if not re.fullmatch(r"\d+", str(key).strip()):
            raise _fail(path, field, "keys must be ANSI indices j (whole numbers >= 0)")
        j = int(key)
        if j > _MAX_J:
            raise _fail(path, field, f"j out of range: at most {_MAX_J} (radial order {MAX_ORDER})")
        coefficients[j] = _coefficient(path, field, _number(path, raw, key,
                                                            "wavefront.coefficients_um"))
    return Wavefront(coefficients, pupil, wavelength)


def _pupil(path: Path, table: dict[str, Any], where: str, *, required: bool = False):
    """``where.pupil_diameter_mm``, a human pupil (:func:`vrr.checks.pupil_diameter`)."""
    pupil = _number(path, table, "pupil_diameter_mm", where, required=required, minimum=0.0)
    if pupil is None:
        return None
    try:
        return pupil_diameter(pupil, f"{where}.pupil_diameter_mm")
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def _wavelength(path: Path, table: dict[str, Any], where: str) -> float:
    """``where.wavelength_nm`` (default 555), within the chromatic eye's range."""
    wavelength = _number(path, table, "wavelength_nm", where, minimum=0.0, default=555.0)
    low, high = WAVELENGTH_RANGE_NM
    if not low <= wavelength <= high:
        raise _fail(path, f"{where}.wavelength_nm" if where else "wavelength_nm",
                    f"must lie in [{low:g}, {high:g}] nm (visible light), got {wavelength!r}")
    return wavelength


def _coefficient(path: Path, field: str, value: float) -> float:
    """A coefficient within :data:`MAX_COEFFICIENT_UM`."""
    if abs(value) > MAX_COEFFICIENT_UM:
        raise _fail(path, field, f"must lie within ±{MAX_COEFFICIENT_UM:g} µm, got {value!r} "
                                 f"(a -30 D eye over a 10 mm pupil has c(2,0) = 108 µm)")
    return value


def _toml_prescription(path: Path, table: dict[str, Any]) -> Wavefront:
    where = "prescription"
    sphere = _number(path, table, "sphere_dpt", where, required=True)
    cylinder = _number(path, table, "cylinder_dpt", where, default=0.0)
    axis = _number(path, table, "axis_deg", where, default=0.0)
    if not 0.0 <= axis <= 180.0:
        raise _fail(path, f"{where}.axis_deg", f"must lie in [0, 180], got {axis!r}")
    vertex = _number(path, table, "vertex_distance_mm", where, minimum=0.0, strict=False,
                     default=0.0)
    pupil = _pupil(path, table, where, required=True)
    wavelength = _wavelength(path, table, where)
    try:
        return Wavefront.from_prescription(
            sphere, cylinder, axis, pupil_diameter_mm=pupil, vertex_distance_mm=vertex,
            wavelength_nm=wavelength,
        )
    except ValueError as exc:
        raise _fail(path, where, str(exc)) from None


def _make_eye(path: Path, wavefront: Wavefront, table: dict[str, Any], name: str,
              viewing_pupil_mm: float | None) -> Eye:
    where = "eye"
    pupil = _pupil(path, table, where)
    if viewing_pupil_mm is not None:
        # the caller's pupil (--pupil), not the file's: its messages name the parameter
        pupil = viewing_pupil_mm
    # every field is read (and its message made) here, so Eye's own checks name the file once
    numbers = {key: _number(path, table, key, "eye", minimum=0.0, strict=False)
               for key in ("age_years", "accommodation_amplitude_dpt", "pigmentation")}
    numbers["straylight_log_s"] = _number(path, table, "straylight_log_s", "eye")
    rho = _number(path, table, "stiles_crawford_rho", "eye", minimum=0.0, strict=False,
                  default=0.0)
    try:
        focusing = one_of(table.get("focusing", "ideal"), "eye.focusing", FOCUSING_MODES)
        chromatic = chromatic_mode(table.get("chromatic", "luminance"), "eye.chromatic")
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    try:
        return Eye(wavefront, pupil_diameter_mm=pupil, focusing=focusing, **numbers,
                   stiles_crawford_rho=rho, chromatic=chromatic, name=name)
    except ValueError as exc:
        raise ValueError(f"{path}: {_in_file(str(exc), viewing_pupil_mm is not None)}") from None


def _in_file(text: str, caller_pupil: bool) -> str:
    """An :class:`Eye` message in the file's terms: ``age_years ...`` is ``eye.age_years ...``
    (but a pupil the caller gave keeps its parameter's name), any other is about ``[eye]``."""
    field = text.split(" ", 1)[0]
    if field == "pupil_diameter_mm" and caller_pupil:
        return text
    return f"eye.{text}" if field in _EYE_KEYS else f"eye: {text}"


# --------------------------------------------------------------------------- CSV
def _read_csv(path: Path, pupil_diameter_mm: float | None) -> Eye:
    table = read_csv_table(path, what="coefficient", columns="j,coefficient_um")
    header: dict[str, float] = {}
    for number, text in table.comments:
        match = re.fullmatch(r"(pupil_diameter_mm|wavelength_nm)\s*[=:,]\s*(\S+)", text)
        if match:
            header[match.group(1)] = table.number(number, match.group(2), match.group(1))
    j_col, c_col = 0, 1
    if table.header is not None:
        j_col = table.column(("j", "ansi_j"))
        if j_col is None:
            raise ValueError(
                f"{path}: header row must name a 'j' column, got {list(table.header)!r}")
        c_col = table.column(("coefficient_um", "mean_um", "c_um", "value_um"))
        if c_col is None:
            raise ValueError(
                f"{path}: header row must name a 'coefficient_um' column, "
                f"got {list(table.header)!r}"
            )
    if not table.rows:
        raise ValueError(f"{path}: no coefficient rows (expected 'j,coefficient_um' lines)")
    coefficients: dict[int, float] = {}
    for number, cells in table.rows:
        if len(cells) <= max(j_col, c_col):
            raise ValueError(
                f"{path}: line {number}: expected 'j,coefficient_um', got {list(cells)!r}")
        j_text = cells[j_col]
        if not re.fullmatch(r"\d+", j_text):
            raise ValueError(
                f"{path}: line {number}: j must be a whole number >= 0, got {j_text!r}")
        j = int(j_text)
        if j > _MAX_J:
            raise ValueError(f"{path}: line {number}: j out of range: at most {_MAX_J}")
        if j in coefficients:
            raise ValueError(f"{path}: line {number}: j = {j} given twice")
        coefficients[j] = _coefficient(path, f"line {number}: coefficient_um",
                                       table.number(number, cells[c_col], "coefficient_um"))
    pupil = header.get("pupil_diameter_mm", pupil_diameter_mm)
    if pupil is None:
        raise ValueError(
            f"{path}: no measured pupil: add the line '# pupil_diameter_mm = 6.0' (with the "
            f"aberrometer's pupil) to the file, or give it as pupil_diameter_mm=6.0"
        )
    try:
        pupil = pupil_diameter(pupil, "pupil_diameter_mm")
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    wavelength = _wavelength(path, header, "")
    try:
        return Eye(Wavefront(coefficients, pupil, wavelength), name=path.stem)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


# --------------------------------------------------------------------------- writing
def _toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(float(value)) if isinstance(value, float) else str(value)
    return '"' + str(value).replace("\\", "\\\\").replace('"', '\\"') + '"'


def eye_to_toml(
    eye_or_wavefront: Eye | Wavefront, *, name: str | None = None, description: str | None = None
) -> str:
    """TOML text of an eye file (schema in the module notes) for an Eye or a Wavefront.

    Every non-zero coefficient is written with full float precision, so reading the text back
    gives the same wavefront exactly.
    """
    if isinstance(eye_or_wavefront, Eye):
        eye, wavefront = eye_or_wavefront, eye_or_wavefront.wavefront
    elif isinstance(eye_or_wavefront, Wavefront):
        eye, wavefront = None, eye_or_wavefront
    else:
        raise ValueError(f"expected an Eye or a Wavefront, got {type(eye_or_wavefront).__name__}")
    lines = []
    label = name if name is not None else (eye.name if eye is not None and eye.name else None)
    if label:
        lines.append(f"name = {_toml_value(label)}")
    if description:
        lines.append(f"description = {_toml_value(description)}")
    coefficients = ", ".join(
        f'"{j}" = {float(c)!r}' for j, c in enumerate(wavefront.coefficients_um) if c != 0.0
    )
    lines += [
        "",
        "[wavefront]",
        f"pupil_diameter_mm = {wavefront.pupil_diameter_mm!r}",
        f"wavelength_nm = {wavefront.wavelength_nm!r}",
        f"coefficients_um = {{ {coefficients} }}" if coefficients else "coefficients_um = {}",
    ]
    if eye is not None:
        lines += ["", "[eye]"]
        if eye.pupil_diameter_mm != wavefront.pupil_diameter_mm:
            lines.append(f"pupil_diameter_mm = {eye.pupil_diameter_mm!r}")
        lines.append(f"focusing = {_toml_value(eye.focusing)}")
        for key in ("age_years", "accommodation_amplitude_dpt", "pigmentation",
                    "straylight_log_s"):
            if getattr(eye, key) is not None:
                lines.append(f"{key} = {getattr(eye, key)!r}")
        lines.append(f"stiles_crawford_rho = {eye.stiles_crawford_rho!r}")
        lines.append(f"chromatic = {_toml_value(eye.chromatic)}")
    return "\n".join(lines) + "\n"


def write_eye_file(
    eye_or_wavefront: Eye | Wavefront,
    path: str | Path,
    *,
    name: str | None = None,
    description: str | None = None,
) -> Path:
    """Write an eye TOML file atomically (a failed write leaves any existing file intact)."""
    from vrr.io.atomic import atomic_path

    text = eye_to_toml(eye_or_wavefront, name=name, description=description)
    target = Path(path)
    with atomic_path(target) as temp:
        temp.write_text(text, encoding="utf-8")
    return target
