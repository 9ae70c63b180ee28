"""The ``vrr`` parser: exactly the commands there are, help everywhere, one-line errors."""

from __future__ import annotations

import subprocess
import sys

import pytest

import vrr.cli.parser
from vrr.cli import build_parser, main

#: Every command and action; a new one must be added here (and documented in the README).
COMMANDS = {
    ("eye",), ("eye", "show"), ("eye", "list"), ("eye", "population"),
    ("render",),
    ("simulate",),
    ("sweep",),
    ("psf",),
    ("figure",),
    ("hs",), ("hs", "fit"), ("hs", "synth"),
    ("bench",), ("bench", "psf"), ("bench", "simulate"), ("bench", "sweep"), ("bench", "border"),
    ("bench", "viewer"),
    ("bench", "accuracy"),
    ("bench", "scatter"),
    ("bench", "noise"),
    ("bench", "psf_colour"),
    ("demo",),
    ("cache",), ("cache", "info"), ("cache", "clear"),
    ("view",),
}


def subcommands(parser, prefix=()):
    for action in parser._actions:
        if action.__class__.__name__ == "_SubParsersAction":
            for name, sub in action.choices.items():
                yield (*prefix, name)
                yield from subcommands(sub, (*prefix, name))


def test_the_commands_are_exactly_these():
    assert set(subcommands(build_parser())) == COMMANDS


def test_every_command_has_useful_help(capsys):
    for command in [(), *sorted(COMMANDS)]:
        with pytest.raises(SystemExit) as exit_info:
            main([*command, "--help"])
        assert exit_info.value.code == 0
        text = capsys.readouterr().out
        assert "usage: vrr" in text and len(text) > 120, command


def test_a_command_that_fails_to_import_is_an_error_not_a_missing_command(monkeypatch):
    real = vrr.cli.parser.importlib.import_module

    def broken(name, *args):
        if name == "vrr.cli.hs":
            raise ModuleNotFoundError("No module named 'scipy'", name="scipy")
        return real(name, *args)

    monkeypatch.setattr(vrr.cli.parser.importlib, "import_module", broken)
    with pytest.raises(ModuleNotFoundError, match="scipy"):
        build_parser()


def test_a_command_alone_prints_its_actions(capsys):
    assert main(["eye"]) == 0
    assert "show" in capsys.readouterr().out


def test_errors_are_one_line_without_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[wavefront]\npupil_diameter_mm = -1\n")
    for args in (["eye", "show", "nobody"], ["eye", "show", str(bad)],
                 ["eye", "show", "typical-6mm", "--pupil", "9"]):
        result = subprocess.run([sys.executable, "-m", "vrr", *args], capture_output=True,
                                text=True)
        assert result.returncode == 2, args
        assert result.stderr.startswith("vrr: error: ") and result.stderr.count("\n") == 1
        assert "Traceback" not in result.stderr


def test_library_messages_are_reworded_in_flags():
    from vrr.cli.options import in_flags

    simulate = build_parser().parse_args(
        ["simulate", "x.exr", "--eye", "e", "--focus", "1", "-o", "y.png"]).command_parser
    assert in_flags("use tone='reinhard' to compress", simulate) == \
        "use --tone reinhard to compress"
    assert in_flags("a coarser pitch_arcmin, or method='geometric'", simulate) == \
        "a coarser --pitch, or --method geometric"
    assert in_flags("give depth_scale= in metres", simulate) == "give --depth-scale in metres"
    assert in_flags("step_dpt must be > 0", simulate) == "--step must be > 0"
    # only flags the command has; prose words stay
    eye = build_parser().parse_args(["eye", "show", "x"]).command_parser
    assert in_flags("use tone='reinhard'", eye) == "use tone='reinhard'"
    assert in_flags("with 2 layers", simulate) == "with 2 layers"
def _parsers(parser, prefix=()):
    for action in parser._actions:
        if action.__class__.__name__ == "_SubParsersAction":
            for name, sub in action.choices.items():
                yield (*prefix, name), sub
                yield from _parsers(sub, (*prefix, name))


#: Benchmarks scored against the geometric, chromatic-off ray-traced eye: their mode is fixed.
FIXED_CHROMATIC = {("bench", "border")}


def test_every_command_that_takes_an_eye_takes_chromatic(capsys):
    found = []
    for command, sub in _parsers(build_parser()):
        dests = {action.dest for action in sub._actions}
        if "eye" in dests and command not in FIXED_CHROMATIC:
            found.append(command)
            assert "chromatic_mode" in dests, command
    assert ("simulate",) in found and ("eye", "show") in found
    assert main(["eye", "show", "emmetrope", "--chromatic", "retinal"]) == 0
    assert "chromatic: retinal" in capsys.readouterr().out
    assert main(["eye", "show", "emmetrope"]) == 0
    assert "chromatic: luminance" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["eye", "show", "emmetrope", "--chromatic", "colour"])
    assert "'luminance', 'retinal', 'none'" in capsys.readouterr().err
