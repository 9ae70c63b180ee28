"""Eye-file messages a new user can follow (issue 24: 4, 6): each names the file and the field
once, in the file's own terms, and following its advice works."""

from __future__ import annotations

import pytest

import vrr
from tests.helpers import write_text
from vrr.cli import main


def test_a_csv_without_a_pupil_says_the_line_to_add_and_that_line_works(tmp_path, capsys):
    path = write_text(tmp_path, "j,coefficient_um\n4,0.1\n12,0.02\n", "ab.csv")
    assert main(["eye", "show", str(path)]) == 2
    err = capsys.readouterr().err
    assert "add the line '# pupil_diameter_mm = 6.0'" in err and "--pupil 6.0" in err
    # do what it says, literally: the quoted line into the file
    line = err.split("'")[1]
    path.write_text(line + "\n" + path.read_text(encoding="utf-8"), encoding="utf-8")
    assert vrr.load_eye(path).wavefront.pupil_diameter_mm == 6.0
    # and the other advice, the flag
    assert main(["eye", "show", str(write_text(tmp_path, "4,0.1\n", "b.csv")),
                 "--pupil", "6"]) == 0


def test_unknown_keys_list_the_allowed_keys_as_the_file_spells_them(tmp_path, capsys):
    path = write_text(tmp_path, "[wavefront]\npupil_diameter_mm = 6\nfoo = 1\n", "u.toml")
    assert main(["eye", "show", str(path)]) == 2
    err = capsys.readouterr().err
    assert "allowed keys: 'coefficients_um', 'pupil_diameter_mm', 'wavelength_nm'" in err
    assert "--pupil" not in err


@pytest.mark.parametrize(("text", "expected"), [
    ('[wavefront]\npupil_diameter_mm = 6\ncoefficients_um = { "4" = 1e6 }\n',
     "e.toml: wavefront.coefficients_um.4: must lie within ±1000 µm"),
    ("[wavefront]\npupil_diameter_mm = 6\nwavelength_nm = 5\n",
     "e.toml: wavefront.wavelength_nm: must lie in [380, 800] nm"),
    ('[prescription]\nsphere_dpt = -2\npupil_diameter_mm = 5\nwavelength_nm = 5000\n',
     "e.toml: prescription.wavelength_nm: must lie in [380, 800] nm"),
    ('[wavefront]\npupil_diameter_mm = 6\n[eye]\nfocusing = "natural"\nage_years = 200\n',
     "e.toml: eye.age_years must be at most 130, got 200"),
])
def test_each_bad_field_is_named_once_with_its_file(tmp_path, text, expected):
    path = write_text(tmp_path, text, "e.toml")
    with pytest.raises(ValueError) as info:
        vrr.load_eye(path)
    message = str(info.value)
    assert message.startswith(str(path)) and expected in message
    assert message.count("e.toml") == 1 and "vertex" not in message


def test_a_csv_wavelength_and_coefficient_are_checked_with_the_file(tmp_path):
    path = write_text(tmp_path, "# pupil_diameter_mm = 6\n# wavelength_nm = 5\n4,0.1\n", "w.csv")
    with pytest.raises(ValueError, match=r"w.csv: wavelength_nm: must lie in \[380, 800\] nm"):
        vrr.load_eye(path)
    path = write_text(tmp_path, "# pupil_diameter_mm = 6\n4,5000\n", "c.csv")
    with pytest.raises(ValueError, match=r"c.csv: line 2: coefficient_um: must lie within"):
        vrr.load_eye(path)


def test_eye_show_of_a_folder_says_it_is_a_folder(tmp_path, capsys):
    (tmp_path / "eyes").mkdir()
    assert main(["eye", "show", str(tmp_path / "eyes")]) == 2
    err = capsys.readouterr().err
    assert "is a folder" in err and "does not exist" not in err


def test_eye_show_of_a_refraction_no_lens_corrects_still_shows_the_eye(tmp_path, capsys):
    # -400 D of defocus at 6 mm: within the coefficient limit, beyond any lens at 12 mm
    path = write_text(tmp_path, '[wavefront]\npupil_diameter_mm = 6\n'
                                'coefficients_um = { "4" = 519.6 }\n', "strong.toml")
    assert main(["eye", "show", str(path)]) == 0
    assert "no spectacle lens at --vertex 12 mm corrects it" in capsys.readouterr().out
