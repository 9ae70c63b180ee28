"""The command line: help everywhere, `vrr eye show`, clean one-line errors."""

from __future__ import annotations

import subprocess
import sys

import pytest

from vrr.cli import build_parser, main


def subcommands(parser, prefix=()):
    for action in parser._actions:
        if action.__class__.__name__ == "_SubParsersAction":
            for name, sub in action.choices.items():
                yield (*prefix, name)
                yield from subcommands(sub, (*prefix, name))


def test_every_command_has_useful_help(capsys):
    commands = list(subcommands(build_parser()))
    assert ("eye", "show") in commands
    for command in [(), *commands]:
        with pytest.raises(SystemExit) as exit_info:
            main([*command, "--help"])
        assert exit_info.value.code == 0
        text = capsys.readouterr().out
        assert "usage: vrr" in text and len(text) > 120, command


def test_eye_show_prints_the_numbers(capsys):
    assert main(["eye", "show", "typical-6mm"]) == 0
    out = capsys.readouterr().out
    assert "spherical aberration" in out and "0.0940" in out
    assert "higher-order RMS 0.1057 um" in out
    assert "Strehl ratio" in out and "Rx" in out


def test_eye_show_with_smaller_pupil(capsys):
    assert main(["eye", "show", "myope-2d", "--pupil", "3"]) == 0
    assert "viewing pupil 3 mm" in capsys.readouterr().out


def test_errors_are_one_line_without_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[wavefront]\npupil_diameter_mm = -1\n")
    for args in (["eye", "show", "nobody"], ["eye", "show", str(bad)], ["eye", "show", "typical-6mm", "--pupil", "9"]):
        result = subprocess.run([sys.executable, "-m", "vrr", *args], capture_output=True, text=True)
        assert result.returncode == 2, args
        assert result.stderr.startswith("vrr: error: ") and result.stderr.count("\n") == 1
        assert "Traceback" not in result.stderr


def test_import_vrr_does_not_import_mitsuba():
    code = "import sys, vrr; vrr.Wavefront({4: 0.1}, 6.0); print('mitsuba' in sys.modules, 'drjit' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.split() == ["False", "False"]
