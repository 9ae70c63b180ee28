"""The sweep spec: every key checked, errors that name the key, eyes from presets/files/folders."""

from __future__ import annotations

import math

import pytest

from tests.helpers import write_text
from tests.sweeps.conftest import SA_EYE
from vrr.sweeps.spec import SweepSpec, focus_label, read_spec

GOOD = {"inputs": ["tiny.exr"], "eyes": ["emmetrope"], "focus": [1.0]}


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "tiny.exr").write_bytes(b"not read while checking the spec")
    write_text(tmp_path, SA_EYE, "sa.toml")
    population = tmp_path / "pop"
    population.mkdir()
    for name in ("b", "a"):
        write_text(population, SA_EYE, f"{name}.toml")
    (population / "notes.txt").write_text("ignored", encoding="utf-8")
    return tmp_path


def test_a_full_spec_reads_back(folder):
    path = write_text(folder, 'inputs = ["tiny.exr"]\neyes = ["emmetrope", "sa.toml", "pop/"]\n'
                              'focus = [0.5, "inf", "20/160", 2]\npupils_mm = [3, 2.5]\n'
                              'format = "exr"\n', "spec.toml")
    spec = read_spec(path)
    assert spec.inputs == ((folder / "tiny.exr").resolve(),)
    assert [e.label for e in spec.eyes] == ["emmetrope", "sa", "a", "b"]  # a folder, sorted
    assert spec.eyes[1].source == str((folder / "sa.toml").resolve())
    assert spec.focus == (0.5, math.inf, "20/160", 2.0)
    assert [focus_label(f) for f in spec.focus] == ["0.5m", "inf", "20_160", "2m"]
    assert spec.pupils_mm == (3.0, 2.5) and spec.format == "exr"
    assert SweepSpec.from_dict(GOOD, folder).pupils_mm is None
    assert SweepSpec.from_dict(GOOD, folder).format == "png"


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"pupil_mm": [3.0]}, "unknown key 'pupil_mm'; allowed keys: inputs, eyes, focus"),
        ({"focus": None}, "focus is required"),
        ({"inputs": "tiny.exr"}, "inputs: must be a non-empty list"),
        ({"eyes": []}, "eyes: must be a non-empty list"),
        ({"eyes": ["emmetrope", 3]}, r"eyes\[1\]: must be a non-empty string"),
        ({"eyes": ["emmetropia"]}, r"eyes\[0\]: unknown eye 'emmetropia': give a preset"),
        ({"eyes": ["emmetrope", "emmetrope"]}, "eyes share the label 'emmetrope'"),
        ({"focus": [1.0, -2.0]}, r"focus\[1\] must be > 0 \(inf allowed\), got -2.0"),
        ({"focus": [True]}, r"focus\[0\]"),
        ({"focus": [1, 1.0]}, "focus values share the file name '1m'"),
        ({"pupils_mm": [0.0]}, r"pupils_mm\[0\] must be"),
        ({"pupils_mm": ["3"]}, r"pupils_mm\[0\]: must be a number"),
        ({"format": "jpg"}, "format must be one of"),
    ],
)
def test_bad_specs_name_the_key(folder, change, message):
    data = {**GOOD, **change}
    data = {k: v for k, v in data.items() if v is not None}
    with pytest.raises(ValueError, match=message):
        SweepSpec.from_dict(data, folder)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"inputs": ["missing.exr"]}, r"inputs\[0\]: input 'missing.exr' does not exist"),
        ({"eyes": ["nope.toml"]}, r"eyes\[0\]: eye file 'nope.toml' does not exist"),
        ({"eyes": ["none/"]}, r"eyes\[0\]: eye folder 'none/' does not exist"),
    ],
)
def test_missing_files_are_named(folder, change, message):
    with pytest.raises(FileNotFoundError, match=message):
        SweepSpec.from_dict({**GOOD, **change}, folder)


def test_an_empty_eye_folder_and_bad_toml_are_errors(folder, tmp_path):
    (folder / "empty").mkdir()
    with pytest.raises(ValueError, match="holds no .toml or .csv eye files"):
        SweepSpec.from_dict({**GOOD, "eyes": ["empty"]}, folder)
    with pytest.raises(ValueError, match="not a valid TOML sweep spec"):
        read_spec(write_text(folder, "inputs = [", "broken.toml"))
    with pytest.raises(FileNotFoundError, match="does not exist"):
        read_spec(folder / "absent.toml")
