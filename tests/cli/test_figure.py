"""``vrr figure``: the list, and clear errors before any work (making figures: tests/figures)."""

from __future__ import annotations

from vrr.cli import main
from vrr.figures import FIGURES


def test_list_names_every_figure(capsys):
    assert main(["figure", "--list"]) == 0
    out = capsys.readouterr().out
    assert [line.split()[0] for line in out.splitlines()] == list(FIGURES)


def test_unknown_figure_or_size_is_refused_before_any_work(tmp_path, capsys):
    assert main(["figure", "nothing", "-o", str(tmp_path / "f")]) == 2
    assert "NAME must be one of cubes, road" in capsys.readouterr().err
    assert main(["figure", "-o", str(tmp_path / "f")]) == 2
    assert not (tmp_path / "f").exists()


def test_output_must_be_a_folder(tmp_path, capsys):
    file = tmp_path / "a.png"
    file.write_bytes(b"x")
    assert main(["figure", "cubes", "-o", str(file)]) == 2
    assert "must be a folder" in capsys.readouterr().err
    assert file.read_bytes() == b"x"
