"""Eye files: TOML and CSV reading, every malformed case, writing round trips."""

from __future__ import annotations

import pytest

import vrr
from vrr.optics.eyefile import eye_to_toml, read_eye_file, write_eye_file

GOOD = """
name = "test eye"
[wavefront]
pupil_diameter_mm = 6.0
wavelength_nm = 555
coefficients_um = { "4" = 0.12, "12" = 0.05 }
[eye]
pupil_diameter_mm = 4.0
focusing = "natural"
age_years = 40
stiles_crawford_rho = 0.05
chromatic = false
"""


def write(tmp_path, text, name="eye.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_good_toml(tmp_path):
    eye = vrr.load_eye(write(tmp_path, GOOD))
    assert eye.name == "test eye" and eye.pupil_diameter_mm == 4.0 and eye.focusing == "natural"
    assert eye.wavefront.coefficient(2, 0) == 0.12 and eye.wavefront.coefficient(4, 0) == 0.05
    assert eye.age_years == 40 and eye.stiles_crawford_rho == 0.05 and eye.chromatic == "none"


def test_prescription_table(tmp_path):
    text = ("[prescription]\nsphere_dpt = -2.0\ncylinder_dpt = -1.0\naxis_deg = 90\n"
            "vertex_distance_mm = 12\npupil_diameter_mm = 5\n")
    eye = vrr.Eye.from_file(write(tmp_path, text))
    assert eye.wavefront.to_prescription(12.0) == pytest.approx((-2.0, -1.0, 90.0))


BAD_TOML = [
    ("not = toml = at all", "not a valid TOML"),
    ("[wavefront]\ncoefficients_um = {}\n", "wavefront.pupil_diameter_mm: is required"),
    ("[wavefront]\npupil_diameter_mm = -6\n",
     "wavefront.pupil_diameter_mm must be a finite number > 0"),
    ('[wavefront]\npupil_diameter_mm = "six"\n', "wavefront.pupil_diameter_mm must be a number"),
    ('[wavefront]\npupil_diameter_mm = 6\ncoefficients_um = { "4" = "big" }\n',
     "coefficients_um.4 must be a number"),
    ('[wavefront]\npupil_diameter_mm = 6\ncoefficients_um = { "-1" = 0.1 }\n',
     "coefficients_um.-1"),
    ('[wavefront]\npupil_diameter_mm = 6\ncoefficients_um = { "x" = 0.1 }\n', "coefficients_um.x"),
    ('[wavefront]\npupil_diameter_mm = 6\ncoefficients_um = { "99999" = 0.1 }\n', "j out of range"),
    ("[wavefront]\npupil_diameter_mm = 6\npupil_mm = 3\n", "wavefront.pupil_mm: unknown key"),
    ("colour = 1\n[wavefront]\npupil_diameter_mm = 6\n", "colour: unknown key"),
    ("[wavefront]\npupil_diameter_mm = 6\n[eye]\nfocus = 'ideal'\n", "eye.focus: unknown key"),
    ("[wavefront]\npupil_diameter_mm = 6\ncoefficients_um = { \"12\" = 0.1 }\n[eye]\n"
     "pupil_diameter_mm = 7\n", "eye.pupil_diameter_mm 7 is larger than the measured pupil 6"),
    ("[wavefront]\npupil_diameter_mm = 6\n[eye]\nfocusing = 'auto'\n",
     "eye.focusing must be one of"),
    ("[wavefront]\npupil_diameter_mm = 6\n[eye]\nage_years = -5\n",
     "eye.age_years must be a finite number >= 0"),
    ("[wavefront]\npupil_diameter_mm = 6\n[eye]\nchromatic = 1\n", "eye.chromatic"),
    ("[wavefront]\npupil_diameter_mm = 6\n[eye]\nfocusing = 'natural'\n",
     "age_years or accommodation"),
    ("name = 'x'\n", "exactly one of"),
    ("[wavefront]\npupil_diameter_mm = 6\n[prescription]\nsphere_dpt = 1\npupil_diameter_mm = 6\n",
     "exactly one of"),
    ("[prescription]\npupil_diameter_mm = 6\n", "prescription.sphere_dpt: is required"),
    ("[prescription]\nsphere_dpt = -2\npupil_diameter_mm = 6\naxis_deg = 270\n",
     "prescription.axis_deg"),
    ("[prescription]\nsphere_dpt = -2\npupil_diameter_mm = 6\nvertex_distance_mm = -3\n",
     "prescription.vertex_distance_mm"),
]


@pytest.mark.parametrize("text, message", BAD_TOML)
def test_malformed_toml_names_file_and_field(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(ValueError) as info:
        vrr.load_eye(path)
    assert str(path) in str(info.value)
    assert message in str(info.value)


def test_csv_with_header_pupil(tmp_path):
    path = write(tmp_path, "# from the aberrometer\n# pupil_diameter_mm = 5.5\n"
                           "j,coefficient_um\n4,0.2\n7,-0.05\n", "a.csv")
    eye = vrr.load_eye(path)
    assert eye.wavefront.pupil_diameter_mm == 5.5 and eye.wavefront.coefficient(3, -1) == -0.05


def test_csv_pupil_from_argument_and_population_style_columns(tmp_path):
    path = write(tmp_path, "ansi_j,n,m,mean_um,sd_um\n4,2,0,0.335,0.373\n12,4,0,0.094,0.098\n",
                 "b.csv")
    with pytest.raises(ValueError, match="no measured pupil"):
        vrr.load_eye(path)
    eye = vrr.Eye.from_file(path, pupil_diameter_mm=6.0)
    assert eye.wavefront.coefficient(4, 0) == 0.094


BAD_CSV = [
    ("# pupil_diameter_mm = 6\n4,zero\n", "line 2: coefficient_um must be a number"),
    ("# pupil_diameter_mm = 6\n-4,0.1\n", "line 2: j must be a whole number"),
    ("# pupil_diameter_mm = 6\n4,0.1\n4,0.2\n", "line 3: j = 4 given twice"),
    ("# pupil_diameter_mm = 6\n999999,0.1\n", "j out of range"),
    ("# pupil_diameter_mm = -6\n4,0.1\n", "pupil_diameter_mm must be a finite number > 0"),
    ("# pupil_diameter_mm = 6\n", "no coefficient rows"),
    ("# pupil_diameter_mm = 6\nindex,value\n4,0.1\n", "header row must name a 'j' column"),
]


@pytest.mark.parametrize("text, message", BAD_CSV)
def test_malformed_csv(tmp_path, text, message):
    path = write(tmp_path, text, "bad.csv")
    with pytest.raises(ValueError) as info:
        vrr.load_eye(path)
    assert str(path) in str(info.value) and message in str(info.value)


def test_unknown_names_and_missing_files(tmp_path):
    with pytest.raises(ValueError, match="unknown eye 'nobody'.*typical-6mm"):
        vrr.load_eye("nobody")
    with pytest.raises(FileNotFoundError):
        vrr.load_eye(tmp_path / "missing.toml")


def test_write_round_trips_every_preset(tmp_path):
    for name in vrr.optics.preset_names():
        eye = vrr.load_eye(name)
        path = write_eye_file(eye, tmp_path / f"{name}.toml")
        again = read_eye_file(path)
        assert again.wavefront == eye.wavefront
        assert (again.pupil_diameter_mm, again.focusing, again.age_years, again.chromatic,
                again.stiles_crawford_rho) == (eye.pupil_diameter_mm, eye.focusing, eye.age_years,
                                               eye.chromatic, eye.stiles_crawford_rho)


def test_failed_write_leaves_existing_file(tmp_path, monkeypatch):
    target = write(tmp_path, GOOD)
    import vrr.optics.eyefile as eyefile

    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(eyefile, "eye_to_toml", broken)
    with pytest.raises(RuntimeError):
        write_eye_file(vrr.load_eye("emmetrope"), target)
    assert target.read_text(encoding="utf-8") == GOOD
    assert sorted(p.name for p in tmp_path.iterdir()) == ["eye.toml"]
    assert "coefficients_um" in eye_to_toml(vrr.Wavefront({4: 0.1}, 6.0))


@pytest.mark.parametrize(
    "line, mode",
    [('chromatic = "luminance"', "luminance"), ('chromatic = "retinal"', "retinal"),
     ('chromatic = "none"', "none"), ("chromatic = true", "retinal"),
     ("chromatic = false", "none"), ("", "luminance")],
)
def test_chromatic_modes_in_eye_files(tmp_path, line, mode):
    text = f"[wavefront]\npupil_diameter_mm = 5\n[eye]\n{line}\n"
    eye = vrr.load_eye(write(tmp_path, text))
    assert eye.chromatic == mode
    assert read_eye_file(write_eye_file(eye, tmp_path / "again.toml")).chromatic == mode


def test_bad_chromatic_mode_names_the_field_and_the_modes(tmp_path):
    text = '[wavefront]\npupil_diameter_mm = 5\n[eye]\nchromatic = "colour"\n'
    with pytest.raises(ValueError, match=r"eye\.chromatic.*'luminance', 'retinal', 'none'"):
        vrr.load_eye(write(tmp_path, text))


def test_load_eye_overrides_the_chromatic_mode():
    assert vrr.load_eye("emmetrope").chromatic == "luminance"
    assert vrr.load_eye("emmetrope", chromatic="retinal").chromatic == "retinal"
    assert vrr.load_eye("emmetrope", chromatic=False).chromatic == "none"
