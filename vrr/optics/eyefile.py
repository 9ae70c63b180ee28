"""Eye files (TOML), aberrometer CSV, and the bundled presets in ``assets/eyes/``.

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
    chromatic = true

Aberrometer CSV: one ``j,coefficient_um`` row per mode (a header row naming the columns is
allowed; extra columns are ignored), ``#`` comments, and the pupil either in a comment line
``# pupil_diameter_mm = 6.0`` (likewise ``# wavelength_nm = 555``) or given as an argument.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
import tomllib
from pathlib import Path
from typing import Any

from vrr.optics.eye import FOCUSING_MODES, Eye
from vrr.optics.wavefront import MAX_ORDER, Wavefront
from vrr.optics import zernike as zk

__all__ = [
    "read_eye_file", "load_eye", "preset_names", "presets_dir", "eye_to_toml", "write_eye_file",
]

_TOP_KEYS = {"name", "description", "wavefront", "prescription", "eye"}
_WAVEFRONT_KEYS = {"pupil_diameter_mm", "wavelength_nm", "coefficients_um"}
_PRESCRIPTION_KEYS = {
    "sphere_dpt", "cylinder_dpt", "axis_deg", "vertex_distance_mm", "pupil_diameter_mm",
    "wavelength_nm",
}
_EYE_KEYS = {
    "pupil_diameter_mm", "focusing", "age_years", "accommodation_amplitude_dpt",
    "stiles_crawford_rho", "chromatic",
}
_MAX_J = zk.num_terms(MAX_ORDER) - 1


def presets_dir() -> Path:
    """Folder of the bundled eye presets (``$VRR_ASSETS/eyes`` or the repository's ``assets``)."""
    root = os.environ.get("VRR_ASSETS")
    base = Path(root) if root else Path(__file__).resolve().parents[2] / "assets"
    return base / "eyes"


def preset_names() -> list[str]:
    """Names of the bundled presets."""
    folder = presets_dir()
    return sorted(p.stem for p in folder.glob("*.toml")) if folder.is_dir() else []


def load_eye(name_or_path: str | Path, *, pupil_diameter_mm: float | None = None) -> Eye:
    """An :class:`Eye` from a preset name or a file path (TOML or CSV)."""
    text = str(name_or_path)
    path = Path(text)
    if path.suffix.lower() in (".toml", ".csv") or os.sep in text or path.exists():
        if not path.exists():
            raise FileNotFoundError(f"eye file {text!r} does not exist")
        return read_eye_file(path, pupil_diameter_mm=pupil_diameter_mm)
    preset = presets_dir() / f"{text}.toml"
    if not preset.exists():
        names = ", ".join(preset_names()) or "(none found in " + str(presets_dir()) + ")"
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
    field = f"{where}.{key}" if where else key
    if key not in table:
        if required:
            raise _fail(path, field, "is required")
        return default
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(path, field, f"must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise _fail(path, field, f"must be finite, got {value!r}")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        raise _fail(path, field, f"must be {'>' if strict else '>='} {minimum:g}, got {value!r}")
    return value


def _check_keys(path: Path, table: Any, allowed: set[str], where: str) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise _fail(path, where, f"must be a table, got {table!r}")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise _fail(
            path, f"{where}.{unknown[0]}" if where else unknown[0],
            f"unknown key; allowed keys: {', '.join(sorted(allowed))}",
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
        raise _fail(path, "wavefront/prescription", "give exactly one of [wavefront] or [prescription]")
    if has_w:
        wavefront = _toml_wavefront(path, _check_keys(path, data["wavefront"], _WAVEFRONT_KEYS, "wavefront"))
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
    pupil = _number(path, table, "pupil_diameter_mm", "wavefront", required=True, minimum=0.0)
    wavelength = _number(path, table, "wavelength_nm", "wavefront", minimum=0.0, default=555.0)
    raw = table.get("coefficients_um", {})
    if not isinstance(raw, dict):
        raise _fail(path, "wavefront.coefficients_um", "must be a table of ANSI j = micrometres")
    coefficients: dict[int, float] = {}
    for key, value in raw.items():
        field = f"wavefront.coefficients_um.{key}"
        if not re.fullmatch(r"\d+", str(key).strip()):
            raise _fail(path, field, "keys must be ANSI indices j (whole numbers >= 0)")
        j = int(key)
        if j > _MAX_J:
            raise _fail(path, field, f"j out of range: at most {_MAX_J} (radial order {MAX_ORDER})")
        coefficients[j] = _number(path, raw, key, "wavefront.coefficients_um")
    return Wavefront(coefficients, pupil, wavelength)


def _toml_prescription(path: Path, table: dict[str, Any]) -> Wavefront:
    where = "prescription"
    sphere = _number(path, table, "sphere_dpt", where, required=True)
    cylinder = _number(path, table, "cylinder_dpt", where, default=0.0)
    axis = _number(path, table, "axis_deg", where, default=0.0)
    if not 0.0 <= axis <= 180.0:
        raise _fail(path, f"{where}.axis_deg", f"must lie in [0, 180], got {axis!r}")
    vertex = _number(path, table, "vertex_distance_mm", where, minimum=0.0, strict=False, default=0.0)
    pupil = _number(path, table, "pupil_diameter_mm", where, required=True, minimum=0.0)
    wavelength = _number(path, table, "wavelength_nm", where, minimum=0.0, default=555.0)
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
    pupil = _number(path, table, "pupil_diameter_mm", where, minimum=0.0)
    if viewing_pupil_mm is not None:
        pupil = viewing_pupil_mm
    if pupil is not None and pupil > wavefront.pupil_diameter_mm * (1 + 1e-12):
        raise _fail(
            path, "eye.pupil_diameter_mm",
            f"viewing pupil {pupil:g} mm is larger than the measured {wavefront.pupil_diameter_mm:g} mm",
        )
    focusing = table.get("focusing", "ideal")
    if focusing not in FOCUSING_MODES:
        raise _fail(path, "eye.focusing", f"must be one of {', '.join(FOCUSING_MODES)}, got {focusing!r}")
    chromatic = table.get("chromatic", True)
    if not isinstance(chromatic, bool):
        raise _fail(path, "eye.chromatic", f"must be true or false, got {chromatic!r}")
    try:
        return Eye(
            wavefront,
            pupil_diameter_mm=pupil,
            focusing=focusing,
            age_years=_number(path, table, "age_years", where, minimum=0.0, strict=False),
            accommodation_amplitude_dpt=_number(
                path, table, "accommodation_amplitude_dpt", where, minimum=0.0, strict=False
            ),
            stiles_crawford_rho=_number(
                path, table, "stiles_crawford_rho", where, minimum=0.0, strict=False, default=0.0
            ),
            chromatic=chromatic,
            name=name,
        )
    except ValueError as exc:
        raise ValueError(f"{path}: eye: {exc}") from None


# --------------------------------------------------------------------------- CSV
def _read_csv(path: Path, pupil_diameter_mm: float | None) -> Eye:
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a text CSV file") from None
    header: dict[str, float] = {}
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            match = re.fullmatch(r"#\s*(pupil_diameter_mm|wavelength_nm)\s*[=:,]\s*(\S+)\s*", stripped)
            if match:
                try:
                    header[match.group(1)] = float(match.group(2))
                except ValueError:
                    raise ValueError(
                        f"{path}: line {number}: {match.group(1)} must be a number, got {match.group(2)!r}"
                    ) from None
            continue
        rows.append((number, stripped))
    if not rows:
        raise ValueError(f"{path}: no coefficient rows (expected 'j,coefficient_um' lines)")
    reader = list(csv.reader(io.StringIO("\n".join(r for _, r in rows))))
    j_col, c_col, start = 0, 1, 0
    first = [cell.strip().lower() for cell in reader[0]]
    if first and not re.fullmatch(r"[+-]?\d+", first[0]):
        if "j" not in first and "ansi_j" not in first:
            raise ValueError(f"{path}: header row must name a 'j' column, got {reader[0]!r}")
        j_col = first.index("j") if "j" in first else first.index("ansi_j")
        names = [n for n in ("coefficient_um", "mean_um", "c_um", "value_um") if n in first]
        if not names:
            raise ValueError(f"{path}: header row must name a 'coefficient_um' column, got {reader[0]!r}")
        c_col, start = first.index(names[0]), 1
    coefficients: dict[int, float] = {}
    for (number, _), cells in zip(rows[start:], reader[start:]):
        if len(cells) <= max(j_col, c_col):
            raise ValueError(f"{path}: line {number}: expected 'j,coefficient_um', got {cells!r}")
        j_text, c_text = cells[j_col].strip(), cells[c_col].strip()
        if not re.fullmatch(r"\d+", j_text):
            raise ValueError(f"{path}: line {number}: j must be a whole number >= 0, got {j_text!r}")
        j = int(j_text)
        if j > _MAX_J:
            raise ValueError(f"{path}: line {number}: j out of range: at most {_MAX_J}")
        try:
            value = float(c_text)
        except ValueError:
            raise ValueError(f"{path}: line {number}: coefficient_um must be a number, got {c_text!r}") from None
        if not math.isfinite(value):
            raise ValueError(f"{path}: line {number}: coefficient_um must be finite, got {c_text!r}")
        if j in coefficients:
            raise ValueError(f"{path}: line {number}: j = {j} given twice")
        coefficients[j] = value
    pupil = header.get("pupil_diameter_mm", pupil_diameter_mm)
    if pupil is None:
        raise ValueError(
            f"{path}: pupil_diameter_mm: missing; add a '# pupil_diameter_mm = 6.0' line or pass it"
        )
    if not math.isfinite(pupil) or pupil <= 0:
        raise ValueError(f"{path}: pupil_diameter_mm: must be > 0, got {pupil!r}")
    wavelength = header.get("wavelength_nm", 555.0)
    if not math.isfinite(wavelength) or wavelength <= 0:
        raise ValueError(f"{path}: wavelength_nm: must be > 0, got {wavelength!r}")
    return Eye(Wavefront(coefficients, pupil, wavelength), name=path.stem)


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
        for key in ("age_years", "accommodation_amplitude_dpt"):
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
